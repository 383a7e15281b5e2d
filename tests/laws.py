"""User laws for the tests, loaded as a user's file would be (``law = "…/laws.py:name"``)."""

import math
from pathlib import Path

HERE = Path(__file__).resolve()


def spec(name):
    """The ``controller.law`` value of the law ``name`` of this file."""
    return f"{HERE}:{name}"


def zero(x, y, R, w):
    """No torque."""
    return 0.0, 0.0, 0.0


def broken(x, y, R, w):
    raise ZeroDivisionError("controller bug")


def nan_after(x, y, R, w, x_max=4.2):
    """Rolls the ball towards +x, and returns NaN once the centre passes x_max (a law that
    breaks mid-run; from the paper's start x = 4 that is after a second or two)."""
    if x > x_max:
        return math.nan, 0.0, 0.0
    return R[3] * 0.5, R[4] * 0.5, R[5] * 0.5  # torque about the world y axis, in body axes


def two_torques(x, y, R, w):
    return 0.0, 0.0


def paper_copy(x, y, R, w, radius, J1, J2, J3, kp=5.0, kv=1.0):
    """An independent transcription of the paper's law, written here from the paper:

    tau = J (f_ff + f_pd), f_ff = n x w + 1/2 (w x n + J^-1 (w x Jn - Jw x n)),
    f_pd = -J^-1 (kp r R^T (x e2 - y e1) + kv (w - n)), n = R^T e3.
    """
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = R
    p, q, r = w
    # n = R^T e3: the third row of R
    na, nb, nc = a31, a32, a33
    # w x (J n) and (J w) x n
    u1 = q * (J3 * nc) - r * (J2 * nb)
    u2 = r * (J1 * na) - p * (J3 * nc)
    u3 = p * (J2 * nb) - q * (J1 * na)
    v1 = (J2 * q) * nc - (J3 * r) * nb
    v2 = (J3 * r) * na - (J1 * p) * nc
    v3 = (J1 * p) * nb - (J2 * q) * na
    # n x w, and w x n = -(n x w)
    s1, s2, s3 = nb * r - nc * q, nc * p - na * r, na * q - nb * p
    f1 = s1 + 0.5 * (-s1 + (u1 - v1) / J1)
    f2 = s2 + 0.5 * (-s2 + (u2 - v2) / J2)
    f3 = s3 + 0.5 * (-s3 + (u3 - v3) / J3)
    # R^T (x e2 - y e1): columns of R^T are rows of R
    h1, h2, h3 = x * a21 - y * a11, x * a22 - y * a12, x * a23 - y * a13
    g1 = -(kp * radius * h1 + kv * (p - na)) / J1
    g2 = -(kp * radius * h2 + kv * (q - nb)) / J2
    g3 = -(kp * radius * h3 + kv * (r - nc)) / J3
    return J1 * (f1 + g1), J2 * (f2 + g2), J3 * (f3 + g3)


def needs_value(x, y, R, w, gain):
    """A parameter without a default: the scenario must give it."""
    return -gain * w[0], -gain * w[1], -gain * w[2]


def damping(x, y, R, w, c=2.0, mass=1.0):
    """Beliefs by name: ``mass`` has a default here, which wins over the belief."""
    return -c * mass * w[0], -c * mass * w[1], -c * mass * w[2]


_CACHE = {}


def uncompilable(x, y, R, w, kv=1.0):
    """Damping, through a Python dict numba cannot type: runs on the Python path."""
    _CACHE["last"] = (x, y)
    return -kv * w[0], -kv * w[1], -kv * w[2]


