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
* ``d->userdata`` (4): a capture the sweep engine asks for, so that it can step a
  whole sample interval in one call and still know the acceleration at the sample.
  It sets userdata[0] = 1 before the call; the first callback of the call (at the
  sample's state) sets it to 2, the second (one step later) copies
  ``d->qacc_warmstart[0:3]``, which MuJoCo set to the first step's qacc, into
  userdata[1:4] and clears the flag. Controller calls with the flag 0 (the
  single-run path) only compute the torque.

The byte offsets of those fields inside MuJoCo's structs are derived from
``mujoco.introspect``'s description of them (:mod:`.layout`: a ``ctypes.Structure``, so
no read goes past the struct), and checked on every model and data used against the
addresses numpy sees, so a MuJoCo whose layout differs falls back to the Python callback
instead of reading the wrong memory. The callback itself does nothing on a model that is
not a spherebot's (``nu``, the numeric field and ``nuserdata`` are checked at every call:
``mjcb_control`` is process-global). The arithmetic is IEEE
(``error_model="numpy"``: x / 0 is inf, no exception), with no fused multiply-add,
so the compiled and Python callbacks give bit-identical trajectories
(tests/test_compiled.py).

Controllers that hold their output (a rate or noise, :mod:`spherebot_mj.control.sensing`)
stay on the Python paths, and so does a user's law that numba cannot compile (with
one warning that says why).
"""

from __future__ import annotations

import functools
import warnings
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from ..errors import CallbackError, SpherebotWarning
from . import layout, sensing
from .gains import CONTROLLER
from .law import Law

if TYPE_CHECKING:
    from ..scenario import Scenario

_ALIVE: list[Any] = []


def check(model: mujoco.MjModel, data: mujoco.MjData | None = None, *, nvalues: int | None = None) -> None:
    """Raise CallbackError unless the callback reads the right memory of this model and data
    (:func:`.layout.check`), the model is a spherebot's, and, given ``nvalues``, it carries
    that many law parameters."""
    names = [model.numeric(k).name for k in range(model.nnumeric)]
    if (model.nq, model.nv, model.nu, model.nuserdata) != (7, 6, 3, 4) or CONTROLLER not in names:
        raise CallbackError("the compiled controller needs a spherebot model (free joint, 3 motors, "
                            f"4 userdata, custom numeric '{CONTROLLER}'): "
                            "build it with spherebot_mj.sim.model")
    i = names.index(CONTROLLER)
    if model.numeric_adr[i] != 0 or (nvalues is not None and model.numeric_size[i] != max(nvalues, 1)):
        raise CallbackError(f"custom numeric '{CONTROLLER}' must come first and hold the law's "
                            f"{nvalues} parameter values")
    layout.check(model, data)


def eligible(scenario: Scenario) -> bool:
    """True when a compiled callback would compute what the Python one does: no held
    controller (rate or noise), and numba (a dependency) installed."""
    return not sensing.held(scenario) and _have_numba()


def usable(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> bool:
    """:func:`eligible`, and the scenario's law compiles and its callback reads this model
    and data right. Where not (a user's law numba cannot compile, a MuJoCo with another
    struct layout), warns once per law and says False: the Python paths then run, with
    the same results, slower."""
    if not eligible(scenario):
        return False
    law = scenario.law
    try:
        callback(law)
        check(model, data, nvalues=len(law.params))
    except Exception as exc:  # noqa: BLE001 - any failure here means: use the Python paths
        if law.name not in _WARNED:
            _WARNED.add(law.name)
            why = " ".join(str(exc).split())
            why = why if len(why) < 300 else why[:300] + " ..."
            warnings.warn(f"law '{law.name}' runs as a Python callback, several times slower than "
                          f"compiled: {why}", SpherebotWarning, stacklevel=3)
        return False
    return True


_WARNED: set[str] = set()


@functools.lru_cache(maxsize=1)
def _have_numba() -> bool:
    import importlib.util

    return importlib.util.find_spec("numba") is not None


@functools.lru_cache(maxsize=16)
def callback(law: Law) -> Any:
    """The compiled ``mjcb_control`` of ``law``: a ctypes function pointer, compiled once per
    law and process (about 0.6 s; not cached on disk, since the struct offsets are compiled
    in). Raises CallbackError when numba cannot compile the law."""
    import numba  # lazily: 0.2 s to import
    from numba import types
    from numba.extending import intrinsic

    from .. import so3

    # word (8-byte) indices of the fields, derived from mujoco.introspect (control/layout.py)
    dw_ = {f: off // 8 for f, off in layout.offsets("mjData", layout.DATA_FIELDS).items()}
    mw_ = {f: off // 8 for f, off in layout.offsets("mjModel", layout.MODEL_FIELDS).items()}
    k = len(law.params)

    @intrinsic
    def as_doubles(typingctx, address):  # type: ignore[no-untyped-def]
        sig = types.CPointer(types.float64)(types.uint64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))

        return sig, codegen

    try:
        fn = numba.njit(law.function, error_model="numpy")
        fn.compile((types.float64, types.float64, types.UniTuple(types.float64, 9),
                    types.UniTuple(types.float64, 3), *([types.float64] * k)))
    except Exception as exc:  # noqa: BLE001 - numba's errors are many; the message says it
        first = next((line for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        raise CallbackError(f"numba cannot compile it ({first.strip()})") from None
    entries = numba.njit(so3.quat_entries, error_model="numpy")
    # the law's arity is known only now: the callback is written out for it
    args = "".join(f", u[{i}]" for i in range(k))
    source = f"""
