"""The slope section: the closed forms it states, only those the analysis has."""

from spherebot_mj.report import slope


def _slope(rest):
    model = {"knows_the_slope": True, "downhill": 0.1, "across": 0.0, "final_speed": 1e-3,
             "tilt_from_vertical_deg": 5.0, "tilt_from_normal_deg": 0.0, "spin_error": 0.09,
             "spin_error_about_normal": 1e-4}
    return {"slope_deg": 5.0, "azimuth_deg": 0.0, "friction_to_hold": 0.0875, "friction": 0.9,
            "least_spin_error_at_rest": 0.0872, "paper_offset_predicted": 0.05, "paper_rest": rest,
            "models": {"rolling": model, "paper": {**model, "knows_the_slope": False}}}


def test_the_exact_rest_is_said_only_when_solved_and_its_loop_only_for_unequal_moments():
    assert "Exactly" not in slope.html(_slope(None))
    rest = {"downhill": 0.051, "across": 0.002, "distance": 0.051, "spin": 0.99, "equal_moments": True}
    equal = slope.html(_slope(rest))
    assert "0.051 m downhill" in equal and "creeps" not in equal
    assert "creeps around that point" in slope.html(_slope({**rest, "equal_moments": False}))


def test_a_model_that_knows_no_slope_says_so():
    text = slope.html(_slope(None))
    assert "paper model (knows no slope)" in text and "rolling model (knows" not in text
    assert "tan α = 0.0875" in text and "m g sin α / kp = 0.05 m" in text
