"""control/words.py: the userdata words the callbacks write and the loops read."""

from __future__ import annotations

import math

import numpy as np

from spherebot_mj.actuation.kind import BODY, Plan
from spherebot_mj.control import words
from spherebot_mj.control.builtin import BUILTIN
from spherebot_mj.sim.model import compile_model

from ..conftest import quiet


def test_the_words_do_not_overlap_and_fill_the_model_s_userdata():
    """Each field's words, in order, end to end from 0 to NUSERDATA; the sizes a plan says are
    those of the model built for it, four wheels on a pyramid too."""
    fields = [(words.CAPTURE, 1), (words.ACC, 3), (words.STATUS, 1), (words.FAIL_TIME, 1),
              (words.FAIL_OUT, 3), (words.FAIL_STATE, 12)]
    at = 0
    for start, n in fields:
        assert start == at
        at += n
    assert at == words.CTRL_AT == words.NUSERDATA == words.nuserdata(BODY)
    c, t = math.cos(math.radians(54.7356)), math.sin(math.radians(54.7356))
    four = {"actuators.kind": "wheels", "wheels.axes": [[t, 0, c], [0, t, c], [-t, 0, c], [0, -t, c]]}
    for s, plan in ((quiet("paper-a"), BODY), (quiet("paper-a", **four), Plan("wheels", 4))):
        model = compile_model(s)
        assert (model.nq, model.nv, model.nu) == words.sizes(plan)
        assert model.nuserdata == words.nuserdata(plan)


def _recorded(status: float, out=(0.0, 0.0, 0.0), x=4.0, y=3.0) -> np.ndarray:
    u = np.zeros(words.NUSERDATA)
    u[words.STATUS], u[words.FAIL_TIME] = status, 1.25
    u[words.FAIL_OUT:words.FAIL_OUT + 3] = out
    u[words.FAIL_STATE:words.FAIL_STATE + 6] = (x, y, 1.0, 0.0, 0.0, 0.0)
    return u


def test_a_failure_is_told_in_the_python_paths_words():
    """The law called again in Python on the recorded state: its own exception's text, or what it
    returned, at the recorded time and place."""
    paper = BUILTIN["paper"]
    values = (5.0, 1.0, 0.2, 0.1, 0.1, 0.1)
    nan = words.failure(paper, values, _recorded(words.NOT_FINITE, out=(math.nan,) * 3))
    assert nan.startswith("law 'paper' ") and "t = 1.2500 s" in nan and "x = 4, y = 3" in nan
    assert "returned (nan, nan, nan), not three finite torques" in nan  # what the callback got

    def raises(x, y, R, w, kp):
        raise ValueError("x beyond the table")

    user = paper.__class__(name="mine", function=raises, params=paper.params[:1])
    told = words.failure(user, (5.0,), _recorded(words.RAISED))
    assert "raised ValueError: x beyond the table" in told and "t = 1.2500 s" in told
