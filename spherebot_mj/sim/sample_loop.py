"""The single run's sample loop, compiled: whole blocks of samples in one call, Python only
where something happens.

:func:`.closed_loop.simulate` records, at every sample, the state, then steps the sample's
first step (or, for RK4, forwards the state), records what the actuators deliver and the
contact diagnostics at the derived fields that left, and steps the rest of the interval;
after every stepping call it checks that the law answered (the compiled callback's status
word) and that the run did not diverge (time advanced by exactly those steps, no warning
counter rose). :func:`blocks` does exactly that, in that order, for samples ``i0`` to
``i1 - 1``, with MuJoCo's C ``mj_step`` and ``mj_forward`` called through their addresses
and the diagnostics through the compiled probe (:mod:`.shaped_diagnostics`): the same calls
on the same data, so the run is bit for bit the Python loop's (tests/sim/test_sample_loop.py).
It returns at the first sample where the law failed or the run diverged, saying which, and
the Python loop then words the error and keeps the partial run as it always has.

It runs where the controller is the compiled callback and nothing at a sample needs Python:
no estimator, no law with state, no held controller (the motors' work, tallied for wheels
under RK4, is recorded as the Python loop records it; on friction patches the caller makes
each block a stepping call of the compiled contact filter, :mod:`.ground_step`, which sets
the friction under the ball for RK4's forward too, from the state :meth:`.patches.FloorFriction.apply`
reads); elsewhere the caller runs the Python loop.
"""

from __future__ import annotations

import types as _types
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from ..control import cache, layout
from ..errors import CallbackError
from . import c_calls, shaped_diagnostics, work

# what a call of the blocks ends with (the sample where it stopped, and why)
DONE = 0  # every sample of the block recorded; the state is the next sample's
LAW_BEFORE = 1  # the law failed before the sample was recorded (in its first step, or RK4's forward)
LAW_AFTER = 2  # the law failed in the rest of the sample's steps, the sample recorded
DIVERGED_FIRST = 3  # the sample's first step diverged (not RK4): the sample is not yet recorded
DIVERGED_REST = 4  # the rest of the sample's steps diverged (RK4: all of them), the sample recorded
_COMPILED: list[Any] = []
_STEPS: list[np.ndarray] = []  # mj_forward, mj_step

SOURCE = '''
@numba.njit(inline="always")
def diverged(t, t_next, warn):
    """MuJoCo reset the data (time is not where the steps take it) or warned."""
    bad = t != t_next
    for j in range(warn.shape[0]):
        if warn[j] != 0:
            bad = True
    return bad


def blocks(m, d, steps, fns, body, i0, i1, k, dt, rk4, status, report_at, tally, qpos, qvel, force,
           userdata, warn, rec_qpos, rec_qvel, rec_torque, rec_diag, rec_work, none, cforce):
    tp = numba.carray(as_f64(d + np.uint64(D_TIME)), (1,))
    for i in range(i0, i1):
        for j in range(qpos.shape[0]):
            rec_qpos[i, j] = qpos[j]
        for j in range(qvel.shape[0]):
            rec_qvel[i, j] = qvel[j]
        if tally >= 0:  # the motors' work up to this sample's state, before its steps
            rec_work[i] = closed(userdata, tally, qvel)
        t_i = tp[0]
        if rk4:  # RK4's stages overwrite the derived fields: forward the sample's state
            was = 0.0
            if tally >= 0:  # a look, not a step: left out of the tally (work.Paused)
                was = userdata[tally]
                userdata[tally] = 0.0
            call(steps[0], m, d)
            if tally >= 0:
                userdata[tally] = was
            if userdata[status] != 0.0:
                return i, LAW_BEFORE, t_i
        else:  # the first step leaves the derived fields of the sample's state
            t_next = t_i
            t_next += dt
            call(steps[1], m, d)
            if userdata[status] != 0.0:
                return i, LAW_BEFORE, t_i
            if diverged(tp[0], t_next, warn):
                return i, DIVERGED_FIRST, t_i
        for j in range(force.shape[0]):
            rec_torque[i, j] = force[j]
        diagnose(m, d, fns, none, rec_qvel[i:i + 1], body, rec_diag, cforce, False, i)
        rest = k if rk4 else k - 1
        if rest > 0:
            t_next = tp[0]
            for _ in range(rest):
                t_next += dt
            for _ in range(rest):
                call(steps[1], m, d)
            if userdata[status] != 0.0:
                return i, LAW_AFTER, t_i
            if diverged(tp[0], t_next, warn):
                return i, DIVERGED_REST, t_i
        if tp[0] >= report_at:  # the sample after which the Python loop reports progress
            return i + 1, DONE, 0.0
    return i1, DONE, 0.0
'''


