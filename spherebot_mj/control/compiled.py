"""The controller compiled to a C function, for ``mjcb_control`` and ``mujoco.batch``.

A Python ``mjcb_control`` costs microseconds a call and ``mujoco.batch`` refuses it,
so a scenario's control law (:mod:`spherebot_mj.control.law`: the paper's, the
line-of-sight law or a user's; the very function the Python paths call) is compiled by
numba into a C callback ``void(const mjModel*, mjData*)``, one per law. MuJoCo then
runs the controller inside ``mj_step`` (at every stage of
RK4, like the Python callback), on the batch's threads, without the GIL.

What the callback reads:

* ``d->qpos``, ``d->qvel`` (state) and writes ``d->ctrl``; MuJoCo applies ctrlrange;
* ``m->numeric_data``: the custom numeric field ``spherebot_controller`` of the
  model (the law's parameter values in its order; see :mod:`spherebot_mj.sim.model`),
  so each model of a batch carries its own gains and beliefs;
* ``d->userdata`` (its words are :mod:`.words`'): a capture the sweep engine asks for, so that it
  can step a whole sample interval in one call and still know the acceleration at the
  sample. It sets userdata[0] = 1 before the call; the first callback of the call (at the
  sample's state) sets it to 2, the second (one step later) copies
  ``d->qacc_warmstart[0:3]``, which MuJoCo set to the first step's qacc, into
  userdata[1:4] and clears the flag. Controller calls with the flag 0 (the
  single-run path) only compute the torque.
* and the law's **status** (userdata[:data:`.words.STATUS`]): a law that raises, or returns a
  torque that is not finite, sets it (:data:`.words.RAISED`, ``NOT_FINITE``) with the time,
  what it returned and the state it was called on (``FAIL_TIME``, ``FAIL_OUT``,
  ``FAIL_STATE``); from then on the callback applies no torque and calls the law no
  more. The loops read the status after every call of ``mj_step`` and stop that run with
  the law's failure (:func:`.words.failure`), as the Python callback does: a failing law never
  runs on with its last torque, and nothing is printed from inside MuJoCo.
* with wheels, the motors' work at every call while the single run asks for it (its last
  :data:`.words.NTALLY` + 2 k words; :mod:`spherebot_mj.sim.work` says what they hold).

The byte offsets of those fields inside MuJoCo's structs are derived from
``mujoco.introspect``'s description of them (:mod:`.layout`: a ``ctypes.Structure``, so
no read goes past the struct), and checked on every model and data used against the
addresses numpy sees, so a MuJoCo whose layout differs falls back to the Python callback
instead of reading the wrong memory. The callback itself does nothing on a model that is
not a spherebot's (``nu``, the numeric field and ``nuserdata`` are checked at every call:
``mjcb_control`` is process-global). The arithmetic is IEEE
(``error_model="numpy"``: x / 0 is inf, no exception), with no fused multiply-add,
so the compiled and Python callbacks give bit-identical trajectories
(tests/control/test_compiled.py).

Controllers that hold their output (a rate or noise, :mod:`spherebot_mj.control.sensing`)
stay on the Python paths. A law on the estimate (``[sensing] state = "estimated"``) has a
compiled callback of its own, :mod:`.compiled_sensed` (the sensors, the estimator, the hold
and the latency queue compiled with the law; the pieces both share are :mod:`.jit`, numba's
side, and :mod:`.words`, the status words and :func:`.words.failure`). A user's law that
numba cannot compile stays on the Python paths (with one warning that says why and where).
Plain Python functions of the law's own module that it calls are compiled with it (a helper
need not be decorated).
"""

from __future__ import annotations

import functools
import warnings
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from .. import actuation
from ..actuation import wheels_math
from ..actuation.kind import BODY, Plan
from ..errors import CallbackError, SpherebotWarning
from . import cache, jit, layout, sensing, words
from .law import Law

if TYPE_CHECKING:
    from ..scenario import Scenario

def eligible(scenario: Scenario) -> bool:
    """True when a compiled callback would compute what the Python one does: no held
    controller (rate or noise), and numba (a dependency) installed."""
    return not sensing.held(scenario) and jit.have_numba()


