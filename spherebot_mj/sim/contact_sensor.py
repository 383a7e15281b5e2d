"""The contact diagnostics of a shaped robot computed inside ``mj_step``, by a sensor callback.

Off the plane (obstacles, bumps, a height field) the batch cannot read a robot's contacts
from its accelerations, and ``mujoco.batch`` does not hand out each robot's contacts. Instead
of a second forward of each such robot at every sample (:func:`.shaped_diagnostics.blocks`),
its model carries a user sensor, :data:`NAME`, at the acceleration stage, so that MuJoCo calls
``mjcb_sensor`` in each forward after the constraint solver; this module's compiled callback
then reads the contacts and forces of the state being stepped, which that very step uses. It
runs the compiled arithmetic of :func:`.shaped_diagnostics.diagnose` on them, without writing a
state or forwarding, as the single run's probe reads them after its sample's first step
(:func:`.shaped_diagnostics.probe`): so the batch's diagnostics of a shaped robot are the
single run's, bit for bit, and a sample costs no forward.

It does so once a sample. The batch asks (:meth:`Tables.ask`: column 0 of its array of
answers, one row a robot) before the sample's first stepping call or forward; the first
forward of that call writes the six numbers of :data:`.shaped_diagnostics.NOUT` into the
robot's row and clears the question, so the steps after it, and RK4's stages (whose sensors
MuJoCo skips), leave them. The sensor's own value stays 0: it is there to have MuJoCo call
the callback.

What it reads of each model (:data:`TABLE`, a custom numeric field filled by :class:`Tables`
in the process that steps it): a marker, the ball's body id, the addresses of
``mj_contactForce`` and libm's ``pow`` (as the bits of the words), six words of scratch for
the contact force, the address of the array of answers and the robot's row in it.
``mjcb_sensor`` is process-wide: a model without the table, or whose table points at no array
(any other model, whose own user sensors are then left as MuJoCo leaves them), is not
touched. :func:`installed` holds the hook for a ``with`` block, and is entered as False where
other code has a sensor callback of its own (the batch then forwards each robot at its
samples, as before).
"""

from __future__ import annotations

import itertools
import threading
import types as _types
import weakref
from typing import Any

import mujoco
import numpy as np

from ..control import cache, layout
from ..scenario import Scenario
from . import shaped_diagnostics
from .hook import shared_hook
from .model import BODY as BALL
from .model import build_spec, check_no_hook
from .shaped_diagnostics import NOUT

NAME = "spherebot_contact"  # the user sensor (1 number, 0): MuJoCo calls mjcb_sensor for it
TABLE = "spherebot_contact_table"  # its numeric field
MARKER = 5147.3125  # the table's first word (exact in binary)
MARK, BODY, FNS, FORCE = 0, 1, 2, 5  # FNS: mj_forward (unused, 0), mj_contactForce, pow
BUF, ROW, KEY = FORCE + 6, FORCE + 7, FORCE + 8  # the batch's answers (Tables.words): address, row, key
SIZE = KEY + 1
ASKED, ROW_KEY, ANSWER = 0, 1, 2  # a row of the answers: the question, the key, then the NOUT numbers
WIDTH = ANSWER + NOUT
_COMPILED: list[Any] = []
# The answers' arrays are never freed: a model that still points at one (a copy of a batch's
# model, say) then reads memory that is there, and its old key, which the row no longer holds,
# keeps it from writing. Arrays a Tables gave back are handed to the next.
_POOL_LOCK = threading.Lock()
_FREE: list[np.ndarray] = []
_KEYS = itertools.count(1)


def compile_model(scenario: Scenario) -> mujoco.MjModel:
    """The model of ``scenario`` (:func:`.model.compile_model`) with the sensor, last of the
    sensors and numeric fields (every other address is as it was), and its table zeroed until
    :func:`fill` or :class:`Tables`."""
    check_no_hook()
    spec = build_spec(scenario)
    add(spec, body=BALL)
    return spec.compile()


def add(spec: mujoco.MjSpec, *, body: str) -> None:
    """Give ``spec`` the sensor of the ball's ``body`` and its table (to :func:`fill` once compiled)."""
    spec.add_sensor(name=NAME, type=mujoco.mjtSensor.mjSENS_USER, dim=1, objtype=mujoco.mjtObj.mjOBJ_BODY,
                    objname=body, needstage=mujoco.mjtStage.mjSTAGE_ACC,
                    datatype=mujoco.mjtDataType.mjDATATYPE_REAL)
    spec.add_numeric(name=TABLE, data=[0.0] * SIZE)


