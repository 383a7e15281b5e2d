"""The idealized models: the paper's and exact rolling without slip.

Both share the paper's kinematics (r1, r2, r3 the rows of R):

    x' = r w.r2,   y' = -r w.r1,   R' = R hat(w)

and differ in the dynamics (n = R^T e3, the world vertical in body coordinates):

    paper:    J w' = tau - w x J w                         (the ground exerts no torque)
    rolling:  (J + m r^2 (I - n n^T)) w' = tau - w x J w   (contact force F = m v' at -r e3)

With m = 0 the rolling model is the paper's. The rolling model also predicts the
friction coefficient that rolling needs, mu_required = r |(I - e3 e3^T) R w'| / g.

Integration: scipy's DOP853 (8th order) on the 14 states (x, y, R as 9 numbers,
w) with rtol = atol = 1e-10 (:data:`RTOL`, :data:`ATOL`); R is not constrained
during integration, its drift ``max ||R^T R - I||_F`` is reported as
``info["orthogonality_drift"]`` (typically ~1e-9 over 40 s), and the stored R is
re-orthonormalized (polar factor). Output on the scenario's uniform grid.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .. import so3
from ..control.gains import Gains, clip3, saturate
from ..control.law import three_torques
from ..errors import CallbackError, DivergenceError
from ..scenario import Scenario
from .trajectory import Trajectory

RTOL = 1e-10
ATOL = 1e-10
IDEAL_MODELS = ("paper", "rolling")
_CHUNKS = 20  # integration is split for progress reports


def plant_mass(scenario: Scenario, model: str) -> float:
    """The mass (kg) in the dynamics of ``model``: 0 for the paper's, m for rolling."""
    if model not in IDEAL_MODELS:
        raise ValueError(f"unknown idealized model {model!r}: use one of {IDEAL_MODELS}")
    return 0.0 if model == "paper" else scenario.robot.mass


def solve_rolling(b, n, J, mr2):  # type: ignore[no-untyped-def]
    """w' solving (J + mr2 (I - n n^T)) w' = b, component-wise (floats or arrays): the one
    copy of the solve, for the right-hand side (floats) and the recorded runs (arrays).

    Sherman-Morrison with D = J + mr2 I: M^-1 b = D^-1 b + mr2 D^-1 n (n.D^-1 b) / (1 - mr2 n.D^-1 n);
    the denominator is >= min(J) / (min(J) + mr2) > 0 for |n| = 1.
    """
    (b1, b2, b3), (n1, n2, n3), (J1, J2, J3) = b, n, J
    D1, D2, D3 = 1.0 / (J1 + mr2), 1.0 / (J2 + mr2), 1.0 / (J3 + mr2)
    Db1, Db2, Db3 = D1 * b1, D2 * b2, D3 * b3
    Dn1, Dn2, Dn3 = D1 * n1, D2 * n2, D3 * n3
    k = mr2 * (n1 * Db1 + n2 * Db2 + n3 * Db3) / (1.0 - mr2 * (n1 * Dn1 + n2 * Dn2 + n3 * Dn3))
    return Db1 + k * Dn1, Db2 + k * Dn2, Db3 + k * Dn3


def angular_acceleration(
    R: np.ndarray, omega: np.ndarray, tau: np.ndarray, inertia: np.ndarray, mr2: float
) -> np.ndarray:
    """w' (..., 3) solving (J + mr2 (I - n n^T)) w' = tau - w x J w, n = R^T e3 (see
    :func:`solve_rolling`)."""
    J = np.asarray(inertia, dtype=float)
    b = np.asarray(tau, dtype=float) - np.cross(omega, J * omega)
    n = np.asarray(R)[..., 2, :]
    out = solve_rolling(np.moveaxis(b, -1, 0), np.moveaxis(n, -1, 0), tuple(J), mr2)
    return np.stack(np.broadcast_arrays(*out), axis=-1)


def rhs_factory(scenario: Scenario, model: str) -> Callable[[float, np.ndarray], np.ndarray]:
    """The ODE right-hand side f(t, y) on y = (x, y, R row-major (9), w (3)); floats inside.

    The control is the scenario's law (``controller.law``); a law that returns anything
    but three finite numbers raises :class:`CallbackError` naming the time and state.
    """
    gains = Gains.from_scenario(scenario)
    law, values = gains.law.function, gains.values
    r = scenario.robot.radius
    J1, J2, J3 = scenario.robot.inertia
    mr2 = plant_mass(scenario, model) * r * r
    lim = gains.torque_limit

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        px, py, r11, r12, r13, r21, r22, r23, r31, r32, r33, w1, w2, w3 = y.tolist()
        R = (r11, r12, r13, r21, r22, r23, r31, r32, r33)
        out = law(px, py, R, (w1, w2, w3), *values)
        tau = three_torques(out)
        if tau is None:
            raise CallbackError(f"law '{gains.law.name}' returned {out!r} at t = {_t:.4f} s, not three "
                                f"finite torques (x = {px:.4g}, y = {py:.4g}, "
                                f"w = [{w1:.4g}, {w2:.4g}, {w3:.4g}])")
        t1, t2, t3 = tau
        if lim is not None:
            t1, t2, t3 = clip3(t1, t2, t3, lim)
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


