"""The idealized models' right-hand sides: the paper's and exact rolling without slip, on the
level and (rolling) on a slope, as :mod:`.ideal` integrates them; and the one solve of the
rolling dynamics, (J + m r^2 (I - n n^T)) w' = b, for the right-hand side and the recorded
runs alike (:func:`solve_rolling`, :func:`angular_acceleration`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import ground
from ..control.answer import answered
from ..control.gains import Gains, clip3
from ..control.law import NO_MOMENTUM
from ..control.state import Memory
from ..scenario import Scenario

IDEAL_MODELS = ("paper", "rolling")


def plant_mass(scenario: Scenario, model: str) -> float:
    """The mass (kg) in the dynamics of ``model``: 0 for the paper's, m for rolling."""
    if model not in IDEAL_MODELS:
        raise ValueError(f"unknown idealized model {model!r}: use one of {IDEAL_MODELS}")
    return 0.0 if model == "paper" else scenario.robot.mass


def solve_rolling(b, n, J, mr2):  # type: ignore[no-untyped-def]
    """w' solving (J + mr2 (I - n n^T)) w' = b, component-wise (floats or arrays): the one
    copy of the solve, for the right-hand side (floats) and the recorded runs (arrays).

    Sherman-Morrison with D = J + mr2 I: M^-1 b = D^-1 b + mr2 D^-1 n (n.D^-1 b) / (1 - mr2 n.D^-1 n).
    For |n| = 1 the denominator is sum_i n_i^2 J_i / (J_i + mr2) >= min(J) / (min(J) + mr2) > 0,
    computed so (not as 1 - ...), so that it does not cancel to 0 when mr2 >> J.
    """
    (b1, b2, b3), (n1, n2, n3), (J1, J2, J3) = b, n, J
    D1, D2, D3 = 1.0 / (J1 + mr2), 1.0 / (J2 + mr2), 1.0 / (J3 + mr2)
    Db1, Db2, Db3 = D1 * b1, D2 * b2, D3 * b3
    Dn1, Dn2, Dn3 = D1 * n1, D2 * n2, D3 * n3
    k = mr2 * (n1 * Db1 + n2 * Db2 + n3 * Db3) / (n1 * J1 * Dn1 + n2 * J2 * Dn2 + n3 * J3 * Dn3)
    return Db1 + k * Dn1, Db2 + k * Dn2, Db3 + k * Dn3


def angular_acceleration(
    R: np.ndarray, omega: np.ndarray, tau: np.ndarray, inertia: np.ndarray, mr2: float, *,
    normal: tuple[float, float, float] | None = None, mgr: float = 0.0,
) -> np.ndarray:
    """w' (..., 3) solving (J + mr2 (I - n n^T)) w' = tau - w x J w, n = R^T e3 (see
    :func:`solve_rolling`); on a slope of ``normal`` n_p, n = R^T n_p and gravity's moment
    about the contact point (``mgr`` = m g r) joins tau."""
    J = np.asarray(inertia, dtype=float)
    b = np.asarray(tau, dtype=float) - np.cross(omega, J * omega)
    if normal is None:
        n = np.asarray(R)[..., 2, :]
    else:
        Rm = np.asarray(R)
        n = np.einsum("...ji,j->...i", Rm, np.asarray(normal))
        b = b + ground.gravity_moment(Rm, normal, mgr)
    out = solve_rolling(np.moveaxis(b, -1, 0), np.moveaxis(n, -1, 0), tuple(J), mr2)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def _applied(scenario: Scenario, memory: Memory | None = None) -> Callable[..., tuple[float, float, float]]:
    """The torque applied at (t, x, y, R, w): the scenario's law (no wheels: h = 0), within the
    torque limit; a law that fails raises :class:`LawError` (``answered``, strict). A law with
    state runs through ``memory`` (its state set by the caller, its rate left there)."""
    gains = Gains.from_scenario(scenario)
    values, name = gains.values, gains.law.name
    law = (gains.law.bound(NO_MOMENTUM) if memory is None
           else lambda x, y, R, w, *v: memory(x, y, R, w, v))
    lim = gains.torque_limit

    def applied(t: float, px: float, py: float, R: tuple, w: tuple) -> tuple[float, float, float]:
        tau = answered(name, law, t, px, py, R, w, *values)
        assert tau is not None  # strict: a failure raised
        t1, t2, t3 = tau
        if lim is not None:
            t1, t2, t3 = clip3(t1, t2, t3, lim)
        return t1, t2, t3

    return applied