def has(model: mujoco.MjModel) -> bool:
    """Whether ``model`` carries the sensor and its table (:func:`add`)."""
    names = {model.numeric(k).name for k in range(model.nnumeric)}
    return TABLE in names and any(model.sensor(k).name == NAME for k in range(model.nsensor))


def fill(model: mujoco.MjModel) -> bool:
    """Write ``model``'s table for this process (the C functions' addresses are this
    process's); False where the model has no sensor or table."""
    if not has(model):
        return False
    words = table(model)
    words[:] = 0.0
    words[MARK], words[BODY] = MARKER, model.sensor_objid[model.sensor(NAME).id]
    fns = shaped_diagnostics.functions()
    words.view(np.uint64)[FNS:FNS + 3] = [0, fns[1], fns[2]]
    return True


def usable(model: mujoco.MjModel, data: mujoco.MjData) -> bool:
    """Whether the compiled sensor can run on ``model`` and ``data`` (the struct layout holds,
    numba is there) and the model has the sensor."""
    if not has(model):
        return False
    try:
        shaped_diagnostics.check(model, data)
        compiled_sensor()
    except (RuntimeError, ImportError):
        return False
    return True


def compiled_sensor() -> Any:
    """The ``mjcb_sensor`` C function (a ctypes pointer), compiled once, or loaded from the
    disk cache (:mod:`spherebot_mj.control.cache`). RuntimeError or ImportError where it
    cannot be had."""
    if _COMPILED:
        return _COMPILED[0][1]
    import numba
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def address_of(typingctx, ptr):  # type: ignore[no-untyped-def]
        """A ``void*`` as the uint64 the compiled diagnostics take."""
        sig = types.uint64(types.voidptr)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            return builder.ptrtoint(args[0], ir.IntType(64))

        return sig, codegen

    source, scope, constants = shaped_diagnostics.source()
    dw = {f: off // 8 for f, off in layout.offsets("mjData", ("qvel",)).items()}
    mw = {f: off // 8 for f, off in layout.offsets("mjModel", ("nv", "nnumeric", "numeric_adr",
                                                               "numeric_size", "numeric_data")).items()}
    constants = {"S_DLAST": max(dw.values()), "S_MLAST": max(mw.values()),
                 "STAGE_ACC": int(mujoco.mjtStage.mjSTAGE_ACC), "C_MARKER": MARKER, "C_SIZE": SIZE,
                 "C_BODY": BODY, "C_FNS": FNS, "C_FORCE": FORCE, "C_BUF": BUF, "C_ROW": ROW, "C_KEY": KEY,
                 "ASKED": ASKED, "ROW_KEY": ROW_KEY, "ANSWER": ANSWER, "WIDTH": WIDTH, "NOUT": NOUT,
                 **{"S_D_" + f.upper(): w for f, w in dw.items()},
                 **{"S_M_" + f.upper(): w for f, w in mw.items()},
                 **constants}
    source += SENSOR
    scope = {**scope, **constants, "address_of": address_of}
    fake = _types.SimpleNamespace(name="contact_sensor", fingerprint="")
    fn, from_file = cache.function(source, scope, "contact_sensor",
                                   cache_key=cache.key(source, constants, law=fake, plan=("contact", 0)))
    space = fn.__globals__  # the per-state arithmetic it calls: the diagnostics' own, compiled alike
    space["diagnose"] = numba.njit(error_model="numpy", nogil=True, cache=from_file)(space["diagnose"])
    cf = numba.cfunc(types.void(types.voidptr, types.voidptr, types.int32), error_model="numpy",
                     cache=from_file)(fn)
    _COMPILED.append((cf, cf.ctypes))  # the cfunc kept alive with its pointer
    return cf.ctypes


