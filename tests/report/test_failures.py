"""report/failures.py: why a sweep's runs fail, counted from the table."""

from __future__ import annotations

import re

import numpy as np

from spherebot_mj.report import failures
from spherebot_mj.report.table import wilson

SPEC = {"base": {"name": "paper-a", "robot": {"mass": 2.0}, "ground": {"slope_deg": 0.0}},
        "set": {}, "grid": {"contact.friction": [0.35, 1.0]}, "random": {}, "n_random": 3}


def _cols(**extra):
    """Six runs, three at each friction; runs 1 and 4 miss the spin claim, run 5 diverged."""
    cols = {"run": np.arange(6.0), "contact.friction": np.array([0.35] * 3 + [1.0] * 3),
            "converged": np.array([1, 0, 1, 1, 0, 0], bool),
            "diverged": np.array([0, 0, 0, 0, 0, 1], bool),
            "position_holds": np.array([1, 1, 1, 1, 1, 0], bool),
            "spin_holds": np.array([1, 0, 1, 1, 0, 0], bool),
            "slip_free": np.array([1, 1, 0, 1, 1, 1], bool),
            "initial_distance": np.array([1.0, 2, 3, 4, 5, 6]),
            "initial_los_tilt_deg": np.zeros(6)}
    cols.update(extra)
    return cols


def _row(html: str, what: str) -> list[str]:
    row = re.search(r"<tr><td>" + re.escape(what) + r"</td>(.*?)</tr>", html)
    assert row, what
    return re.findall(r"<td>(.*?)</td>", row.group(1))


def test_each_reason_is_counted_among_the_failed_and_the_converged():
    html = "".join(failures.section(_cols(), SPEC, ("position", "spin")))
    assert "3 runs did not meet every claim" in html
    assert _row(html, "diverged (the physics)") == ["1 of 3", "0 of 3"]
    assert _row(html, "spin not within tolerance") == ["2 of 3", "0 of 3"]  # the diverged run is not counted
    assert _row(html, "position not within tolerance") == ["0 of 3", "0 of 3"]
    assert _row(html, "slipped (not slip-free)") == ["0 of 3", "1 of 3"]


def test_the_rate_along_a_swept_parameter_has_its_wilson_interval():
    html = "".join(failures.section(_cols(), SPEC, ("position", "spin")))
    cells = _row(html, "contact.friction")
    lo, hi = wilson(2, 3)
    assert cells == ["0.35", "2/3", f"{lo:.0%} – {hi:.0%}", "1"]


def test_a_slope_steeper_than_the_friction_allows_is_named_from_the_closed_form():
    """Below mu = tan(alpha) the ball cannot hold still: on a 20 degree slope (tan 0.364, sin
    0.342) the runs at friction 0.35 are named, those at 1.0 are not; the spin claim at rest
    needs |s| sin(alpha) within its tolerance, which no run on that slope meets."""
    spec = {**SPEC, "set": {"ground.slope_deg": 20.0}}
    reasons = failures._ground_reasons(_cols(), spec)
    assert reasons["friction below tan α (it cannot hold still on the slope)"].tolist() == [1, 1, 1, 0, 0, 0]
    assert reasons["a slope where the spin claim cannot be met at rest (|s| sin α > its tolerance)"].all()
    assert failures._ground_reasons(_cols(), SPEC) == {}  # a plane, no airborne column: nothing


def test_runs_that_held_their_claims_but_are_no_result_are_named_with_their_reasons():
    cols = _cols(claims_hold=np.array([1, 0, 1, 1, 1, 0], bool),
                 contact_physical=np.array([1, 1, 1, 1, 0, 1], bool),
                 excluded=np.array(["", "", "", "", "a contact artefact", ""], dtype=object))
    text = "".join(failures.excluded_html(cols))
    assert "1 of the 4 runs whose claims held are excluded" in text and "a contact artefact: 1" in text
    cols["excluded"][4], cols["converged"][4] = "", True
    assert "Every run whose claims held is one (4 runs)" in "".join(failures.excluded_html(cols))
    assert failures.excluded_html(_cols()) == []  # a table written before the verdicts
