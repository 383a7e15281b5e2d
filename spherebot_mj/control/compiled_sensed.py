"""The compiled callback of a law on the estimate (``[sensing] state = "estimated"``).

What :mod:`spherebot_mj.sim.sensed` does in Python, compiled by numba into a C
``mjcb_control`` as :mod:`.compiled` does for a law on the truth, with the same functions:

* the run's sensing lives in one float64 array (:mod:`spherebot_mj.sensing.buffer`: the
  sensors' settings and pre-drawn noise, the estimator's state, the hold and the latency
  queue), whose address the run writes into the last word of its ``d->userdata`` (as a
  64-bit integer; 0: none, and the callback does nothing). One array a run, so the robots
  of a batch never share a state;
* the IMU's true rate and specific force come from ``d->sensordata`` (MuJoCo's gyro and
  accelerometer at the IMU's site, their addresses written into the array); the sensors'
  errors from the pre-drawn noise (:func:`~spherebot_mj.sensing.buffer.read`), then the
  estimator's update and belief (:mod:`spherebot_mj.sensing.builtin`), compiled with it;
* the law on the belief, its torque queued to take effect ``sensing.latency`` later, held
  between updates; a law that raises or returns a torque that is not finite sets the status
  words of :mod:`.compiled` (with the belief it was called on), as there.

The Python callback counts physics steps with the loop's clock; this one from ``d->time``:
a call is a step's first when its time is new (euler and the implicit integrators), or, with
RK4, whose last stage runs at the next step's time, when it is the second call in a row at a
time at least 3/4 of a step past the last step's (MuJoCo calls the callback at t, t + h/2,
t + h/2, t + h within a step, and the loop's own ``mj_forward`` at a sample's t). So the
two paths update at the same calls and give the same trajectories bit for bit
(tests/control/test_compiled_sensed.py). Body torques only: a wheeled robot on the estimate
runs the Python callback.
"""

from __future__ import annotations

import ctypes
import functools
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from ..errors import CallbackError
from . import cache, compiled, jit, layout, words
from .gains import CONTROLLER
from .law import Law

if TYPE_CHECKING:
    from ..scenario import Scenario

_SENSING = ("spherebot_mj.sensing.", "spherebot_mj.so3")  # the estimator's helpers, compiled with it


def nuserdata() -> int:
    """The userdata words of a spherebot model with body torques whose law reads the estimate."""
    return words.NUSERDATA + 1


def eligible(scenario: Scenario) -> bool:
    """True for a law on the estimate with body torques, no controller rate or noise of its own
    (they are refused with [sensing]), no state of its own (a law with state runs in Python,
    :mod:`.state`) and numba installed."""
    from . import sensing

    return (sensing.estimated(scenario) and scenario.wheels is None and scenario.controller.rate is None
            and not sensing.noisy(scenario) and not scenario.law.stateful and jit.have_numba())