SENSOR = '''

def contact_sensor(m, d, stage):
    if stage != STAGE_ACC:
        return
    ma = address_of(m)
    da = address_of(d)
    mw = numba.carray(as_u64(ma), (S_MLAST + 1,))
    nnum = int(mw[S_M_NNUMERIC])
    if nnum < 2:
        return
    nadr = numba.carray(as_i32(mw[S_M_NUMERIC_ADR]), (nnum,))
    nsize = numba.carray(as_i32(mw[S_M_NUMERIC_SIZE]), (nnum,))
    for k in range(1, nnum):
        if nsize[k] == C_SIZE:
            t = numba.carray(as_f64(mw[S_M_NUMERIC_DATA] + np.uint64(8 * nadr[k])), (C_SIZE,))
            if t[0] == C_MARKER:
                tu = numba.carray(as_u64(mw[S_M_NUMERIC_DATA] + np.uint64(8 * nadr[k])), (C_SIZE,))
                if tu[C_BUF] == 0:
                    return
                at = tu[C_BUF] + np.uint64(8 * WIDTH * int(t[C_ROW]))
                row = numba.carray(as_f64(at), (WIDTH,))
                if row[ROW_KEY] == t[C_KEY] and row[ASKED] == 1.0:  # asked: the sample's state, once
                    dw = numba.carray(as_u64(da), (S_DLAST + 1,))
                    v = numba.carray(as_f64(dw[S_D_QVEL]), (1, int(mw[S_M_NV])))
                    out = numba.carray(as_f64(at + np.uint64(8 * ANSWER)), (1, NOUT))
                    diagnose(ma, da, tu[C_FNS:C_FNS + 3], v, v, int(t[C_BODY]), out, t[C_FORCE:C_FORCE + 6],
                             False, 0)
                    row[ASKED] = 0.0
                return
'''


class Tables:
    """The contact sensors of the robots ``models`` (built with it), in this process: each
    model's table filled and pointed at its row of :attr:`words` (N, :data:`WIDTH`), where the
    batch asks (:meth:`ask`), the callback answers and clears the question, and the batch reads
    the answers and which robots were not answered (:meth:`answers`, :meth:`unanswered`): one
    numpy call each a sample. Its key, in each table and row, ties them: a model whose table
    holds another key is not answered. Keep it alive while the models step."""

    def __init__(self, models: list[mujoco.MjModel]) -> None:
        n = len(models)
        with _POOL_LOCK:
            fits = [i for i, w in enumerate(_FREE) if len(w) >= n]
            store = (_FREE.pop(min(fits, key=lambda i: len(_FREE[i]))) if fits
                     else np.zeros((max(n, 1), WIDTH)))
            key = float(next(_KEYS))
        self.words = store[:n]
        self.words[:] = 0.0
        self.words[:, ROW_KEY] = key
        views = []
        for r, m in enumerate(models):
            if not fill(m):
                raise ValueError("a model without the contact sensor: "
                                 "build it with contact_sensor.compile_model")
            t = table(m)
            t[ROW], t[KEY] = r, key
            t.view(np.uint64)[BUF] = store.ctypes.data
            views.append(t)
        # gone with this object: the models point nowhere, the rows hold no key, the array is reused
        weakref.finalize(self, _release, views, store)

    def ask(self) -> None:
        """Have the next forward of each robot compute its diagnostics."""
        self.words[:, ASKED] = 1.0

    def unanswered(self) -> np.ndarray:
        """(N,) bool: the robots asked whose forward has not answered since."""
        return self.words[:, ASKED] != 0.0

    def answers(self) -> np.ndarray:
        """(N, :data:`.shaped_diagnostics.NOUT`): what each robot's last asked forward computed
        (a view)."""
        return self.words[:, ANSWER:]


def _release(views: list[np.ndarray], store: np.ndarray) -> None:
    for t in views:
        t.view(np.uint64)[BUF] = 0
    store[:, ROW_KEY] = 0.0
    with _POOL_LOCK:
        _FREE.append(store)


def table(model: mujoco.MjModel) -> np.ndarray:
    """The table of ``model`` (a view into its numeric data); KeyError where it has none."""
    k = model.numeric(TABLE).id
    start = int(model.numeric_adr[k])
    return model.numeric_data[start:start + int(model.numeric_size[k])]


def installed() -> shared_hook:
    """The sensor callback as ``mjcb_sensor`` for a ``with`` block (:class:`.hook.shared_hook`),
    entered as False, installing nothing, where another sensor callback is set (the batch then
    forwards each robot at its samples). RuntimeError or ImportError where it cannot be
    compiled (:func:`usable` says so first)."""
    return shared_hook("mjcb_sensor", compiled_sensor)
