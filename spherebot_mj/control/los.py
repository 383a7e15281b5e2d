"""The line-of-sight law (``law = "los"``): position, line of sight and spin together.

Why the paper's law cannot do it: its limit set {x = y = 0, w = R^T e3} leaves the
attitude free, and no smooth static feedback stabilizes the ball's position together
with its full attitude (Brockett's condition fails). The way out is the spin: at rest
with the centre fixed, the world angular velocity must be vertical, so if the body
spins about its own line of sight (w = s b, s != 0, b = d e3 the body axis that is to
point up, d = +1 for Z_b up or -1 for Z_b down), that axis must be vertical.

Outer loop (kinematics, linearized about R b = e3 with the spatial angular velocity
Omega = (Omega_x, Omega_y, s)): with P = (x + i y) / r, A the horizontal part of R b
as a complex number and U = Omega_y - i Omega_x,

    P' = U,   A' = U + i s A,

controllable if and only if s != 0. The feedback U = -k1 P - k2 A with
k1 = i sigma^2 / s and k2 = 2 sigma + i s - i sigma^2 / s puts a double pole at
-sigma. U is bounded smoothly, U_c = U / sqrt(1 + |U|^2 / u_max^2) (|U_c| < u_max,
equal to U to first order), and Omega_d = (-Im U_c, Re U_c, s).

Inner loop (dynamics): track w_d = R^T Omega_d with a computed torque on the rolling
model's inertia M(n) = J + m r^2 (I - n n^T), n = R^T e3, with the believed m, r, J:

    tau = M(n) (w_d' - kw (w - w_d)) + w x J w,   w_d' = -w x w_d + R^T Omega_d',

where Omega_d' uses the exact P' and A' of the current state. In the exact rolling
model this gives e' = -kw e for e = w - w_d; with mass = 0 it is the paper's model.

Plain arithmetic (+, -, *, / and ``np.sqrt``, which IEEE rounds correctly on floats,
arrays and in numba alike, where ``** -0.5`` is a libm or SIMD ``pow`` that differs by an
ulp between them) on floats or arrays, so numba compiles it into the C ``mjcb_control``
and the batched paths evaluate it on arrays with the same numbers.
"""

from __future__ import annotations

import numpy as np


def los_law(x, y, R, w, radius, mass, J1, J2, J3,  # type: ignore[no-untyped-def]
            s=1.0, sigma=0.5, kw=8.0, u_max=2.0, direction=1.0):
    """Body torque (N m) of the line-of-sight law; see the module docstring.

    Args:
      x, y: centre (m). R: nine entries, row-major, body-to-world. w: body angular
        velocity (rad/s). radius (m), mass (kg), J1..J3 (kg m^2): what the controller
        believes. s: spin about the vertical at rest (rad/s, != 0). sigma: the outer
        loop's double pole (1/s). kw: inner-loop gain (1/s). u_max: bound on the
        commanded horizontal angular velocity (rad/s). direction: +1 (Z_b up) or -1.
    """
    return line_of_sight(x, y, R, w, radius, mass, J1, J2, J3, s, sigma, kw, u_max, direction, 0.0)


