"""control/words.py: the userdata words the callbacks write and the loops read."""

from __future__ import annotations

import math

import numpy as np

from spherebot_mj.actuation.kind import BODY, Plan
from spherebot_mj.control import words
from spherebot_mj.control.builtin import BUILTIN


def test_the_words_do_not_overlap_and_fill_the_model_s_userdata():
    """Each field's words, in order, end to end from 0 to NUSERDATA; a wheeled model adds one
    command a motor, two tally words a motor and NTALLY more."""
    fields = [(words.CAPTURE, 1), (words.ACC, 3), (words.STATUS, 1), (words.FAIL_TIME, 1),
              (words.FAIL_OUT, 3), (words.FAIL_STATE, 12)]
    at = 0
    for start, n in fields:
        assert start == at
        at += n
    assert at == words.CTRL_AT == words.NUSERDATA == words.nuserdata(BODY)
    assert words.nuserdata(Plan("wheels", 4)) == words.NUSERDATA + 3 * 4 + words.NTALLY
    assert words.sizes(Plan("wheels", 4)) == (11, 10, 4) and words.sizes(BODY) == (7, 6, 3)
    assert len({words.RAISED, words.NOT_FINITE, 0.0}) == 3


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