def _compiled() -> Any:
    if _COMPILED:
        return _COMPILED[0]
    import numba
    from numba import types

    diagnose = shaped_diagnostics._compiled()
    constants = {"D_TIME": layout.offsets("mjData", ("time",))["time"], "DONE": DONE,
                 "LAW_BEFORE": LAW_BEFORE, "LAW_AFTER": LAW_AFTER, "DIVERGED_FIRST": DIVERGED_FIRST,
                 "DIVERGED_REST": DIVERGED_REST}
    scope = {"numba": numba, "np": np, "as_f64": layout.pointer_of(types.float64),
             "call": c_calls.model_data_call(), "diagnose": diagnose,
             "closed": numba.njit(work.closed), **constants}
    fake = _types.SimpleNamespace(name="sample_loop", fingerprint="")
    fn, from_file = cache.function(SOURCE, scope, "blocks", cache_key=cache.key(
        SOURCE + shaped_diagnostics.SOURCE, constants, law=fake, plan=("sample_loop", 0)))
    # without the GIL, as mj_step from Python: MuJoCo's warning handler takes it to append
    jitted = numba.njit(error_model="numpy", nogil=True, cache=from_file)(fn)
    _COMPILED.append(jitted)
    return jitted


def prepare(model: mujoco.MjModel, data: mujoco.MjData, rec: dict[str, np.ndarray], rec_diag: np.ndarray,
            *, body: int, k: int, status: int, tally: int | None = None
            ) -> Callable[[int, int, float], tuple[int, int, float]] | None:
    """``run(i0, i1, report_at) -> (i, code, t_i)``: samples ``i0`` to ``i1 - 1`` of the run,
    recorded into ``rec``'s qpos, qvel and torque (n, ...) and ``rec_diag`` (n, NOUT), ``k``
    physics steps a sample; it stops at sample ``i`` (time ``t_i``) with ``code``
    (:data:`LAW_BEFORE`, ...), or returns (i, :data:`DONE`, 0.0) with i = i1, or with i the
    first sample not run once the simulated time has reached ``report_at`` (s; where the
    Python loop would report progress). The caller holds the compiled controller in
    ``mjcb_control``, whose status word is ``userdata[status]``; with the motors' work
    tallied at ``userdata[tally]`` (:mod:`.work`), it is recorded into ``rec["work"]`` (n,) at
    each sample. None where it cannot run (the layout, numba)."""
    try:
        _, fns = shaped_diagnostics._ready(model, data)
        layout.check(model, data)
        fn = _compiled()
    except (RuntimeError, ImportError, CallbackError):  # the layout, or numba: the Python loop
        return None
    if not _STEPS:  # the library's addresses, looked up once a process
        _STEPS.append(np.array(c_calls.addresses("mj_forward", "mj_step"), dtype=np.uint64))
    steps = _STEPS[0]
    m, d = np.uint64(model._address), np.uint64(data._address)
    rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    dt = float(model.opt.timestep)
    views = (data.qpos, data.qvel, data.actuator_force, data.userdata, data.warning.number)
    work_rec = rec["work"] if tally is not None else np.empty(0)
    recs = (rec["qpos"], rec["qvel"], rec["torque"], rec_diag, work_rec)
    none, cforce = np.empty((1, 0)), np.zeros(6)
    o = -1 if tally is None else int(tally)

    def run(i0: int, i1: int, report_at: float) -> tuple[int, int, float]:
        i, code, t_i = fn(m, d, steps, fns, body, i0, i1, k, dt, rk4, status, report_at, o, *views, *recs,
                          none, cforce)
        return int(i), int(code), float(t_i)

    return run
