"""Can any law meet the claims from this start with these wheels? Closed-form bounds, known
before a run, from the momentum the start gives the robot.

On a level floor of one friction, with nothing to push against, the angular momentum about
the contact point, M = R (I_c w + h) + m r^2 (R w)_h (world frame; ``m`` 0 in the paper's
model), is constant whatever the motors do (their torques are internal). At the claimed end
the ball rests at the target spinning at ``s`` about the vertical, w = s n with n = R^T e3
(n = e3, or -e3, when the line of sight is claimed; any unit vector when it is not), so the
wheels must hold, in the body frame,

    h = R^T M - I_c n s,                               (1)

whose part along n is the constant M_z - (n . I_c n) s, and whose part across n is the
horizontal momentum M_h, |M_h| = H, turning in the body at the rate s about n (R turns
about the vertical at s, M stays put). Its rate is h' = -w x R^T M = -s n x R^T M, what the
motors must supply: each wheel's torque q_i = (A^+ h')_i + b W_i, at its speed relative to the
shell W_i = h_i / I_a - s a_i . n (A^+ the drive's allocation; for three wheels the only
one). A DC motor of stall torque T and no-load speed W0 gives, at the speed W, at most
T (1 - |W| / W0) in the direction that speeds its wheel up (back-EMF) and T braking it; and the
``within_limits`` claim keeps every wheel below :data:`~spherebot_mj.actuation.motors.NEAR_NO_LOAD`
of W0. Sampling the phase of M_h over a turn (:data:`PHASES`) gives the worst torque and the
worst speed the end state asks for, and, when the line of sight is free, the attitude n (of
:data:`DIRECTIONS` on the sphere) that asks least. Where the end state asks for more than the
wheels have, no law can reach it: a *necessary* condition, so a start that passes can still
fail (the way there costs torque too).

The closed form for three wheels on the body axes, n = e3 and no bearing friction: wheels 1
and 2 hold h_1 = H cos(phi), h_2 = -H sin(phi) and take q_1 = -s H sin(phi) (and its mirror),
so the motor speeding its wheel up must give s H |sin phi| while it has T (1 - H |cos phi| /
(I_a W0)): over a turn, (s H / T)^2 + (H / (I_a W0))^2 <= 1 (:func:`horizontal_limit`). For the
default wheels (0.5 N m, 600 rad/s, 0.005 kg m^2) at s = 1 rad/s: |M_h| <= 0.493 N m s. (The
cruder s H <= T (1 - H / (I_a W0)), worst torque and worst speed at once, says 0.43; they are a
quarter turn apart.)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actuation import motors, wheels

if TYPE_CHECKING:
    from ..scenario import Scenario

PHASES = 720  # samples of the phase of M_h over one turn
DIRECTIONS = 2000  # attitudes n tried on the sphere when the line of sight is free


@dataclass(frozen=True)
class Feasibility:
    """What the claimed end state asks of the wheels, against what they have.

    Attributes:
      feasible: the wheels can hold it (torque and speed within their limits).
      momentum: M (3), N m s, world frame, the start's momentum about the contact point.
      horizontal: |M_h|, N m s. spin: s, rad/s. line_of_sight: n fixed ("up", "down") or "free".
      torque_needed: N m, the motor torque at the worst point of the turn; torque_available:
        N m, what that motor gives there (its stall torque less the back-EMF at that speed);
        where the peak torque exceeds the stall torque itself, the peak and the stall torque.
      speed_needed: rad/s, the fastest wheel; speed_limit: rad/s, 95 % of the no-load speed.
      horizontal_limit: N m s, the largest |M_h| these wheels hold at this spin and M_z with the
        line of sight as claimed (:func:`horizontal_limit` in closed form; None: not closed form).
      model: whose momentum (``paper``: no rolling mass).
    """

    feasible: bool
    momentum: tuple[float, float, float]
    horizontal: float
    spin: float
    line_of_sight: str
    torque_needed: float
    torque_available: float
    speed_needed: float
    speed_limit: float
    horizontal_limit: float | None
    model: str

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def sentence(self) -> str:
        """One line: what the start asks and the wheels give."""
        m = (f"|M_h| = {self.horizontal:.3g} N m s about the contact point, "
             f"spinning at {self.spin:g} rad/s")
        if self.feasible:
            return (f"the wheels can hold this start's momentum at the claimed end ({m}): it needs "
                    f"{self.torque_needed:.3g} N m of the {self.torque_available:.3g} a motor gives there "
                    f"and a wheel at {self.speed_needed:.4g} of {self.speed_limit:.4g} rad/s")
        parts = []
        if self.torque_needed > self.torque_available:
            parts.append(f"it needs {self.torque_needed:.3g} N m, "
                         f"the wheels give {self.torque_available:.3g}")
        if self.speed_needed > self.speed_limit:
            parts.append(f"it needs a wheel at {self.speed_needed:.4g} rad/s, the wheels allow "
                         f"{self.speed_limit:.4g} (95 % of their no-load speed)")
        return ("no law can meet the claims from this start with these wheels: " + "; ".join(parts)
                + f" ({m})")


def applies(scenario: Scenario) -> bool:
    """Whether M is conserved and the bounds apply: wheels with a limit, sliding friction only,
    a level plain floor with nothing on it."""
    w = scenario.wheels
    return (w is not None and (math.isfinite(w.max_torque) or math.isfinite(w.max_speed))
            and scenario.contact.condim == 3 and scenario.ground.tilted is None
            and not scenario.ground.shapes and scenario.ground.plain)


def initial_momentum(scenario: Scenario, model: str = "rolling") -> np.ndarray:
    """M (3), N m s, world frame, at the start: rolling without slip, v(0) = r (R w) x e3."""
    R = np.array(scenario.initial.rotation, dtype=float)
    w = np.array(scenario.initial.angular_velocity, dtype=float)
    _, W = wheels.initial(scenario)
    r = scenario.robot.radius
    v = wheels.rolling_velocity(R, w, r)
    mass = 0.0 if model == "paper" else scenario.robot.mass
    return wheels.contact_momentum(R, w, W, v, r, scenario, mass)


def horizontal_limit(spin: float, max_torque: float, axial: float, max_speed: float) -> float:
    """N m s: the largest |M_h| three wheels on the body axes hold at rest spinning at ``spin``
    (rad/s) with Z_b vertical, without bearing friction (the module docstring's closed form):
    1 / sqrt((s / T)^2 + (1 / (I_a W0))^2), and at most 95 % of I_a W0 (the speed claim)."""
    capacity = axial * max_speed
    with np.errstate(divide="ignore"):
        torque = 1.0 / math.hypot(abs(spin) / max_torque, 1.0 / capacity)
    return min(torque, motors.NEAR_NO_LOAD * capacity)


def _frames(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (D, 3) completing each unit n (D, 3) to an orthonormal frame."""
    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    e1 = np.cross(n, helper)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(n, e1)


def _sphere(k: int) -> np.ndarray:
    """(k, 3) nearly uniform unit vectors (a Fibonacci lattice)."""
    i = np.arange(k) + 0.5
    z = 1.0 - 2.0 * i / k
    phi = math.pi * (1.0 + math.sqrt(5.0)) * i
    rho = np.sqrt(1.0 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def demand(M: np.ndarray, s: float, n: np.ndarray, scenario: Scenario) -> dict[str, np.ndarray]:
    """What the end state at rest spinning at ``s`` with attitudes n (D, 3) asks of the wheels
    over a turn, for the momentum M (3): per attitude, the worst torque ratio (needed over
    available), the torque needed and available there (N m), and the fastest wheel (rad/s)."""
    w = scenario.wheels
    assert w is not None
    A = wheels.axes(scenario)  # (k, 3)
    P = np.linalg.pinv(A.T)  # (k, 3): the drive's allocation
    Ic = wheels.free_inertia(scenario)
    ia, T, W0 = w.inertia[0], w.max_torque, w.max_speed
    Mz, H = float(M[2]), float(math.hypot(M[0], M[1]))
    # the null-space part of the wheels' momenta the start gives (more than three wheels)
    _, W_init = wheels.initial(scenario)
    hk0 = wheels.wheel_momenta(np.array(scenario.initial.angular_velocity, dtype=float), W_init, scenario)
    null = hk0 - P @ (A.T @ hk0)
    e1, e2 = _frames(n)
    psi = np.linspace(0.0, 2.0 * math.pi, PHASES, endpoint=False)
    c, sn = np.cos(psi)[None, :, None], np.sin(psi)[None, :, None]
    RtM = Mz * n[:, None, :] + H * (c * e1[:, None, :] + sn * e2[:, None, :])  # (D, P, 3) body frame
    h = RtM - s * (n @ Ic.T)[:, None, :]  # (1)
    hdot = -s * np.cross(n[:, None, :], RtM)
    hk = h @ P.T + null  # (D, P, k)
    W = hk / ia - s * (n @ A.T)[:, None, :]
    q = hdot @ P.T + w.friction * W
    with np.errstate(divide="ignore", invalid="ignore"):
        hi = np.minimum(T, T * (1.0 - W / W0))
        lo = np.maximum(-T, -T * (1.0 + W / W0))
        avail = np.where(q >= 0, hi, -lo)
        ratio = np.where(np.abs(q) <= 0, 0.0, np.abs(q) / np.maximum(avail, 1e-300))
        ratio = np.where(avail <= 0, np.where(np.abs(q) > 0, np.inf, 0.0), ratio)
    D = len(n)
    flat = ratio.reshape(D, -1)
    worst = np.argmax(flat, axis=1)
    return {"ratio": flat[np.arange(D), worst],
            "needed": np.abs(q).reshape(D, -1)[np.arange(D), worst],
            "available": np.maximum(avail, 0.0).reshape(D, -1)[np.arange(D), worst],
            "speed": np.abs(W).reshape(D, -1).max(axis=1),
            "peak": np.abs(q).reshape(D, -1).max(axis=1)}


def assess(scenario: Scenario, model: str = "rolling") -> Feasibility | None:
    """The bounds for ``scenario``'s start and claims (None where they do not apply: no wheels,
    or a floor that pushes back; see :func:`applies`)."""
    if not applies(scenario):
        return None
    w = scenario.wheels
    assert w is not None
    M = initial_momentum(scenario, model)
    s = scenario.spin_rate
    fixed = "line_of_sight" in scenario.law.guarantees or "line_of_sight" in scenario.checks.required
    direction = scenario.los_direction if fixed else "free"
    if fixed:
        n = np.array([[0.0, 0.0, 1.0 if direction == "up" else -1.0]])
    else:
        n = _sphere(DIRECTIONS)
    d = demand(M, s, n, scenario)
    limit = motors.NEAR_NO_LOAD * w.max_speed
    # the attitude that asks least: within the torque, then the slowest wheel
    score = np.maximum(d["ratio"], d["speed"] / limit)
    i = int(np.argmin(score))
    closed = None
    A = wheels.axes(scenario)
    if fixed and len(A) == 3 and np.allclose(np.abs(A), np.eye(3)) and w.friction == 0:
        closed = horizontal_limit(s, w.max_torque, w.inertia[0], w.max_speed)
    needed, available = float(d["needed"][i]), float(d["available"][i])
    if d["peak"][i] > w.max_torque:  # more than the stall torque itself: say that, plainly
        needed, available = float(d["peak"][i]), float(w.max_torque)
    return Feasibility(
        feasible=bool(d["ratio"][i] <= 1.0 and d["speed"][i] <= limit),
        momentum=(float(M[0]), float(M[1]), float(M[2])), horizontal=float(math.hypot(M[0], M[1])),
        spin=float(s), line_of_sight=direction, torque_needed=needed, torque_available=available,
        speed_needed=float(d["speed"][i]),
        speed_limit=float(limit), horizontal_limit=closed, model=model)
