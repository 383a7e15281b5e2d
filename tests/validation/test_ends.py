"""validation/ends.py: where a run ends against the closed forms (a slope; the wheels' books)."""

from __future__ import annotations

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.sim import ideal
from spherebot_mj.validation import ends

NONE = {"mujoco": None, "rolling": None, "paper": None}


def test_the_slopes_closed_forms():
    """On slope-paper-a (5 degrees, the paper's law, kp 5, 4 kg): holding still takes friction
    tan(alpha), a spin about the vertical misses by at least |s| sin(alpha) at rest, the
    linearised offset is m g sin(alpha) / kp downhill, and the exact rest point lies within 2 %
    of it; the downhill direction lies in the plane and points down."""
    s = scenario.load("slope-paper-a")
    alpha = np.radians(5.0)
    out = ends.slope(s, NONE)
    assert out["friction_to_hold"] == pytest.approx(np.tan(alpha))
    assert out["least_spin_error_at_rest"] == pytest.approx(abs(s.spin_rate) * np.sin(alpha))
    assert out["paper_offset_predicted"] == pytest.approx(4.0 * 9.81 * np.sin(alpha) / 5.0)
    d, n = np.array(out["downhill"]), np.array(out["normal"])
    assert abs(d @ n) < 1e-12 and d[2] < 0 and np.linalg.norm(d) == pytest.approx(1.0)
    assert out["paper_rest"]["downhill"] == pytest.approx(out["paper_offset_predicted"], rel=0.02)
    assert out["models"] == {}  # no run: the closed forms only


def test_the_bookkeeping_predicts_the_end_from_the_claimed_spin():
    """At the claimed end (at rest, spinning at s about the vertical) the wheels must hold
    R^T M(0) - I_c s R^T e3: a settled run holds it (rolling model: 1e-6 N m s); one stopped
    at 5 s, still rolling, does not."""
    s = scenario.load("wheels-paper-a")
    assert ends.wheel_books(ideal.simulate(s, "rolling"))["bookkeeping_gap"] < 1e-6
    early = ideal.simulate(s.replace(**{"simulation.duration": 5.0}), "rolling")
    assert ends.wheel_books(early)["bookkeeping_gap"] > 0.01
