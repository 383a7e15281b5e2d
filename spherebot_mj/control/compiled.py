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

The byte offsets of those pointers inside MuJoCo's structs are found at import by
probing a live MjData and MjModel (the field order comes from
``mujoco.introspect``, each pointer is checked against the array numpy sees), and
checked again on every model and data used, so a MuJoCo whose layout differs fails
with a clear error instead of reading the wrong memory. The arithmetic is IEEE
(``error_model="numpy"``: x / 0 is inf, no exception), with no fused multiply-add,
so the compiled and Python callbacks give bit-identical trajectories
(tests/test_compiled.py).

Controllers that hold their output (a rate or noise, :mod:`spherebot_mj.control.sensing`)
stay on the Python paths, and so does a user's law that numba cannot compile (with
one warning that says why).
"""

from __future__ import annotations

import ctypes
import functools
import warnings
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
from mujoco.introspect import structs

from ..errors import CallbackError, SpherebotWarning
from . import sensing
from .gains import CONTROLLER
from .law import Law

if TYPE_CHECKING:
    from ..scenario import Scenario

_PROBE = f"""<mujoco><size nuserdata="4"/>
<custom><numeric name="{CONTROLLER}" data="{' '.join(['0'] * 6)}"/></custom>
<worldbody><body><freejoint name="j"/><geom size=".1"/></body></worldbody>
<actuator><motor joint="j" gear="0 0 0 1 0 0"/><motor joint="j" gear="0 0 0 0 1 0"/>
<motor joint="j" gear="0 0 0 0 0 1"/></actuator></mujoco>"""


_ALIVE: list[Any] = []


def _words(address: int, n: int) -> np.ndarray:
    return np.ctypeslib.as_array((ctypes.c_uint64 * n).from_address(address))


def _find_pair(address: int, first: int, then: int, gap: int, block: int) -> int:
    """Word index i with word[i] == first and word[i + gap] == then; reads block by block,
    so it never reads more than ``block`` words past the match (inside the struct)."""
    n = block
    while n < (1 << 16):
        w = _words(address, n)
        hit = np.flatnonzero((w[:-gap] == first) & (w[gap:] == then))
        if len(hit):
            return int(hit[0])
        n += block
    raise CallbackError("cannot locate MuJoCo's struct fields for the compiled controller")


def _fields(struct: str) -> tuple[list[str], list[bool]]:
    """The field names of ``struct`` in order, and which of them are pointers."""
    fields = structs.STRUCTS[struct].fields
    return [f.name for f in fields], [type(f.type).__name__ == "PointerType" for f in fields]


def _index(struct: str, a: str, b: str) -> int:
    """How many pointer-sized fields field b of ``struct`` lies after field a."""
    names, pointer = _fields(struct)
    i, j = names.index(a), names.index(b)
    if not all(pointer[i:j + 1]):
        raise CallbackError(f"unexpected {struct} layout between {a} and {b} in this MuJoCo")
    return j - i


def _pointers_after(struct: str, field: str) -> int:
    """How many pointer fields follow ``field`` in ``struct`` (8 bytes each, at least)."""
    names, pointer = _fields(struct)
    return sum(pointer[names.index(field) + 1:])


@functools.lru_cache(maxsize=1)
def layout() -> tuple[int, ...]:
    """Word (8-byte) indices of d->qpos, d->qvel, d->ctrl, m->numeric_data,
    d->qacc_warmstart and d->userdata."""
    m = mujoco.MjModel.from_xml_string(_PROBE)
    d = mujoco.MjData(m)
    # blocks no longer than the pointers that follow the pair: reads stay inside the struct
    qpos = _find_pair(d._address, d.qpos.ctypes.data, d.qvel.ctypes.data, 1,
                      min(128, _pointers_after("mjData", "qvel")))
    ctrl = qpos + _index("mjData", "qpos", "ctrl")
    gap = _index("mjModel", "numeric_adr", "numeric_data")
    numeric = _find_pair(m._address, m.numeric_adr.ctypes.data, m.numeric_data.ctypes.data, gap,
                         min(32, _pointers_after("mjModel", "numeric_data")))
    result = (qpos, qpos + _index("mjData", "qpos", "qvel"), ctrl, numeric + gap,
              qpos + _index("mjData", "qpos", "qacc_warmstart"), qpos + _index("mjData", "qpos", "userdata"))
    check(m, d, result)
    return result


def check(model: mujoco.MjModel, data: mujoco.MjData | None = None, lay: Any = None, *,
          nvalues: int | None = None) -> None:
    """Raise CallbackError unless the callback reads the right memory of this model and data
    (and, given ``nvalues``, the model carries that many law parameters)."""
    qpos, qvel, ctrl, numeric, warm, user = lay or layout()
    names = [model.numeric(k).name for k in range(model.nnumeric)]
    if (model.nq, model.nv, model.nu, model.nuserdata) != (7, 6, 3, 4) or CONTROLLER not in names:
        raise CallbackError("the compiled controller needs a spherebot model (free joint, 3 motors, "
                            f"4 userdata, custom numeric '{CONTROLLER}'): "
                            "build it with spherebot_mj.sim.model")
    i = names.index(CONTROLLER)
    if model.numeric_adr[i] != 0 or (nvalues is not None and model.numeric_size[i] != max(nvalues, 1)):
        raise CallbackError(f"custom numeric '{CONTROLLER}' must come first and hold the law's "
                            f"{nvalues} parameter values")
    ok = _words(model._address, numeric + 1)[numeric] == model.numeric_data.ctypes.data
    if data is not None:
        w = _words(data._address, max(ctrl, warm, user) + 1)
        ok = ok and (w[qpos], w[qvel], w[ctrl], w[warm], w[user]) == (
            data.qpos.ctypes.data, data.qvel.ctypes.data, data.ctrl.ctypes.data,
            data.qacc_warmstart.ctypes.data, data.userdata.ctypes.data)
    if not ok:
        raise CallbackError("this MuJoCo's struct layout is not what the compiled controller reads")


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

    QPOS, QVEL, CTRL, NUMERIC, WARM, USER = layout()  # noqa: N806  (compiled-in constants)
    LAST = max(CTRL, WARM, USER)  # noqa: N806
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
    dw = numba.carray(d, (LAST + 1,), dtype=np.uint64)
    mw = numba.carray(m, (NUMERIC + 1,), dtype=np.uint64)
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
             "LAST": LAST, "NUMERIC": NUMERIC, "QPOS": QPOS, "QVEL": QVEL, "CTRL": CTRL,
             "USER": USER, "WARM": WARM}
    exec(compile(source, f"<spherebot_mj compiled callback of {law.name}>", "exec"), scope)
    try:
        control: Any = scope["control"]
        cf = numba.cfunc(types.void(types.voidptr, types.voidptr), error_model="numpy")(control)
    except Exception as exc:  # noqa: BLE001
        first = next((line for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
        raise CallbackError(f"numba cannot compile it ({first.strip()})") from None
    _ALIVE.append(cf)  # the machine code lives as long as the CFunc: keep it for the process
    return cf.ctypes