def simulate(
    scenario: Scenario,
    model: str = "rolling",
    *,
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Integrate the ``paper`` or ``rolling`` model of ``scenario`` on its output grid.

    The control is the scenario's law (``controller.law``), continuous in time.

    Args:
      progress: called with the simulated time (s) as integration proceeds.
    Returns:
      A Trajectory; extras ``angular_acceleration`` (N, 3) and, for rolling,
      ``mu_required`` (N,). info: orthogonality_drift, nfev, wall_time_s.
    Raises:
      DivergenceError: the solver failed or the state became non-finite; ``.partial``
      holds the samples computed so far.
      CallbackError: the law raised, or returned other than three finite numbers
        (with the time and state; ``.partial`` as above).
    """
    mass = plant_mass(scenario, model)
    start = time.perf_counter()
    rhs = rhs_factory(scenario, model)
    t_grid = scenario.sample_times
    y0 = np.concatenate(
        [scenario.initial.position, np.ravel(scenario.initial.rotation), scenario.initial.angular_velocity]
    )
    cuts = np.unique(np.linspace(0, len(t_grid) - 1, _CHUNKS + 1).astype(int))
    ys, nfev = [y0[None, :]], 0
    for i0, i1 in zip(cuts[:-1], cuts[1:]):
        a, b = t_grid[i0], t_grid[i1]
        try:
            sol = solve_ivp(
                rhs, (a, b), ys[-1][-1], method="DOP853", t_eval=t_grid[i0 + 1 : i1 + 1],
                rtol=RTOL, atol=ATOL,
            )
        except Exception as exc:
            partial = _trajectory(scenario, model, mass, np.concatenate(ys), t_grid, {})
            if isinstance(exc, CallbackError):
                raise CallbackError(f"{scenario.name}/{model}: {exc}", partial=partial) from None
            raise CallbackError(
                f"{scenario.name}/{model}: law '{scenario.law.name}' raised between t = {a:.3f} and "
                f"{b:.3f} s: {type(exc).__name__}: {exc}", partial=partial) from exc
        nfev += sol.nfev
        chunk = sol.y.T
        if sol.status != 0 or not np.all(np.isfinite(chunk)) or np.abs(chunk).max() > 1e8:
            partial = _trajectory(scenario, model, mass, np.concatenate(ys), t_grid, {})
            raise DivergenceError(
                f"{scenario.name}/{model}: the {model} model diverged before t = {b:.3f} s "
                f"({sol.message.strip() or 'state not finite'}); check gains and initial state",
                partial=partial,
            )
        ys.append(chunk)
        if progress is not None:
            progress(float(b))
    info = {"nfev": nfev, "rtol": RTOL, "atol": ATOL, "wall_time_s": time.perf_counter() - start}
    return _trajectory(scenario, model, mass, np.concatenate(ys), t_grid, info)


def _trajectory(
    scenario: Scenario, model: str, mass: float, Y: np.ndarray, t_grid: np.ndarray, info: dict,
) -> Trajectory:
    n = len(Y)
    R_raw = Y[:, 2:11].reshape(n, 3, 3)
    info = dict(info, orthogonality_drift=float(so3.orthogonality_error(R_raw).max(initial=0.0)))
    R = so3.orthonormalize(R_raw)
    omega = Y[:, 11:14]
    gains = Gains.from_scenario(scenario)
    r, g = scenario.robot.radius, scenario.simulation.gravity
    position = np.column_stack([Y[:, 0], Y[:, 1], np.full(n, r)])
    entries = [R[:, i, j] for i in range(3) for j in range(3)]
    w = [omega[:, k] for k in range(3)]
    with np.errstate(all="ignore"):  # a partial run's last state may be what failed
        tau = np.column_stack(np.broadcast_arrays(*gains.torque_batch(Y[:, 0], Y[:, 1], entries, w), Y[:, 0]))
    tau = saturate(tau[:, :3], gains)
    wdot = angular_acceleration(R, omega, tau, np.asarray(scenario.robot.inertia), mass * r * r)
    extras = {"angular_acceleration": wdot}
    if model == "rolling":
        spatial = np.einsum("nij,nj->ni", R, wdot)
        extras["mu_required"] = r * np.linalg.norm(spatial[:, :2], axis=1) / g
    return Trajectory(
        t=t_grid[:n], position=position, rotation=R, angular_velocity=omega, torque=tau,
        model=model, scenario=scenario, extras=extras, info=info,
    )