def control(m, d):
    mw = numba.carray(m, (MLAST + 1,), dtype=np.uint64)
    # a model that is not a spherebot's (the hook is process-global): leave it alone
    if (mw[NQ] != 7 or mw[NV] != 6 or mw[NU] != 3 or mw[NNUMERIC] < 1
            or mw[NNUMERICDATA] < {max(k, 1)} or mw[NUSERDATA] < 4):
        return
    dw = numba.carray(d, (DLAST + 1,), dtype=np.uint64)
    q = numba.carray(as_doubles(dw[QPOS]), (7,))
    v = numba.carray(as_doubles(dw[QVEL]), (6,))
    u = numba.carray(as_doubles(mw[NUMERIC]), ({max(k, 1)},))
    c = numba.carray(as_doubles(dw[CTRL]), (3,))
    R = entries(q[3], q[4], q[5], q[6])
    t1, t2, t3 = law(q[0], q[1], R, (v[3], v[4], v[5]){args})
    c[0] = t1
    c[1] = t2
    c[2] = t3
    flag = numba.carray(as_doubles(dw[USER]), (4,))
    if flag[0] == 1.0:  # the sample's state: its step is about to run
        flag[0] = 2.0
    elif flag[0] == 2.0:  # one step on: qacc_warmstart is the sample's qacc
        acc = numba.carray(as_doubles(dw[WARM]), (3,))
        flag[1] = acc[0]
        flag[2] = acc[1]
        flag[3] = acc[2]
        flag[0] = 0.0
"""
    scope = {"numba": numba, "np": np, "as_doubles": as_doubles, "entries": entries, "law": fn,
             "QPOS": dw_["qpos"], "QVEL": dw_["qvel"], "CTRL": dw_["ctrl"], "WARM": dw_["qacc_warmstart"],
             "USER": dw_["userdata"], "DLAST": max(dw_.values()), "NU": mw_["nu"],
             "NQ": mw_["nq"], "NV": mw_["nv"],
             "NNUMERIC": mw_["nnumeric"], "NNUMERICDATA": mw_["nnumericdata"],
             "NUSERDATA": mw_["nuserdata"], "NUMERIC": mw_["numeric_data"], "MLAST": max(mw_.values())}
    exec(compile(source, f"<spherebot_mj compiled callback of {law.name}>", "exec"), scope)
    try:
        control: Any = scope["control"]
        cf = numba.cfunc(types.void(types.voidptr, types.voidptr), error_model="numpy")(control)
    except Exception as exc:  # noqa: BLE001
        first = next((line for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        raise CallbackError(f"numba cannot compile it ({first.strip()})") from None
    _ALIVE.append(cf)  # the machine code lives as long as the CFunc: keep it for the process
    return cf.ctypes
