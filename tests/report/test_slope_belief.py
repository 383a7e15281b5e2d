"""The sweep report's cost of a wrong belief of the floor: the angle between the believed and the
true normal, and the final error per degree of it, over the runs of a law that believes a slope."""

import numpy as np
import pytest

from spherebot_mj.report import slope_belief


def spec(**set_):
    return {"set": set_, "grid": {}, "random": {},
            "base": {"controller": {"law": "los-slope"}, "ground": {"slope_deg": 0.0}}}


def cols(**c):
    n = len(next(iter(c.values())))
    base = {"run": np.arange(n, dtype=float), "diverged": np.zeros(n, bool), "law_failed": np.zeros(n, bool),
            "position_holds": np.zeros(n, bool)}
    return {**base, **{k: np.asarray(v) for k, v in c.items()}}


def test_the_angle_between_the_normals_and_the_cost_per_degree():
    """On 5 degrees falling towards 120: believing 4 is 1 degree off, 100 for 120 is
    2 asin(sin 5 sin 10) = 1.7343 degrees, level 5 degrees; with the issue's costs (2.9, 5.0 and
    14.7 cm: the rolling model, tests/control/test_los_slope.py) the median cost is 2.9 cm per
    degree. A law that reads no slope, a run below tan(alpha) (it slides) and a stopped run are
    left out; the bins hold the runs by angle."""
    laws = np.array(["los-slope"] * 4 + ["paper", "los-slope", "los-slope"], dtype=object)
    c = cols(**{"controller.law": laws,
                "ground.slope_deg": [5.0] * 7,
                "controller.slope_deg": [4.0, 5.0, 0.0, 5.0, 0.0, 0.0, 0.0],
                "controller.slope_azimuth_deg": [120.0, 100.0, 120.0, 120.0, 120.0, 120.0, 120.0],
                "contact.friction": [1.0] * 5 + [0.05, 1.0],
                "final_position_error": [0.029, 0.050, 0.147, 1e-4, 0.7, 30.0, 5.0]})
    c["diverged"][6] = True
    sp = spec(**{"ground.slope_azimuth_deg": 120.0})
    html = "".join(slope_belief.section(c, sp))
    sideways = np.degrees(2 * np.arcsin(np.sin(np.radians(5)) * np.sin(np.radians(10))))
    assert sideways == pytest.approx(1.7343, abs=1e-4)
    assert "Over the 3 runs whose believed normal" in html and "(of 4 that ran" in html
    # per degree: 2.9, 50 / 17.343 = 2.883, 14.7 / 5 = 2.94: the median 2.9
    assert "the final position error is 2.9 cm per degree" in html
    assert "<td>1 – 2°</td><td>2</td>" in html and "<td>4 – 8°</td><td>1</td><td>14.7 cm" in html
    assert "<td>0 – 0.05°</td><td>1</td>" in html  # the right belief, counted apart


def test_no_section_without_a_wrong_belief():
    """A sweep whose runs believe the floor they stand on, or whose laws read no slope, gets none."""
    right = cols(**{"ground.slope_deg": [5.0, 2.0], "controller.slope_deg": [5.0, 2.0],
                    "final_position_error": [1e-4, 1e-4]})
    assert slope_belief.section(right, spec()) == []
    other = cols(**{"controller.law": np.array(["paper", "los"], dtype=object),
                    "ground.slope_deg": [5.0, 5.0],
                    "controller.slope_deg": [0.0, 0.0], "final_position_error": [0.7, 0.15]})
    assert slope_belief.section(other, spec()) == []