def line_of_sight(x, y, R, w, radius, mass, J1, J2, J3,  # type: ignore[no-untyped-def]
                  s, sigma, kw, u_max, direction, qp):
    """The line-of-sight law's arithmetic, for :func:`los_law` and the budgeted variant
    (:mod:`.los_budget`): ``qp`` = 1 / p_max^2 bounds the position error the outer loop sees,
    P_s = P / sqrt(1 + |P|^2 qp) (0: not bounded, exactly P), so that far from the target the
    loop stays linear, with real poles, and rolls home at about sigma p_max / 2 instead of
    circling at the bound of U; the rest is the module docstring's.
    """
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    w1, w2, w3 = w
    d = direction
    # spatial angular velocity Omega = R w
    o1 = r11 * w1 + r12 * w2 + r13 * w3
    o2 = r21 * w1 + r22 * w2 + r23 * w3
    o3 = r31 * w1 + r32 * w2 + r33 * w3
    # P, A and their exact rates: x' = r Omega_y, y' = -r Omega_x; (R b)' = Omega x (R b)
    pr0, pi0 = x / radius, y / radius
    z1, z2, z3 = d * r13, d * r23, d * r33
    ar, ai = z1, z2
    # the bounded position error P_s = fp P and its exact rate (fp = 1, dfp = 0 for qp = 0)
    fp = 1.0 / np.sqrt(1.0 + (pr0 * pr0 + pi0 * pi0) * qp)
    dfp = -fp * fp * fp * (pr0 * o2 - pi0 * o1) * qp
    pr, pi = fp * pr0, fp * pi0
    dpr, dpi = fp * o2 + dfp * pr0, fp * -o1 + dfp * pi0
    dar, dai = o2 * z3 - o3 * z2, o3 * z1 - o1 * z3
    # U = -k1 P - k2 A, k1 = i g, k2 = 2 sigma + i h (g = sigma^2 / s, h = s - g)
    g = sigma * sigma / s
    h = s - g
    ur = g * pi - 2.0 * sigma * ar + h * ai
    ui = -g * pr - 2.0 * sigma * ai - h * ar
    dur = g * dpi - 2.0 * sigma * dar + h * dai
    dui = -g * dpr - 2.0 * sigma * dai - h * dar
    # smooth bound: U_c = f U, f = (1 + |U|^2 / u_max^2)^(-1/2)
    q = 1.0 / (u_max * u_max)
    f = 1.0 / np.sqrt(1.0 + (ur * ur + ui * ui) * q)  # sqrt, not ** -0.5: correctly rounded everywhere
    df = -f * f * f * (ur * dur + ui * dui) * q
    ucr, uci = f * ur, f * ui
    ducr, duci = f * dur + df * ur, f * dui + df * ui
    # Omega_d = (-Im U_c, Re U_c, s) and its rate
    return track(R, w, -uci, ucr, s, -duci, ducr, radius, mass, J1, J2, J3, kw)


def track(R, w, od1, od2, od3, dd1, dd2, radius, mass, J1, J2, J3, kw):  # type: ignore[no-untyped-def]
    """The inner loop (the module docstring's): the computed torque (N m, body) that tracks the
    spatial angular velocity Omega_d = (od1, od2, od3) (rad/s), of rate (dd1, dd2, 0), with gain
    kw (1/s) on the rolling model's inertia with the believed radius, mass and J."""
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    w1, w2, w3 = w
    # w_d = R^T Omega_d
    wd1 = r11 * od1 + r21 * od2 + r31 * od3
    wd2 = r12 * od1 + r22 * od2 + r32 * od3
    wd3 = r13 * od1 + r23 * od2 + r33 * od3
    # w_d' = -w x w_d + R^T Omega_d'
    a1 = -(w2 * wd3 - w3 * wd2) + r11 * dd1 + r21 * dd2 - kw * (w1 - wd1)
    a2 = -(w3 * wd1 - w1 * wd3) + r12 * dd1 + r22 * dd2 - kw * (w2 - wd2)
    a3 = -(w1 * wd2 - w2 * wd1) + r13 * dd1 + r23 * dd2 - kw * (w3 - wd3)
    # tau = M(n) a + w x J w, M(n) a = J a + m r^2 (a - n (n . a))
    mr2 = mass * radius * radius
    na = r31 * a1 + r32 * a2 + r33 * a3
    t1 = J1 * a1 + mr2 * (a1 - r31 * na) + (w2 * J3 * w3 - w3 * J2 * w2)
    t2 = J2 * a2 + mr2 * (a2 - r32 * na) + (w3 * J1 * w1 - w1 * J3 * w3)
    t3 = J3 * a3 + mr2 * (a3 - r33 * na) + (w1 * J2 * w2 - w2 * J1 * w1)
    return t1, t2, t3