def jitter(x, y, R, w, amp=0.2, bias=0.0):
    """A bounded pseudo-random torque, |tau_i| <= amp (N m): a hash of the state, so it jumps
    between any two calls, the stages of one RK4 step included (a rough power signal for the
    energy balance), yet is a function of the state, as a law must be."""
    s = 1.0e5 * (x + 1.3 * y) + 1.0e3 * (0.7 * w[0] - 0.4 * w[1] + 0.9 * w[2])
    a = math.sin(s) * 43758.5453
    b = math.sin(1.7 * s + 1.0) * 24634.6345
    c = math.sin(2.3 * s + 2.0) * 13713.9187
    return (bias + amp * (2.0 * (a - math.floor(a)) - 1.0), amp * (2.0 * (b - math.floor(b)) - 1.0),
            amp * (2.0 * (c - math.floor(c)) - 1.0))


def overdrive(x, y, R, w, tau=100.0):
    """A constant (tau, -tau, tau) N m: 200 times what the default wheels' 0.5 N m motors give."""
    return tau, -tau, tau


def push(x, y, R, w, tau=20.0):
    """A constant torque tau (N m) about the world y axis: rolls the ball towards +x."""
    return R[3] * tau, R[4] * tau, R[5] * tau


def los_slope_believing(x, y, R, w, radius, mass, J1, J2, J3, gravity, slope_deg=4.0, azimuth_deg=120.0):
    """``los-slope`` believing the slope ``slope_deg`` falling towards ``azimuth_deg`` (deg),
    whatever the floor: the wrapper that showed a wrong belief matters."""
    from spherebot_mj.control.los_slope import los_slope

    a, p = math.radians(slope_deg), math.radians(azimuth_deg)
    n1, n2 = math.sin(a) * math.cos(p), math.sin(a) * math.sin(p)
    return los_slope(x, y, R, w, radius, mass, J1, J2, J3, n1, n2, gravity)


def dead_reckoning(state, params, t, gyro, accel, fix, nstate=12):
    """An estimator (the contract of docs/sensing.md), not a law: the gyro integrated by the
    rectangle rule, no accelerometer, odometry on the believed radius, fixes taken as they come.
    state[0:9] the belief, state[9] the updates so far."""
    dt, radius = params[0], params[3]
    qw, qx, qy, qz = state[2], state[3], state[4], state[5]
    if state[9] > 0.0:
        h = 0.5 * dt
        nw = qw + h * (-qx * gyro[0] - qy * gyro[1] - qz * gyro[2])
        nx = qx + h * (qw * gyro[0] + qy * gyro[2] - qz * gyro[1])
        ny = qy + h * (qw * gyro[1] - qx * gyro[2] + qz * gyro[0])
        nz = qz + h * (qw * gyro[2] + qx * gyro[1] - qy * gyro[0])
        s = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        qw, qx, qy, qz = nw * s, nx * s, ny * s, nz * s
        # the world rate's x and y (rows 1 and 2 of R(q) times gyro): v = r (w_world x e3)
        wx = ((1 - 2 * (qy * qy + qz * qz)) * gyro[0] + 2 * (qx * qy - qw * qz) * gyro[1]
              + 2 * (qx * qz + qw * qy) * gyro[2])
        wy = (2 * (qx * qy + qw * qz) * gyro[0] + (1 - 2 * (qx * qx + qz * qz)) * gyro[1]
              + 2 * (qy * qz - qw * qx) * gyro[2])
        state[0] += radius * wy * dt
        state[1] -= radius * wx * dt
    if fix[4] != 0.0:
        state[0], state[1] = fix[0], fix[1]
    state[2], state[3], state[4], state[5] = qw, qx, qy, qz
    state[6], state[7], state[8] = gyro[0], gyro[1], gyro[2]
    state[9] += 1.0


def estimator_wrong(state, params, t, gyro):
    """An estimator whose signature breaks the contract."""


def estimator_nan(state, params, t, gyro, accel, fix, nstate=10):
    """An estimator whose belief turns NaN after 0.3 s (it holds the start otherwise)."""
    if t > 0.3:
        state[0] = math.nan


def estimator_raises(state, params, t, gyro, accel, fix, nstate=10):
    """An estimator that raises after 0.3 s."""
    if t > 0.3:
        raise ValueError("estimator bug")
