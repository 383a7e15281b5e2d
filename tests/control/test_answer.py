"""control/answer.py: what a law answered, and the probe of a user's law at the start."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.control import answer
from spherebot_mj.control.answer import failure_message
from spherebot_mj.control.law import from_function
from spherebot_mj.errors import LawError


@pytest.mark.parametrize("out, want", [
    ((1.0, 2.0, 3.0), (1.0, 2.0, 3.0)), (np.array([0.0, -1.0, 2.0]), (0.0, -1.0, 2.0)),
    ((1.0, math.nan, 0.0), None), ((math.inf, 0.0, 0.0), None), ((1.0, 2.0), None), (None, None),
    ("abc", None), ((1.0, 2.0, 3.0, 4.0), None), (("1", 2.0, 3.0), None)])
def test_three_torques_are_three_finite_numbers(out, want):
    assert answer.three_torques(out) == want


def test_answered_raises_in_the_failure_messages_words_unless_lenient():
    def bad(x, y, R, w, k):
        return (k, math.sqrt(-1.0) if x > 1 else 0.0, 0.0)

    assert answer.answered("bad", bad, 0.5, 0.0, 0.0, None, (0.0, 0.0, 0.0), 2.0) == (2.0, 0.0, 0.0)
    with pytest.raises(LawError, match=r"^law 'bad' raised ValueError: math domain error at t = 0.5000 s "
                                       r"\(x = 2, y = 0, w = \[0, 0, 0\]\)$"):
        answer.answered("bad", bad, 0.5, 2.0, 0.0, None, (0.0, 0.0, 0.0), 2.0)
    assert answer.answered("bad", bad, 0.5, 2.0, 0.0, None, (0.0, 0.0, 0.0), 2.0, strict=False) is None


def test_a_user_law_that_keeps_state_is_refused_at_the_start_and_a_pure_one_is_not():
    calls = []

    def counting(x, y, R, w):
        calls.append(1)
        return (float(len(calls)), 0.0, 0.0)

    def pure(x, y, R, w):
        return (-x, -y, 0.0)

    paper = scenario.load("paper-a")  # its start; these laws take no parameters
    s = SimpleNamespace(initial=paper.initial, law_values=(), initial_momentum=(0.0, 0.0, 0.0))
    with pytest.raises(LawError, match="not a pure function of its arguments: called twice on the initial "
                                       r"state it returned \(1.0, 0.0, 0.0\), then \(2.0, 0.0, 0.0\)"):
        answer.check_start(from_function("counting", counting), s)
    answer.check_start(from_function("pure", pure), s)


def test_a_law_failure_message_is_one_line_whatever_the_law_raises():
    text = failure_message("f", 1.0, 0.0, 0.0, (0.0, 0.0, 0.0), exc=ValueError("two\nlines " + "x" * 500))
    assert "\n" not in text and len(text) < 400
    text = failure_message("f", 1.0, 0.0, 0.0, (0.0, 0.0, 0.0), out=np.full((3, 40), np.nan))
    assert "\n" not in text and "not three finite torques" in text