def rhs_factory(scenario: Scenario, model: str, *, memory: Memory | None = None
                ) -> Callable[[float, np.ndarray], np.ndarray]:
    """The ODE right-hand side f(t, y) on y = (x, y, R row-major (9), w (3)); floats inside.

    The control is the scenario's law (``controller.law``); a law that raises, or returns
    anything but three finite numbers, raises :class:`LawError` naming the time and state.
    A law with state runs through ``memory`` (see :func:`with_state`).
    """
    n = sloped(scenario, model)
    if n is not None:
        return _sloped_rhs(scenario, model, n, memory)
    applied = _applied(scenario, memory)
    r = scenario.robot.radius
    J1, J2, J3 = scenario.robot.inertia
    mr2 = plant_mass(scenario, model) * r * r

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        px, py, r11, r12, r13, r21, r22, r23, r31, r32, r33, w1, w2, w3 = y.tolist()
        R = (r11, r12, r13, r21, r22, r23, r31, r32, r33)
        t1, t2, t3 = applied(t, px, py, R, (w1, w2, w3))
        b = (t1 - (w2 * J3 * w3 - w3 * J2 * w2), t2 - (w3 * J1 * w1 - w1 * J3 * w3),
             t3 - (w1 * J2 * w2 - w2 * J1 * w1))
        a1, a2, a3 = solve_rolling(b, (r31, r32, r33), (J1, J2, J3), mr2)
        return np.array(
            [
                r * (w1 * r21 + w2 * r22 + w3 * r23),
                -r * (w1 * r11 + w2 * r12 + w3 * r13),
                # R' = R hat(w): row i is (ri2 w3 - ri3 w2, ri3 w1 - ri1 w3, ri1 w2 - ri2 w1)
                r12 * w3 - r13 * w2, r13 * w1 - r11 * w3, r11 * w2 - r12 * w1,
                r22 * w3 - r23 * w2, r23 * w1 - r21 * w3, r21 * w2 - r22 * w1,
                r32 * w3 - r33 * w2, r33 * w1 - r31 * w3, r31 * w2 - r32 * w1,
                a1, a2, a3,
            ]
        )

    return rhs


def sloped(scenario: Scenario, model: str) -> tuple[float, float, float] | None:
    """The floor's normal where ``model`` sees a slope (the rolling model on a tilted floor),
    else None: the paper's model knows no gravity and keeps its level kinematics."""
    return scenario.ground.tilted if model == "rolling" else None


def _sloped_rhs(scenario: Scenario, model: str, n: tuple[float, float, float], memory: Memory | None = None
                ) -> Callable[[float, np.ndarray], np.ndarray]:
    """The rolling model on a slope: x' = (Omega x r n_p)_xy, and gravity's moment about the
    contact point joins the torque (:func:`spherebot_mj.ground.rolling_terms`)."""
    applied = _applied(scenario, memory)
    r = scenario.robot.radius
    J1, J2, J3 = scenario.robot.inertia
    mass = plant_mass(scenario, model)
    mr2, mgr = mass * r * r, mass * scenario.simulation.gravity * r

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        px, py, r11, r12, r13, r21, r22, r23, r31, r32, r33, w1, w2, w3 = y.tolist()
        R = (r11, r12, r13, r21, r22, r23, r31, r32, r33)
        t1, t2, t3 = applied(t, px, py, R, (w1, w2, w3))
        (vx, vy), nb, (g1, g2, g3) = ground.rolling_terms(R, (w1, w2, w3), n, r, mgr)
        b = (t1 + g1 - (w2 * J3 * w3 - w3 * J2 * w2), t2 + g2 - (w3 * J1 * w1 - w1 * J3 * w3),
             t3 + g3 - (w1 * J2 * w2 - w2 * J1 * w1))
        a1, a2, a3 = solve_rolling(b, nb, (J1, J2, J3), mr2)
        return np.array([
            vx, vy,
            r12 * w3 - r13 * w2, r13 * w1 - r11 * w3, r11 * w2 - r12 * w1,
            r22 * w3 - r23 * w2, r23 * w1 - r21 * w3, r21 * w2 - r22 * w1,
            r32 * w3 - r33 * w2, r33 * w1 - r31 * w3, r31 * w2 - r32 * w1,
            a1, a2, a3,
        ])

    return rhs


def with_state(plain: Callable[[float, np.ndarray], np.ndarray], memory: Memory,
               m: int) -> Callable[[float, np.ndarray], np.ndarray]:
    """The right-hand side on (y, z): the model's ``plain`` one on y (its first ``m`` entries),
    its law reading the state z (the rest) through ``memory``, then z' = the law's rate."""

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        memory.z = tuple(y[m:].tolist())
        dy = plain(t, y[:m])
        return np.concatenate([dy, memory.rate])

    return rhs


__all__ = ["IDEAL_MODELS", "angular_acceleration", "plant_mass", "rhs_factory", "sloped", "solve_rolling",
           "with_state"]