def usable(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> bool:
    """:func:`eligible`, and the scenario's law compiles and its callback reads this model
    and data right. Where not (a user's law numba cannot compile, a MuJoCo with another
    struct layout), warns once per law and says False: the Python paths then run, with
    the same results, slower."""
    if not eligible(scenario):
        return False
    law = scenario.law
    if not _answers(scenario):
        return False  # it fails at its first call: the Python path says how, without a warning first
    try:
        plan = actuation.of(scenario).plan(scenario)
        callback(law, plan)
        words.check(model, data, nvalues=len(law.params), plan=plan,
              ndata=len(actuation.of(scenario).data(scenario)))
    except Exception as exc:  # noqa: BLE001 - any failure here means: use the Python paths
        warn_python(law, exc)
        return False
    return True


def warn_python(law: Law, exc: BaseException) -> None:
    """Once per law: it runs as a Python callback, and why."""
    if (law.name, law.fingerprint) not in _WARNED:
        _WARNED.add((law.name, law.fingerprint))
        why = " ".join(str(exc).split())
        why = why if len(why) < 400 else why[:400] + " ..."
        warnings.warn(f"law '{law.name}' runs as a Python callback, several times slower than "
                      f"compiled: {why}", SpherebotWarning, stacklevel=4)


def _answers(scenario: Scenario) -> bool:
    """The law, called in Python at the scenario's start, returns three finite torques."""
    from .answer import three_torques

    i = scenario.initial
    R = tuple(float(v) for v in np.ravel(i.rotation))
    try:
        with np.errstate(all="ignore"):
            out = scenario.law(*i.position, R, tuple(i.angular_velocity), scenario.law_values,
                               scenario.initial_momentum)
        return three_torques(out) is not None
    except Exception:  # noqa: BLE001 - the run reports it
        return False


_WARNED: set[tuple[str, str]] = set()
_ORIGIN: dict[tuple[str, str, Plan], str] = {}


def origin(law: Law, plan: Plan = BODY) -> str | None:
    """Where this process got the callback of ``law`` and ``plan``: ``"disk cache"`` (numba's
    cache, compiled by an earlier process), ``"compiled, cached"`` (compiled here and stored),
    ``"compiled"`` (in memory: the cache is off or cannot be written), or None (not yet)."""
    return _ORIGIN.get((law.name, law.fingerprint, plan))

@functools.lru_cache(maxsize=16)
def callback(law: Law, plan: Plan = BODY) -> Any:
    """The compiled ``mjcb_control`` of ``law`` (one version of its code) driving the actuation
    ``plan`` (:func:`.words.sizes`): a ctypes function pointer, compiled once per law, plan and
    process, and from numba's cache on disk (:mod:`.cache`) once compiled by any process for
    this law's code, the package's and the struct offsets (the first compile of a law takes a
    few seconds; a cached one loads in a fraction of that).
    With wheels the law's body torque goes through the drive of
    :func:`spherebot_mj.actuation.wheels_math.command` (compiled with it), which reads its
    data from the numeric field after the law's values. Raises CallbackError when numba
    cannot compile the law, saying what and where."""
    import numba  # lazily: 0.2 s to import
    from numba import types

    from .. import so3

    # word (8-byte) indices of the fields, derived from mujoco.introspect (control/layout.py)
    dw_ = {f: off // 8 for f, off in layout.offsets("mjData", layout.DATA_FIELDS).items()}
    mw_ = {f: off // 8 for f, off in layout.offsets("mjModel", layout.MODEL_FIELDS).items()}
    k = len(law.params)

    as_doubles = layout.pointer_of(types.float64)

    fn = jit.jitted(law.function, numba, {})  # with the helpers of its module (los_budget's core)
    state = [types.UniTuple(types.float64, 3)] * (2 if law.uses_momentum else 1)  # w (and h)
    law_signature = (types.float64, types.float64, types.UniTuple(types.float64, 9), *state,
                     *([types.float64] * k))
    entries = numba.njit(so3.quat_entries, error_model="numpy")
    nq, nv, nu = words.sizes(plan)
    nwheel = plan.wheels
    ndata = 1 + wheels_math.WHEEL * nwheel if nwheel else 0
    nnum = max(k + ndata, 1)
    W = wheels_math.WHEEL
    if nwheel:  # the law's body torque through the drive; no torque: each motor's zero-torque voltage
        drive = [f"command(t1, t2, t3, v[3], v[4], v[5], v[6:], u[{k}:], {nwheel}, c)"]
        idle = [f"for i in range({nwheel}):", f"    c[i] = v[6 + i] * u[{k} + 1 + {W} * i + 9]"]
    else:
        drive = ["c[0] = t1", "c[1] = t2", "c[2] = t3"]
        idle = ["c[0] = 0.0", "c[1] = 0.0", "c[2] = 0.0"]
    # the law's arity and the actuation are known only now: the callback is written out for them
    args = "".join(f", u[{i}]" for i in range(k))
    if law.uses_momentum:  # the wheels' momentum h, what the drive computes too (zeros without)
        args = (f", momentum(v[3], v[4], v[5], v[6:], u[{k}:], {nwheel})" if nwheel else
                ", (0.0, 0.0, 0.0)") + args
    body = [
        "mw = numba.carray(m, (MLAST + 1,), dtype=np.uint64)",
        "# a model that is not a spherebot's (the hook is process-global): leave it alone",
        f"if (mw[NQ] != {nq} or mw[NV] != {nv} or mw[NU] != {nu} or mw[NNUMERIC] < 1",
        f"        or mw[NNUMERICDATA] < {nnum} or mw[NUSERDATA] < {words.NUSERDATA + nwheel}):",
        "    return",
        "dw = numba.carray(d, (DLAST + 1,), dtype=np.uint64)",
        f"flag = numba.carray(as_doubles(dw[USER]), ({words.NUSERDATA + nwheel},))",
        f"c = numba.carray(as_doubles(dw[CTRL]), ({nu},))",
        f"q = numba.carray(as_doubles(dw[QPOS]), ({nq},))",
        f"v = numba.carray(as_doubles(dw[QVEL]), ({nv},))",
        f"u = numba.carray(as_doubles(mw[NUMERIC]), ({nnum},))",
        "if flag[STATUS] != 0.0:  # the law failed in this run: no torque, until the loop stops it",
        *("    " + line for line in idle),
        "    return",
        "R = entries(q[3], q[4], q[5], q[6])",
        "t1 = 0.0",
        "t2 = 0.0",
        "t3 = 0.0",
        "status = 0.0",
        "try:",
        f"    t1, t2, t3 = law(q[0], q[1], R, (v[3], v[4], v[5]){args})",
        "except Exception:",
        "    status = RAISED",
        "if status == 0.0 and not (t1 - t1 == 0.0 and t2 - t2 == 0.0 and t3 - t3 == 0.0):",
        "    status = NOT_FINITE  # NaN or inf: x - x is not 0",
        "if status != 0.0:",
        "    dd = numba.carray(d, (DLAST + 1,), dtype=np.float64)",
        "    flag[STATUS] = status",
        "    flag[FAIL_TIME] = dd[TIME]",
        "    flag[FAIL_OUT] = t1",
        "    flag[FAIL_OUT + 1] = t2",
        "    flag[FAIL_OUT + 2] = t3",
        "    flag[FAIL_STATE] = q[0]  # x, y, the quaternion, w: as failure() reads them",
        "    flag[FAIL_STATE + 1] = q[1]",
        "    for i in range(4):",
        "        flag[FAIL_STATE + 2 + i] = q[3 + i]",
        "    for i in range(3):",
        "        flag[FAIL_STATE + 6 + i] = v[3 + i]",
        *([f"    hh = momentum(v[3], v[4], v[5], v[6:], u[{k}:], {nwheel})",
           "    flag[FAIL_STATE + 9] = hh[0]", "    flag[FAIL_STATE + 10] = hh[1]",
           "    flag[FAIL_STATE + 11] = hh[2]"] if nwheel else []),
        *("    " + line for line in idle),
        "    return",
        *drive,
        "if flag[CAPTURE] == 1.0:  # the sample's state: its step is about to run",
        "    flag[CAPTURE] = 2.0",
        *([f"    for i in range({nwheel}):", "        flag[CTRL_AT + i] = c[i]"] if nwheel else []),
        "elif flag[CAPTURE] == 2.0:  # one step on: qacc_warmstart is the sample's qacc",
        "    acc = numba.carray(as_doubles(dw[WARM]), (3,))",
        "    flag[ACC] = acc[0]",
        "    flag[ACC + 1] = acc[1]",
        "    flag[ACC + 2] = acc[2]",
        "    flag[CAPTURE] = 0.0",
        # wheels: the motors' impulse at this stage, with its weight, when the loop asks (sim/work.py)
        *([f"if mw[NUSERDATA] >= {words.NUSERDATA + 3 * nwheel + words.NTALLY}:",
           f"    tw = numba.carray(as_doubles(dw[USER]), ({words.NUSERDATA + 3 * nwheel + words.NTALLY},))",
           f"    o = {words.NUSERDATA + nwheel}",
           "    if tw[o] > 0.0:",
           "        j = int(tw[o] - 1.0) % int(tw[o + 2])",
           f"        for i in range({nwheel}):",
           "            if j == 0:  # a step begins: the last one's work, its impulse on its mean speed",
           f"                tw[o + 1] += tw[o + 10 + i] * (0.5 * (tw[o + {10 + nwheel} + i] + v[6 + i]))",
           "                tw[o + 10 + i] = 0.0",
           f"                tw[o + {10 + nwheel} + i] = v[6 + i]",
           "            qi = motor(c[i], v[6 + i], tw[o + 7], tw[o + 8], tw[o + 9])",
           f"            tw[o + 10 + i] += tw[o + 3 + j] * (qi - u[{k} + 1 + {W} * i + 7] * v[6 + i])",
           "        tw[o] += 1.0"] if nwheel else []),
    ]
    source = "def control(m, d):\n" + "".join(f"    {line}\n" for line in body)
    functions = {"numba": numba, "np": np, "as_doubles": as_doubles, "entries": entries, "law": fn,
                 "command": jit.jitted(wheels_math.command, numba, {}),
                 "momentum": jit.jitted(wheels_math.momentum, numba, {}),
                 "motor": jit.jitted(wheels_math.motor, numba, {})}
    constants = {"QPOS": dw_["qpos"], "QVEL": dw_["qvel"], "CTRL": dw_["ctrl"], "WARM": dw_["qacc_warmstart"],
             "USER": dw_["userdata"], "TIME": dw_["time"], "DLAST": max(dw_.values()), "NU": mw_["nu"],
             "NQ": mw_["nq"], "NV": mw_["nv"],
             "NNUMERIC": mw_["nnumeric"], "NNUMERICDATA": mw_["nnumericdata"],
             "NUSERDATA": mw_["nuserdata"], "NUMERIC": mw_["numeric_data"], "MLAST": max(mw_.values()),
             "NUSER": words.NUSERDATA,
             **{w: getattr(words, w) for w in ("STATUS", "FAIL_TIME", "FAIL_OUT", "FAIL_STATE", "RAISED",
                                               "NOT_FINITE", "CAPTURE", "ACC", "CTRL_AT")}}
    # from a file of the disk cache (control/cache.py) where it can be: numba then compiles it
    # once per law, plan and package version, for every process, not once per process
    control, from_file = cache.function(source, {**functions, **constants}, "control",
                                        cache_key=cache.key(source, constants, law=law,
                                                            plan=(plan.kind, plan.motors)))
    try:
        cf = numba.cfunc(types.void(types.voidptr, types.voidptr), error_model="numpy",
                         cache=from_file)(control)
    except Exception as exc:  # noqa: BLE001 - numba's errors are many; the message says it
        try:  # the law alone: numba's words about the user's own code, where it fails
            fn.compile(law_signature)
        except Exception as law_exc:  # noqa: BLE001
            raise CallbackError(jit.numba_reason(law_exc)) from None
        raise CallbackError(jit.numba_reason(exc)) from None
    jit.keep(cf)
    _ORIGIN[(law.name, law.fingerprint, plan)] = (
        "disk cache" if cf.cache_hits else "compiled, cached" if from_file else "compiled")
    return cf.ctypes
