"""validation/ends.py: where a run ends against the closed forms (a slope; the wheels' books)."""

from __future__ import annotations

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.sim import ideal
from spherebot_mj.validation import ends

NONE = {"mujoco": None, "rolling": None, "paper": None}


def test_the_slopes_closed_forms():
    """On slope-paper-a (5 degrees, the paper's law, kp 5, 4 kg), each from the plane's normal
    by another road: holding still takes the friction that balances gravity's pull along the
    plane against its push into it; at rest no-slip leaves only a spin c n about the normal,
    and the nearest to the claimed s e3 misses it by the least spin error (a 1-D minimisation);
    the linearised offset is m g sin(alpha) / kp downhill, and the exact rest point lies within
    2 % of it (measured 1.7 %); the downhill direction lies in the plane and points down."""
    from scipy.optimize import minimize_scalar

    s = scenario.load("slope-paper-a")
    out = ends.slope(s, NONE)
    d, n = np.array(out["downhill"]), np.array(out["normal"])
    g = np.array([0.0, 0.0, -1.0])
    along, into = g - (g @ n) * n, -(g @ n)
    assert out["friction_to_hold"] == pytest.approx(np.linalg.norm(along) / into, rel=1e-12)
    best = minimize_scalar(lambda c: np.linalg.norm(c * n - s.spin_rate * np.array([0.0, 0.0, 1.0])))
    assert out["least_spin_error_at_rest"] == pytest.approx(best.fun, rel=1e-6)
    assert out["paper_offset_predicted"] == pytest.approx(4.0 * 9.81 * np.sin(np.radians(5.0)) / 5.0)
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
