"""The words a compiled callback shares with the loops beside the state: ``d->userdata`` word
by word (the engine's capture, the law's status and what it failed on, the motors' commands
and work), the model a callback can drive (:func:`sizes`, :func:`nuserdata`, :func:`check`),
and the law's recorded failure in the Python path's words (:func:`failure`).
:mod:`.compiled` and :mod:`.compiled_sensed` write these words; ``sim``'s loops read them."""

from __future__ import annotations

from typing import Any

import mujoco

from ..actuation.kind import BODY, Plan
from ..errors import CallbackError
from . import layout
from .gains import CONTROLLER
from .law import Law

# d->userdata, word by word (see the module docstring)
CAPTURE, ACC = 0, 1  # the engine's capture flag, and the acceleration it captured (3)
STATUS, FAIL_TIME, FAIL_OUT, FAIL_STATE = 4, 5, 6, 9  # the law's status; when, what, on what (9)
RAISED, NOT_FINITE = 1.0, 2.0  # status values (0: the law has answered every call)
CTRL_AT = FAIL_STATE + 12  # after x, y, quaternion (w, x, y, z), body angular velocity, wheels' momentum:
# the motors' commands at the captured sample's state (one per motor of a wheeled model)
NUSERDATA = CTRL_AT  # the words every spherebot model has; a wheeled one has one more per motor
NTALLY = 10  # a wheeled model's last words, and 2 a motor: the motors' work (spherebot_mj.sim.work)


def nuserdata(plan: Plan) -> int:
    """The userdata words of a spherebot model with the actuation ``plan`` (a wheeled one: the
    motors' commands, then :data:`NTALLY` words of the motors' work, :mod:`spherebot_mj.sim.work`)."""
    return NUSERDATA + (3 * plan.wheels + NTALLY if plan.wheels else 0)


def sizes(plan: Plan) -> tuple[int, int, int]:
    """(nq, nv, nu) of a spherebot model whose actuation is ``plan``: ``Plan("body", 3)`` (three
    body torques) or ``Plan("wheels", k)`` (k reaction wheels, one hinge and motor each)."""
    kind, k = plan
    return (7, 6, 3) if kind == "body" else (7 + k, 6 + k, k)


def check(model: mujoco.MjModel, data: mujoco.MjData | None = None, *, nvalues: int | None = None,
          plan: Plan = BODY, ndata: int = 0) -> None:
    """Raise CallbackError unless the callback reads the right memory of this model and data
    (:func:`.layout.check`), the model is a spherebot's with the actuation ``plan``, and,
    given ``nvalues``, it carries that many law parameters and ``ndata`` numbers of the
    actuation's drive."""
    names = [model.numeric(k).name for k in range(model.nnumeric)]
    want = sizes(plan)
    nuser = nuserdata(plan)
    if (model.nq, model.nv, model.nu) != want or model.nuserdata != nuser or CONTROLLER not in names:
        raise CallbackError(f"the compiled controller needs a spherebot model (nq, nv, nu = {want}, "
                            f"{nuser} userdata, custom numeric '{CONTROLLER}'): "
                            "build it with spherebot_mj.sim.model")
    i = names.index(CONTROLLER)
    if model.numeric_adr[i] != 0 or (nvalues is not None
                                     and model.numeric_size[i] != max(nvalues + ndata, 1)):
        raise CallbackError(f"custom numeric '{CONTROLLER}' must come first and hold the law's "
                            f"{nvalues} parameter values and the drive's {ndata} numbers")
    layout.check(model, data)


def failure(law: Law, values: tuple[float, ...], userdata: Any) -> str:
    """The law's failure recorded in a run's ``userdata``, in the Python path's words
    (:func:`~spherebot_mj.control.answer.failure_message`): the exception (the law called again
    in Python on the stored state gives its text), or the value it returned."""
    from .. import so3
    from .answer import failure_message, three_torques

    u = [float(v) for v in userdata]
    x, y, qw, qx, qy, qz, w1, w2, w3, h1, h2, h3 = u[FAIL_STATE:FAIL_STATE + 12]
    R, w = so3.quat_entries(qw, qx, qy, qz), (w1, w2, w3)
    got = tuple(u[FAIL_OUT:FAIL_OUT + 3])
    try:  # the same state in Python: its words (math.sqrt(-1) raises there, is NaN compiled)
        out = law(x, y, R, w, values, (h1, h2, h3))
    except Exception as exc:  # noqa: BLE001 - the law's own exception, now with its text
        return failure_message(law.name, u[FAIL_TIME], x, y, w, exc=exc)
    if three_torques(out) is None:  # NaN in Python too, or None, which compiled code cannot unpack
        return failure_message(law.name, u[FAIL_TIME], x, y, w, out=out)
    if u[STATUS] == NOT_FINITE:
        return failure_message(law.name, u[FAIL_TIME], x, y, w, out=got)
    return failure_message(law.name, u[FAIL_TIME], x, y, w,
                           note=f"raised inside the compiled callback; called again in Python on "
                                f"the same state it returned {out!r}")


__all__ = ["ACC", "CAPTURE", "CTRL_AT", "FAIL_OUT", "FAIL_STATE", "FAIL_TIME", "NOT_FINITE", "NTALLY",
           "NUSERDATA", "RAISED", "STATUS", "check", "failure", "nuserdata", "sizes"]
