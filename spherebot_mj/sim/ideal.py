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

import functools
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import DOP853

from .. import ground, so3
from ..control.answer import answered, check_start
from ..control.gains import Gains, saturate
from ..control.state import Memory
from ..errors import DivergenceError, LawError
from ..scenario import Scenario
from . import divergence, ideal_guard, ideal_wheels
from .ideal_rhs import angular_acceleration, plant_mass, rhs_factory, sloped, with_state
from .trajectory import Trajectory

RTOL = 1e-10
ATOL = 1e-10
_CHUNKS = 20  # progress reports a run


def simulate(
    scenario: Scenario,
    model: str = "rolling",
    *,
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Integrate the ``paper`` or ``rolling`` model of ``scenario`` on its output grid.

    The control is the scenario's law (``controller.law``), continuous in time: the solver
    calls it at trial states of its own choosing, so a law must be a pure function of its
    arguments (the torques recorded on the grid are the law at the recorded states).

    Args:
      progress: called with the simulated time (s) as integration proceeds (about 20 times
        a run); an exception it raises is the caller's and propagates unchanged.
    Returns:
      A Trajectory; extras ``angular_acceleration`` (N, 3) and, for rolling,
      ``mu_required`` (N,); a law with state: ``law_state`` (N, n), its state integrated with
      the model's (DOP853). info: orthogonality_drift, nfev, steps, wall_time_s.
    Raises:
      DivergenceError: the state or its acceleration left MuJoCo's bounds
        (:data:`~.divergence.MAX_VALUE`) or stopped being finite, the solver failed, or it
        needed more than :data:`~.divergence.MAX_STEPS_PER_SECOND` steps per simulated
        second; ``.partial`` holds the samples computed so far.
      LawError: the law raised, or returned other than three finite numbers (with the time
        and state; ``.partial`` as above).
    """
    mass = plant_mass(scenario, model)
    start = time.perf_counter()
    wheeled = scenario.wheels is not None
    memory = Memory(scenario.law) if scenario.law.stateful else None  # the state joins the ODE's
    plain = (ideal_wheels.rhs_factory(scenario, mass, memory=memory) if wheeled
             else rhs_factory(scenario, model, memory=memory))
    t_grid = scenario.sample_times
    y0 = np.concatenate(
        [scenario.initial.position, np.ravel(scenario.initial.rotation), scenario.initial.angular_velocity,
         ideal_wheels.initial_state(scenario) if wheeled else []]
    )
    if memory is not None:
        plain = with_state(plain, memory, len(y0))
        y0 = np.concatenate([y0, scenario.law.state0])
    rhs = ideal_guard.Guarded(plain)  # a law fed a state that blew up: the model diverged
    who = f"{scenario.name}/{model}"
    rows = [y0]
    report = max(1, (len(t_grid) - 1) // _CHUNKS)  # samples between progress reports
    budget = divergence.MAX_STEPS_PER_SECOND
    solver = None

    def partial(*, failed_at: float | None = None) -> Trajectory:
        if solver is not None and failed_at is not None:  # the samples of the failed step before it
            todo = t_grid[len(rows):][t_grid[len(rows):] <= failed_at]
            rows.extend(ideal_guard.samples_up_to(rhs.rhs, solver.t, solver.y, todo, rtol=RTOL, atol=ATOL))
        return _trajectory(scenario, model, mass, np.array(rows), t_grid, {}, strict=False)

    def diverged(t: float, why: str) -> DivergenceError:
        return DivergenceError(f"{who}: the {model} model diverged by t = {t:.4f} s ({why}); check "
                               "the gains, the torque the law asks for and the initial state",
                               partial=partial())

    beyond = f"the state is beyond {divergence.MAX_VALUE:g} or not finite"
    try:
        check_start(scenario.law, scenario)  # a law that cannot answer, or keeps state: one line, now
        solver = DOP853(rhs, 0.0, y0, float(t_grid[-1]), rtol=RTOL, atol=ATOL)
        steps, i = 0, 1
        while i < len(t_grid):
            with np.errstate(over="ignore", invalid="ignore"):  # a divergence is said once, below
                message = solver.step()
            steps += 1
            if solver.status == "failed":
                raise diverged(solver.t, f"the solver failed: {message}")
            if not ideal_guard.within(solver.y):
                raise diverged(solver.t, beyond)
            if steps > budget * (solver.t + 0.5):
                raise diverged(solver.t, f"the solver needed {steps} steps for {solver.t:.3g} s, beyond its "
                                         f"budget of {budget} steps per simulated second: the dynamics are "
                                         "too fast or too stiff")
            j = int(np.searchsorted(t_grid, solver.t, side="right"))
            if j > i:
                dense = solver.dense_output()
                rows.extend(dense(t_grid[i:j]).T if j - i > 1 else [dense(t_grid[i])])
                before, i = i, j
                if progress is not None and (i - 1) // report > (before - 1) // report:
                    progress(float(t_grid[i - 1]))
        info = {"nfev": solver.nfev, "steps": steps, "rtol": RTOL, "atol": ATOL,
                "wall_time_s": time.perf_counter() - start}
        return _trajectory(scenario, model, mass, np.array(rows), t_grid, info)  # the law at each sample
    except ideal_guard.Diverged as exc:
        raise diverged(exc.t, beyond) from None
    except LawError as exc:
        raise LawError(f"{who}: {exc}", partial=partial(failed_at=rhs.last_t)) from exc.__cause__


def recorded_torques(gains: Gains, x: np.ndarray, y: np.ndarray, R: np.ndarray, w: np.ndarray,
                     t: np.ndarray, *, strict: bool = True, z: np.ndarray | None = None) -> np.ndarray:
    """The law's torque (N, 3), N m, at each recorded state, actuator limits applied.

    Built-in laws are evaluated on the arrays at once; a user's law sample by sample on
    floats, as the solver called it (so a law that only takes floats works). With
    ``strict`` a failure raises :class:`LawError` at its sample; otherwise (a partial run,
    whose last state may be what failed) its row is NaN. A law with state reads its state
    ``z`` (N, n) at each sample.
    """
    n = len(x)
    memory = Memory(gains.law) if gains.law.stateful else None
    if gains.law.builtin and memory is None:
        entries = [R[:, i, j] for i in range(3) for j in range(3)]
        with np.errstate(all="ignore"):
            out = gains.torque(x, y, entries, [w[:, k] for k in range(3)])
        tau = np.column_stack(np.broadcast_arrays(*out, x))[:, :3]
        return saturate(tau, gains)
    tau = np.full((n, 3), np.nan)
    law: Callable[..., Any] = gains.torque
    if memory is not None:
        law = functools.partial(_through, memory, gains.values)
    for i in range(n):
        xi, yi, Ri, wi = float(x[i]), float(y[i]), tuple(R[i].ravel().tolist()), tuple(w[i].tolist())
        if memory is not None and z is not None:
            memory.z = tuple(z[i].tolist())
        with np.errstate(all="ignore"):  # a failing law's NaN is said by answered, once
            ok = answered(gains.law.name, law, float(t[i]), xi, yi, Ri, wi, strict=strict)
        if ok is not None:
            tau[i] = ok
    return saturate(tau, gains)


def _through(memory: Memory, values: tuple[float, ...], x: float, y: float, R: Any, w: Any) -> Any:
    """The law with state at (x, y, R, w) and the memory's state, as ``gains.torque`` is called."""
    return memory(x, y, R, w, values)


def _trajectory(
    scenario: Scenario, model: str, mass: float, Y: np.ndarray, t_grid: np.ndarray, info: dict,
    *, strict: bool = True,
) -> Trajectory:
    n = len(Y)
    R_raw = Y[:, 2:11].reshape(n, 3, 3)
    info = dict(info, orthogonality_drift=float(so3.orthogonality_error(R_raw).max(initial=0.0)))
    R = so3.orthonormalize(R_raw) if n else R_raw
    omega = Y[:, 11:14]
    gains = Gains.from_scenario(scenario)
    r, g = scenario.robot.radius, scenario.simulation.gravity
    slope = sloped(scenario, model)
    tilt = scenario.ground.tilted  # the centre's height over the floor (the paper's model: for display)
    z = np.full(n, r) if tilt is None else ground.height(Y[:, 0], Y[:, 1], tilt) + r / tilt[2]
    position = np.column_stack([Y[:, 0], Y[:, 1], z])
    nz = len(scenario.law.state_names)
    Z = Y[:, Y.shape[1] - nz:] if nz else None  # a law with state: its state, the ODE's last entries
    if scenario.wheels is not None:
        got = ideal_wheels.record(scenario, mass, R, omega, Y[:, 14:Y.shape[1] - nz], Y[:, 0], Y[:, 1],
                                  t_grid[:n], strict=strict, z=Z)
        tau, wdot = got.pop("torque"), got.pop("angular_acceleration")
        extras = {"angular_acceleration": wdot, **got}
    else:
        tau = recorded_torques(gains, Y[:, 0], Y[:, 1], R, omega, t_grid[:n], strict=strict, z=Z)
        wdot = angular_acceleration(R, omega, tau, np.asarray(scenario.robot.inertia), mass * r * r,
                                    normal=slope, mgr=mass * g * r)
        extras = {"angular_acceleration": wdot}
    if model == "rolling":
        spatial = np.einsum("nij,nj->ni", R, wdot)
        if slope is None:
            extras["mu_required"] = r * np.linalg.norm(spatial[:, :2], axis=1) / g
        else:  # the centre's acceleration r Omega' x n_p (n_p constant), against the slope
            extras["mu_required"] = ground.friction_needed(r * np.cross(spatial, slope), slope, g)
    if Z is not None:
        extras["law_state"] = Z.copy()
    return Trajectory(
        t=t_grid[:n], position=position, rotation=R, angular_velocity=omega, torque=tau,
        model=model, scenario=scenario, extras=extras, info=info,
    )