def usable(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> bool:
    """:func:`eligible`, the law compiles and the callback reads this model and data right;
    else False (with the warning of :func:`.compiled.usable` where the law does not compile)."""
    if not eligible(scenario):
        return False
    try:
        from ..sensing import plugin

        callback(scenario.law, plugin.of(scenario))
        check(model, data, nvalues=len(scenario.law.params))
    except Exception as exc:  # noqa: BLE001 - any failure here means: use the Python path
        compiled.warn_python(scenario.law, exc)
        return False
    return True


def check(model: mujoco.MjModel, data: mujoco.MjData | None = None, *, nvalues: int) -> None:
    """Raise CallbackError unless the callback reads the right memory of this model and data."""
    names = [model.numeric(i).name for i in range(model.nnumeric)]
    if ((model.nq, model.nv, model.nu) != (7, 6, 3) or model.nuserdata != nuserdata() or not names
            or names[0] != CONTROLLER or model.numeric_adr[0] != 0
            or model.numeric_size[0] != max(nvalues, 1)):
        raise CallbackError(f"the compiled sensed controller needs a spherebot model with body torques, "
                            f"{nuserdata()} userdata words and the law's {nvalues} values first in "
                            f"'{CONTROLLER}': build it with spherebot_mj.sim.model")
    layout.check(model, data)
    if data is not None:
        off = layout.offsets("mjData", ("sensordata",))
        got = layout.words(data._address, off, ctypes.sizeof(layout.structure("mjData")))
        if got["sensordata"] != data.sensordata.ctypes.data:
            raise CallbackError("this MuJoCo's mjData.sensordata is not where mujoco.introspect says")


def attach(buf: np.ndarray, userdata: np.ndarray, gyro: int, accel: int) -> None:
    """Point the run's ``userdata`` (one model's, (nuserdata,)) at its sensing buffer ``buf``
    (kept alive by the caller for the run), with the addresses of the model's gyro and
    accelerometer in ``sensordata``."""
    from ..sensing import buffer

    buf[buffer.GYRO_ADR], buf[buffer.ACCEL_ADR] = gyro, accel
    userdata.view(np.uint64)[nuserdata() - 1] = buf.ctypes.data


ESTIMATOR = 3.0  # a status value beside words.RAISED and NOT_FINITE: the estimator failed


def failure(law: Law, values: tuple[float, ...], userdata: Any, code: Any) -> str:
    """The failure recorded in a run's ``userdata``: the estimator's (``code``, a
    :class:`spherebot_mj.sensing.plugin.Code`), else the law's (:func:`.words.failure`)."""
    from ..sensing import plugin

    if float(userdata[words.STATUS]) == ESTIMATOR:
        return plugin.failure_message(code.name, float(userdata[words.FAIL_TIME]))
    return words.failure(law, values, userdata)


@functools.lru_cache(maxsize=16)
def callback(law: Law, code: Any = None) -> Any:
    """The compiled ``mjcb_control`` of ``law`` on the belief of the estimator ``code`` (a
    :class:`spherebot_mj.sensing.plugin.Code`; None: the built-in one), body torques: a ctypes
    function pointer, once per law, estimator and process, from the disk cache (:mod:`.cache`)
    once any process compiled it. Raises CallbackError when numba cannot."""
    import numba
    from numba import types

    from .. import so3
    from ..sensing import buffer, builtin, plugin

    code = plugin.BUILTIN_CODE if code is None else code

    dw_ = {f: off // 8 for f, off in layout.offsets("mjData", (*layout.DATA_FIELDS, "sensordata")).items()}
    mw_ = {f: off // 8 for f, off in layout.offsets("mjModel", layout.MODEL_FIELDS).items()}
    k = len(law.params)

    nuser = nuserdata()
    args = (", (0.0, 0.0, 0.0)" if law.uses_momentum else "") + "".join(f", u[{i}]" for i in range(k))
    B = {name: getattr(buffer, name) for name in (
        "K", "RK4", "STEP_S", "TRIG", "PREV", "STEP", "CALLS", "HOLD", "CTRL_LAG", "NQUEUE", "QHEAD",
        "QLEN", "CTRL", "O_QUEUE", "O_STATE", "O_GAPS", "GYRO", "ACCEL", "FIX", "GYRO_ADR", "ACCEL_ADR",
        "LENGTH")}
    body = [
        "mw = numba.carray(m, (MLAST + 1,), dtype=np.uint64)",
        "if (mw[NQ] != 7 or mw[NV] != 6 or mw[NU] != 3 or mw[NNUMERIC] < 1",
        f"        or mw[NNUMERICDATA] < {max(k, 1)} or mw[NUSERDATA] != {nuser}):",
        "    return  # not a spherebot's model on the estimate: the hook is process-global",
        "dw = numba.carray(d, (DLAST + 1,), dtype=np.uint64)",
        f"flag = numba.carray(as_doubles(dw[USER]), ({nuser},))",
        f"address = numba.carray(as_words(dw[USER]), ({nuser},))[{nuser - 1}]",
        "if address == 0:",
        "    return",
        "head = numba.carray(as_doubles(address), (HEADER,))",
        "buf = numba.carray(as_doubles(address), (int(head[LENGTH]),))",
        "c = numba.carray(as_doubles(dw[DCTRL]), (3,))",
        "dd = numba.carray(d, (DLAST + 1,), dtype=np.float64)",
        "t = dd[TIME]",
        "calls = buf[CALLS]",
        "if calls == 0.0:",
        "    new = True",
        "elif buf[RK4] != 0.0:  # RK4's last stage runs at the next step's time: its second call there",
        "    new = t > buf[TRIG] + 0.75 * buf[STEP_S] and t == buf[PREV]",
        "else:",
        "    new = t != buf[TRIG]",
        "buf[PREV] = t",
        "buf[CALLS] = calls + 1.0",
        "if new:",
        "    if calls != 0.0:",
        "        buf[STEP] += 1.0",
        "    buf[TRIG] = t",
        "    step = int(buf[STEP])",
        "    if flag[STATUS] == 0.0 and step % int(buf[HOLD]) == 0:",
        f"        u = numba.carray(as_doubles(mw[NUMERIC]), ({max(k, 1)},))",
        "        q = numba.carray(as_doubles(dw[QPOS]), (7,))",
        "        ga = int(buf[GYRO_ADR])",
        "        aa = int(buf[ACCEL_ADR])",
        "        sd = numba.carray(as_doubles(dw[SENSOR]), (max(ga, aa) + 3,))",
        "        st = buf[int(buf[O_STATE]):int(buf[O_GAPS])]",
        "        got = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)",
        "        status = 0.0",
        "        try:  # the estimator: a user's may raise, or give a belief that is not finite",
        "            read(buf, t, sd[ga], sd[ga + 1], sd[ga + 2], sd[aa], sd[aa + 1], sd[aa + 2],",
        "                 q[0], q[1])",
        f"            update(st, buf[0:{builtin.NPARAMS}], t, buf[GYRO:GYRO + 3], buf[ACCEL:ACCEL + 3],",
        "                   buf[FIX:FIX + 5])",
        "            got = belief(st)",
        "        except Exception:",
        "            status = ESTIMATOR",
        "        for i in range(9):",
        "            if not got[i] - got[i] == 0.0:",
        "                status = ESTIMATOR",
        "        x, y, qw, qx, qy, qz, w1, w2, w3 = got",
        "        R = entries(qw, qx, qy, qz)",
        "        t1 = 0.0",
        "        t2 = 0.0",
        "        t3 = 0.0",
        "        if status != 0.0:",
        "            flag[STATUS] = status",
        "            flag[FAIL_TIME] = t",
        "        else:",
        "          try:",
        f"            t1, t2, t3 = law(x, y, R, (w1, w2, w3){args})",
        "          except Exception:",
        "            status = RAISED",
        "          if status == 0.0 and not (t1 - t1 == 0.0 and t2 - t2 == 0.0 and t3 - t3 == 0.0):",
        "            status = NOT_FINITE",
        "        if status == RAISED or status == NOT_FINITE:  # as words.failure() reads it: the belief",
        "            flag[STATUS] = status",
        "            flag[FAIL_TIME] = t",
        "            flag[FAIL_OUT] = t1",
        "            flag[FAIL_OUT + 1] = t2",
        "            flag[FAIL_OUT + 2] = t3",
        "            for i in range(9):",
        "                flag[FAIL_STATE + i] = got[i]",
        "            for i in range(3):",
        "                flag[FAIL_STATE + 9 + i] = 0.0",
        "        elif status == 0.0:  # queued: it takes effect CTRL_LAG steps on",
        "            n = int(buf[NQUEUE])",
        "            o = int(buf[O_QUEUE]) + 4 * ((int(buf[QHEAD]) + int(buf[QLEN])) % n)",
        "            buf[o] = step + buf[CTRL_LAG]",
        "            buf[o + 1] = t1",
        "            buf[o + 2] = t2",
        "            buf[o + 3] = t3",
        "            buf[QLEN] += 1.0",
        "    while buf[QLEN] > 0.0:",
        "        o = int(buf[O_QUEUE]) + 4 * int(buf[QHEAD])",
        "        if buf[o] > step:",
        "            break",
        "        for i in range(3):",
        "            buf[CTRL + i] = buf[o + 1 + i]",
        "        buf[QHEAD] = (int(buf[QHEAD]) + 1) % int(buf[NQUEUE])",
        "        buf[QLEN] -= 1.0",
        "if flag[STATUS] != 0.0:",
        "    for i in range(3):",
        "        c[i] = 0.0",
        "else:",
        "    for i in range(3):",
        "        c[i] = buf[CTRL + i]",
        "if flag[CAPTURE] == 1.0:  # the engine's capture, as compiled.py's",
        "    flag[CAPTURE] = 2.0",
        "elif flag[CAPTURE] == 2.0:",
        "    acc = numba.carray(as_doubles(dw[WARM]), (3,))",
        "    flag[ACC] = acc[0]",
        "    flag[ACC + 1] = acc[1]",
        "    flag[ACC + 2] = acc[2]",
        "    flag[CAPTURE] = 0.0",
    ]
    source = (f"# estimator {code.name} {code.fingerprint}\ndef control(m, d):\n"
              + "".join(f"    {line}\n" for line in body))
    seen: dict[Any, Any] = {}
    fn = jit.jitted(law.function, numba, seen)
    functions = {"numba": numba, "np": np, "as_doubles": layout.pointer_of(types.float64),
                 "as_words": layout.pointer_of(types.uint64),
                 "entries": numba.njit(so3.quat_entries, error_model="numpy"), "law": fn,
                 "read": jit.jitted(buffer.read, numba, seen, _SENSING),
                 "update": jit.jitted(code.update, numba, seen, _SENSING),
                 "belief": jit.jitted(code.belief, numba, seen, _SENSING)}
    constants = {"QPOS": dw_["qpos"], "DCTRL": dw_["ctrl"], "WARM": dw_["qacc_warmstart"],
                 "USER": dw_["userdata"],
                 "TIME": dw_["time"], "SENSOR": dw_["sensordata"], "DLAST": max(dw_.values()),
                 "NU": mw_["nu"], "NQ": mw_["nq"], "NV": mw_["nv"], "NNUMERIC": mw_["nnumeric"],
                 "NNUMERICDATA": mw_["nnumericdata"], "NUSERDATA": mw_["nuserdata"],
                 "NUMERIC": mw_["numeric_data"], "MLAST": max(mw_.values()), "HEADER": buffer.HEADER,
                 "STATUS": words.STATUS, "FAIL_TIME": words.FAIL_TIME, "FAIL_OUT": words.FAIL_OUT,
                 "FAIL_STATE": words.FAIL_STATE, "RAISED": words.RAISED,
                 "NOT_FINITE": words.NOT_FINITE, "ESTIMATOR": ESTIMATOR, "CAPTURE": words.CAPTURE,
                 "ACC": words.ACC, **B}
    control, from_file = cache.function(source, {**functions, **constants}, "control",
                                        cache_key=cache.key(source, constants, law=law, plan=("sensed", 3)))
    try:
        cf = numba.cfunc(types.void(types.voidptr, types.voidptr), error_model="numpy",
                         cache=from_file)(control)
    except Exception as exc:  # noqa: BLE001 - numba's errors are many; the message says it
        raise CallbackError(jit.numba_reason(exc)) from None
    jit.keep(cf)
    return cf.ctypes
