"""The MJX sweep engine: many robots stepped at once by MuJoCo XLA, on whatever device
JAX has (``JAX_PLATFORMS``: a GPU where one is present, else the CPU).

The same contract as :mod:`.engine` (:mod:`.batch`: a :class:`~.batch.BatchResult` per batch, the same
metric formulas), so sweeps give the same table, verdicts and report:

* **Physics.** ``mjx.step`` (MJX-JAX) on each robot's own model (mass, inertia, radius,
  friction, gravity, torque limits), ``jax.vmap`` over robots, ``jax.lax.scan`` over steps,
  compiled once per batch shape. MJX supports this model's free joint, sphere-plane
  contact, elliptic cone, condim 3, impratio, Newton solver and the euler, implicitfast
  and RK4 integrators.
* **Controller.** The scenario's law, traced by JAX: the very function numba compiles,
  with ``np`` and ``math`` in its module bound to ``jax.numpy`` while tracing. The torque
  is computed before each step and held over it (as the numpy path of :mod:`.engine`
  does; under RK4 the C engine instead evaluates it at each of the 4 stages). Controller
  rate and noise as in :mod:`spherebot_mj.control.sensing`, with the same noise draws.
* **Diagnostics.** Slip and friction utilization from the state and the centre's
  acceleration, as the C engine computes them (the contact force is m (a - g)).
* **Divergence.** A robot whose state stops being finite is marked diverged at the
  first second at which it is seen; MJX raises no MuJoCo warnings.
* **Precision.** ``float32`` (JAX's default, fast on GPUs) or ``float64``
  (``jax_enable_x64``, which is process-wide: see :func:`simulate_batch`).
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
import types
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import so3
from ..control import cache, sensing
from ..control.answer import check_start
from ..control.gains import Gains
from ..control.law import Law
from ..errors import EngineError, LawError
from ..scenario import Scenario
from .batch import BatchEngine, BatchResult, structure_key
from .batch_metrics import sample_metrics
from .model import compile_model, initial_state, physics_key

PRECISIONS = ("float32", "float64")
INSTALL = "pip install 'spherebot-mj[mjx]' (mujoco-mjx and jax)"
BLOCK_SECONDS = 1.0  # simulated time per compiled call: progress and divergence checks


def modules() -> tuple[Any, Any, Any]:
    """(jax, jax.numpy, mujoco.mjx), or a one-line EngineError saying what to install."""
    import contextlib
    import io
    import logging

    try:
        import jax
        import jax.numpy as jnp
        # MJX reports an absent MuJoCo Warp (an optional backend) on import: not our news
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            previous = logging.root.manager.disable
            logging.disable(logging.WARNING)
            try:
                from mujoco import mjx
            finally:
                logging.disable(previous)
    except ImportError as exc:
        raise EngineError(f"--engine mjx needs {INSTALL}: {exc}") from None
    if not jax.config.jax_compilation_cache_dir:  # type: ignore[attr-defined]  # compile once (control/cache.py), unless the user chose
        where = cache.subfolder(f"xla-jax-{jax.__version__}")
        if where is not None:
            jax.config.update("jax_compilation_cache_dir", str(where))
    return jax, jnp, mjx


def device() -> str:
    """The JAX device that runs the engine, in words (e.g. ``cpu:0 (cpu)``)."""
    jax, _, _ = modules()
    try:
        d = jax.devices()[0]
    except Exception as exc:  # noqa: BLE001 - e.g. JAX_PLATFORMS=cuda without a GPU
        msg = " ".join(str(exc).split())[:200] or type(exc).__name__
        platforms = os.environ.get("JAX_PLATFORMS", "")
        raise EngineError(f"JAX has no usable device (JAX_PLATFORMS={platforms!r}): {msg}; unset "
                          "JAX_PLATFORMS or set it to cpu") from None
    return f"{d.platform}:{d.id} ({getattr(d, 'device_kind', '')})"


SUPPORTED = {"integrator": ("euler", "implicitfast", "rk4"), "solver": ("newton", "cg")}
# the scenario keys check_supported reads (a sweep varying one is checked run by run)
CHECKED_KEYS = ("simulation.integrator", "simulation.solver", "simulation.noslip_iterations",
                "contact.condim", "contact.cone", "actuators.kind", "sensing.state")


def check_supported(s: Scenario) -> None:
    """A one-line EngineError for a scenario MJX-JAX cannot simulate as asked."""
    sim = s.simulation
    if s.sensing is not None and s.sensing.estimated:
        raise EngineError(f"{s.name}: [sensing] state = \"estimated\" is not in the MJX engine (it reads the "
                          "truth): use --engine mujoco, whose robots each run their own estimator")
    if s.law.stateful:
        raise EngineError(f"{s.name}: law '{s.law.name}' has state ({', '.join(s.law.state_names)}), which "
                          "the MJX engine does not carry: use --engine mujoco (or simulate, validate)")
    if s.wheels is not None:
        raise EngineError(f"{s.name}: reaction wheels are not in the MJX engine (its controller applies "
                          "body torques): use --engine mujoco")
    if s.ground.tilted is not None:
        raise EngineError(f"{s.name}: a sloped floor (ground.slope_deg = {s.ground.slope_deg:g}) is not in "
                          "the MJX engine yet: use --engine mujoco")
    if not s.ground.plain:
        raise EngineError(f"{s.name}: friction patches, obstacles and bumps (ground.patches, "
                          "ground.obstacles, ground.roughness_*) "
                          "are not in the MJX engine yet: use --engine mujoco")
    for key, allowed in SUPPORTED.items():
        if getattr(sim, key) not in allowed:
            raise EngineError(f"{s.name}: simulation.{key} = {getattr(sim, key)!r} is not in MJX-JAX "
                              f"(it has {', '.join(allowed)}): change it, or use --engine mujoco")
    if sim.noslip_iterations:
        raise EngineError(f"{s.name}: simulation.noslip_iterations = {sim.noslip_iterations}: MJX-JAX "
                          "has no no-slip pass; set it to 0 or use --engine mujoco")
    if s.contact.condim == 1 and s.contact.cone == "elliptic":
        raise EngineError(f"{s.name}: contact.condim = 1 with an elliptic cone is not in MJX-JAX: "
                          "use cone = \"pyramidal\" or --engine mujoco")


def traced_law(law: Law) -> Callable[..., Any]:
    """``law.function`` with the numpy and math modules it names bound to ``jax.numpy``,
    checked to trace; a one-line EngineError names the law and why it does not."""
    jax, jnp, _ = modules()
    shim = types.SimpleNamespace(**{k: getattr(jnp, k) for k in dir(jnp) if not k.startswith("_")})
    shim.pi, shim.e = math.pi, math.e  # type: ignore[attr-defined]
    f = _rebound(law.function, shim, {})
    z = jax.ShapeDtypeStruct((), jnp.float32)
    try:
        extra = [(z,) * 3] if law.uses_momentum else []
        out = jax.eval_shape(lambda x, y, R, w, *v: f(x, y, R, w, *v), z, z, (z,) * 9, (z,) * 3, *extra,
                             *([z] * len(law.params)))
        if len(out) != 3:
            raise ValueError(f"it returns {len(out)} values, not three torques")
    except Exception as exc:  # noqa: BLE001 - any tracing failure becomes one line
        msg = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise EngineError(f"law '{law.name}' cannot be traced by JAX ({type(exc).__name__}: {msg}); "
                          "write it in plain arithmetic (+ - * /, np.sqrt, no branches on the "
                          "state) or run the sweep with --engine mujoco") from None
    return f


def _rebound(fn: Any, shim: Any, seen: dict[Any, Any]) -> Any:
    """``fn`` with ``np`` and ``math`` bound to ``shim`` (jax.numpy), and so the helpers of its
    module it calls (and the built-in laws' helpers, as los_budget's ``line_of_sight``)."""
    import inspect

    if fn in seen:
        return seen[fn]
    glob = dict(fn.__globals__)
    f = types.FunctionType(fn.__code__, glob, fn.__name__, fn.__defaults__, fn.__closure__)
    f.__kwdefaults__ = fn.__kwdefaults__
    seen[fn] = f
    for name, value in fn.__globals__.items():
        if value is np or value is math:
            glob[name] = shim
        elif inspect.isfunction(value) and name in fn.__code__.co_names and (
                value.__module__ == fn.__module__ or value.__module__.startswith("spherebot_mj.control.")):
            glob[name] = _rebound(value, shim, seen)
    return f


def _stack(jax: Any, trees: list[Any]) -> Any:
    return jax.tree.map(lambda *xs: np.stack(xs), *trees)


_BLOCKS: dict[tuple, Callable[..., Any]] = {}


def _block_function(law: Callable[..., Any], name: str, fingerprint: str, *, hold: int, noisy: bool,
                    k: int, block: int, momentum: bool = False,
                    precision: str, nparams: int, rk4: bool) -> Callable[..., Any]:
    """The compiled step of ``block`` samples for all robots (vmapped), made once per law
    (its code's fingerprint) and batch layout in this process (compiling costs seconds on
    a CPU; jax.jit then keeps one executable per batch shape)."""
    key = (name, fingerprint, hold, noisy, k, block, precision, nparams, rk4, momentum)
    if key in _BLOCKS:
        return _BLOCKS[key]
    jax, jnp, mjx = modules()
    dtype = jnp.float64 if precision == "float64" else jnp.float32

    def robot_block(m: Any, d: Any, tau: Any, step0: Any, fail: Any, vals: Any, nz: Any, u0: Any,
                    sg: Any) -> Any:
        """One robot, ``block`` samples of ``k`` steps: the state at each sample, the
        acceleration of its first step, and the carry. ``fail`` (14,): the time (inf: never)
        and the state (qpos, qvel) at which the law first returned a torque that is not
        finite; from then on, as in the C engine, no torque is applied."""

        def one_step(carry: Any, _: Any) -> Any:
            d, tau, i, fail = carry
            q, v = d.qpos, d.qvel
            x, y, quat, w = q[0], q[1], (q[3], q[4], q[5], q[6]), (v[3], v[4], v[5])
            if noisy:
                x, y, quat, w = sensing.perturb(x, y, quat, w, nz[i // hold - u0], (sg[0], sg[1], sg[2]))

            extra = [(0.0 * x, 0.0 * x, 0.0 * x)] if momentum else []  # no wheels in MJX: h = 0
            new = jnp.stack(law(x, y, so3.quat_entries(*quat), w, *extra, *[vals[p] for p in range(nparams)]))
            update = i % hold == 0
            first = update & ~jnp.all(jnp.isfinite(new)) & ~(fail[0] < jnp.inf)
            fail = jnp.where(first, jnp.concatenate([d.time[None], q, v]).astype(dtype), fail)
            tau = jnp.where(fail[0] < jnp.inf, jnp.zeros_like(tau), jnp.where(update, new.astype(dtype), tau))
            d = mjx.step(m, d.replace(ctrl=tau))
            return (d, tau, i + 1, fail), None

        def one_sample(carry: Any, _: Any) -> Any:
            d = carry[0]
            q, v = d.qpos, d.qvel
            carry, _ = one_step(carry, None)
            if rk4:  # RK4 leaves its last stage's qacc: the acceleration at the sample's state
                acc = mjx.forward(m, d.replace(ctrl=carry[1])).qacc[0:3]
            else:  # the step's acceleration is that of the state it started from
                acc = carry[0].qacc[0:3]
            carry, _ = jax.lax.scan(one_step, carry, None, length=k - 1)
            return carry, (q, v, acc)

        (d, tau, i, fail), out = jax.lax.scan(one_sample, (d, tau, step0, fail), None, length=block)
        return d, tau, i, fail, out

    _BLOCKS[key] = fn = jax.jit(jax.vmap(robot_block, in_axes=(0, 0, 0, 0, 0, 0, 0, None, 0)))
    return fn


PER_ROBOT = ("position_error", "spin_error", "los_tilt_deg", "slip_speed", "friction_utilization",
             "penetration", "normal_force_over_weight", "final_angular_velocity", "qpos",
             "qvel")  # BatchResult's arrays with a robot axis


def _law_failure(law: Law, gains: Gains, j: int, fail: np.ndarray) -> str:
    """The message of robot ``j`` whose law returned a torque that was not finite at the
    time and state ``fail`` (t, qpos (7), qvel (6)): the law called again on that state."""
    from ..control.answer import failure_message, three_torques

    t, q, v = float(fail[0]), fail[1:8], fail[8:14]
    values = tuple(float(np.atleast_1d(x)[j]) for x in gains.values)
    w = tuple(float(c) for c in v[3:6])
    try:
        with np.errstate(all="ignore"):
            out = law(float(q[0]), float(q[1]), so3.quat_entries(*(float(c) for c in q[3:7])), w, values)
    except Exception as exc:  # noqa: BLE001 - where JAX gave inf or NaN, Python floats may raise
        return failure_message(law.name, t, float(q[0]), float(q[1]), w, exc=exc)
    if three_torques(tuple(out)) is not None:  # finite in float64: JAX's precision overflowed
        return failure_message(law.name, t, float(q[0]), float(q[1]), w,
                               note=f"returned a torque that is not finite in the engine's precision "
                                    f"(float64 arithmetic gives {tuple(float(v) for v in out)!r})")
    return failure_message(law.name, t, float(q[0]), float(q[1]), w, out=tuple(out))


def _merge(n: int, parts: list[tuple[list[int], BatchResult]], start: float) -> BatchResult:
    """One result of n robots from results of groups of them (``ids`` in each)."""
    first = parts[0][1]
    out: dict[str, Any] = {}
    for name in PER_ROBOT:
        if getattr(first, name) is None:
            out[name] = None
            continue
        arr = np.empty((n, *getattr(first, name).shape[1:]))
        for ids, r in parts:
            arr[ids] = getattr(r, name)
        out[name] = arr
    diverged: list[str | None] = [None] * n
    law_failed = [False] * n
    for ids, r in parts:
        for j, reason, lf in zip(ids, r.diverged, r.law_failed):
            diverged[j], law_failed[j] = reason, lf
    return BatchResult(t=first.t, diverged=diverged, law_failed=law_failed,
                       wall_time_s=time.perf_counter() - start, setup_s=sum(r.setup_s for _, r in parts),
                       steps=first.steps, **out)


def _bucket(n: int) -> int:
    """The batch size compiled for n robots: the next power of two (so a sweep's chunks of
    varying size share a few executables; the padding robots are dropped)."""
    return 1 << max(0, (n - 1).bit_length())


def simulate_batch(
    scenarios: list[Scenario], *, precision: str = "float32", record: bool = False,
    progress: Callable[[float], None] | None = None,
) -> BatchResult:
    """Run the closed loop of every scenario (all of one :func:`~.engine.structure_key`)
    with MJX; the result's arrays are float64 numpy, whatever the precision.

    MJX's precision is JAX's process-wide ``jax_enable_x64``: this sets it as
    ``precision`` asks and leaves it so (your own JAX code in the process computes in that
    precision afterwards); switching it clears JAX's caches, so the next call compiles
    again. Keep one precision per process where you can.
    """
    if precision not in PRECISIONS:
        raise EngineError(f"precision {precision!r}: choose {' or '.join(PRECISIONS)}")
    jax, _, _ = modules()
    if len({structure_key(s) for s in scenarios}) != 1:
        raise ValueError("scenarios of one batch must share their structure key")
    for s in scenarios:  # every robot: a sweep may draw an option MJX lacks for some of them
        check_supported(s)
    n = len(scenarios)
    padded = scenarios + [scenarios[0]] * (_bucket(n) - n)
    x64 = precision == "float64"
    if bool(jax.config.jax_enable_x64) != x64:
        # JAX keeps functions traced under the other setting (MJX's own inner jits too),
        # which then fail to lower: switching precision in a process starts afresh
        jax.config.update("jax_enable_x64", x64)
        jax.clear_caches()
    r = _simulate(padded, precision=precision, record=record, progress=progress)
    if len(padded) == n:
        return r
    cut: dict[str, Any] = {f: (None if getattr(r, f) is None else getattr(r, f)[:n]) for f in PER_ROBOT}
    return dataclasses.replace(r, diverged=r.diverged[:n], law_failed=r.law_failed[:n], **cut)


def _simulate(
    scenarios: list[Scenario], *, precision: str, record: bool,
    progress: Callable[[float], None] | None,
) -> BatchResult:
    start = time.perf_counter()
    jax, jnp, mjx = modules()
    dtype = jnp.float64 if precision == "float64" else jnp.float32
    s0 = scenarios[0]
    n, S, k = len(scenarios), s0.n_samples, s0.simulation.steps_per_sample
    law = traced_law(s0.law)

    def cast(tree: Any) -> Any:
        """Every leaf a numpy array, its float fields in the chosen precision. The set-up stays
        in numpy (as IEEE as XLA's convert) until one device_put below: each eager JAX op on a
        field would compile an executable of its own (about 150 of them, most of the set-up)."""
        def leaf(x: Any) -> Any:
            x = np.asarray(x)
            return x.astype(dtype) if np.issubdtype(x.dtype, np.floating) else x
        return jax.tree.map(leaf, tree)

    # one model per kind of robot (a sweep over starts shares it), gathered per robot
    kinds_of: dict[tuple, int] = {}
    which = np.array([kinds_of.setdefault(physics_key(s), len(kinds_of)) for s in scenarios])
    first = {kind: j for j, kind in reversed(list(enumerate(which)))}
    models = [compile_model(scenarios[first[kind]]) for kind in range(len(kinds_of))]
    for m in models:  # MJX keeps custom numerics static (one compile per value): the law's
        m.numeric_data[:] = 0.0  # values travel in ``values`` instead
    try:
        mx = [cast(mjx.put_model(m)) for m in models]
    except NotImplementedError as exc:
        raise EngineError(f"{scenarios[0].name}: MJX-JAX cannot simulate this model ({exc}); "
                          "use --engine mujoco") from None
    names = {f: getattr(mx[0], f) for f in ("names", *(g.name for g in dataclasses.fields(mx[0])
                                                       if g.name.startswith("name_")))}
    mx = [m.replace(**names) for m in mx]  # names are static for MJX; each robot's differs
    shapes: dict[Any, list[int]] = {}
    for j in range(n):  # MJX compiles per static structure (e.g. torque limits or not)
        shapes.setdefault(jax.tree_util.tree_structure(mx[which[j]]), []).append(j)
    if len(shapes) > 1:
        return _merge(n, [(ids, _simulate([scenarios[j] for j in ids], precision=precision,
                                          record=record, progress=progress))
                          for ids in shapes.values()], start)
    mb = jax.tree.map(lambda x: x[which], _stack(jax, mx))
    states = [initial_state(s, models[which[j]]) for j, s in enumerate(scenarios)]
    q0, v0 = np.array([q for q, _ in states]), np.array([v for _, v in states])
    d_one = cast(mjx.make_data(models[0]))
    db = jax.tree.map(lambda x: np.broadcast_to(x, (n, *x.shape)).copy(), d_one).replace(
        qpos=q0.astype(dtype), qvel=v0.astype(dtype))  # every robot's data, its own start
    gains = Gains.stack(scenarios)
    values = jnp.asarray(np.stack([np.broadcast_to(np.asarray(v, float), (n,)) for v in gains.values], 1)
                         if gains.values else np.zeros((n, 0)), dtype)
    hold = sensing.hold_steps(s0) if sensing.held(s0) else 1
    noisy = sensing.noisy(s0)
    total = (S - 1) * k
    block = max(1, min(S, int(round(BLOCK_SECONDS * s0.simulation.sample_rate))))
    nblocks = -(-S // block)
    per_block = -(-(block * k) // hold) + 1  # the most updates a block's steps can touch
    noises = [sensing.Noise(s.controller.noise_seed) for s in scenarios] if noisy else []
    buffer, base = np.zeros((n, 0, 8)), 0  # draws of updates base, base + 1, ... taken so far

    def block_draws(b: int) -> tuple[Any, Any]:
        """(draws (n, per_block, 8), the index of the first): the updates of block b."""
        nonlocal buffer, base
        if not noisy:
            return jnp.zeros((n, 1, 8), dtype), jnp.int32(0)
        lo, hi = (b * block * k) // hold, ((b + 1) * block * k - 1) // hold
        need = hi + 1 - (base + buffer.shape[1])
        if need > 0:
            buffer = np.concatenate([buffer, np.stack([nz.take(need) for nz in noises])], axis=1)
        buffer, base = buffer[:, lo - base:], lo
        out = np.zeros((n, per_block, 8))
        out[:, :hi + 1 - lo] = buffer[:, :hi + 1 - lo]
        return jnp.asarray(out, dtype), jnp.int32(lo)

    sigma = jnp.asarray(np.array([[getattr(s.controller, f) for f in
                                   ("noise_position", "noise_attitude", "noise_angular_velocity")]
                                  for s in scenarios]), dtype)

    run_block = _block_function(law, s0.law.name, s0.law.fingerprint, hold=hold, noisy=noisy, k=k,
                                block=block, momentum=s0.law.uses_momentum,
                                precision=precision, nparams=len(s0.law.params),
                                rk4=s0.simulation.integrator == "rk4")
    tau = jnp.zeros((n, 3), dtype)
    step = jnp.zeros((n,), jnp.int32)
    fail = jnp.full((n, 14), jnp.inf, dtype)
    # committed to the device as the compiled call's outputs are, so the second call of
    # the loop hits the cache instead of compiling again
    mb, db, tau, step, fail, values, sigma = jax.device_put((mb, db, tau, step, fail, values, sigma),
                                                            jax.devices()[0])
    Q, V, A = np.full((n, S, 7), np.nan), np.full((n, S, 6), np.nan), np.full((n, S, 3), np.nan)
    diverged: list[str | None] = [None] * n
    law_failed = [False] * n
    for j, s in enumerate(scenarios):  # a law that cannot answer, or keeps state: that robot, now
        try:
            check_start(s.law, s)
        except LawError as exc:
            diverged[j], law_failed[j] = str(exc), True
    setup_s = time.perf_counter() - start
    dt = s0.simulation.timestep
    for b in range(nblocks):
        draws, u0 = jax.device_put(block_draws(b), jax.devices()[0])
        db, tau, step, fail, (q, v, a) = run_block(mb, db, tau, step, fail, values, draws, u0, sigma)
        lo, hi = b * block, min(S, (b + 1) * block)
        Q[:, lo:hi] = np.asarray(q, float)[:, :hi - lo]
        V[:, lo:hi] = np.asarray(v, float)[:, :hi - lo]
        A[:, lo:hi] = np.asarray(a, float)[:, :hi - lo]
        F = np.asarray(fail, float)
        for j in map(int, np.flatnonzero(np.isfinite(F[:, 0]))):
            if diverged[j] is None:  # the law's failure, in the words of every other path
                diverged[j] = _law_failure(s0.law, gains, j, F[j])
                law_failed[j] = True
                Q[j, int(np.ceil(F[j, 0] / (k * dt) - 1e-9)) + 1:] = np.nan  # what came after is not a run
        for j in range(n):
            if diverged[j] is None:
                bad = ~np.isfinite(Q[j, lo:hi]).all(axis=1) | ~np.isfinite(V[j, lo:hi]).all(axis=1)
                if bad.any():
                    t_bad = (lo + int(np.argmax(bad))) * k * dt
                    diverged[j] = f"diverged by t = {t_bad:.4f} s (the state is not finite)"
        if progress is not None:
            progress(min(hi - 1, S - 1) * k * dt)
    radius = np.array([s.robot.radius for s in scenarios])
    out = sample_metrics(Q.transpose(1, 0, 2), V.transpose(1, 0, 2), A.transpose(1, 0, 2),
                         radius=radius, mu=np.array([s.contact.friction for s in scenarios]),
                         g=np.array([s.simulation.gravity for s in scenarios]),
                         spin_rate=np.array([s.spin_rate for s in scenarios]))
    res = {name: arr.T.copy() for name, arr in out.items()}
    for j, reason in enumerate(diverged):
        if reason is not None:
            for arr in res.values():
                arr[j, ~np.isfinite(Q[j]).all(axis=1)] = np.nan
    return BatchResult(t=s0.sample_times, qpos=Q if record else None, qvel=V if record else None,
                       final_angular_velocity=V[:, -1, 3:6].copy(), diverged=diverged,
                       law_failed=law_failed,
                       wall_time_s=time.perf_counter() - start, setup_s=setup_s, steps=total,
                       **res)  # type: ignore[arg-type]


_engine: BatchEngine = simulate_batch  # the batch contract (sim/batch.py), checked by mypy
