"""The sentences the report writes, from the numbers: they must say what the numbers say."""

from spherebot_mj.report import page


def test_the_line_of_sight_sentence_counts_what_it_says():
    """It read "Law paper fails the line-of-sight claim in 0 of 6 runs" for a law failing all 6."""
    assert "fails the line-of-sight claim in all 6 runs" in page.law_sentence("paper", 0, 6, 30.0, 150.0)
    assert "meets the line-of-sight claim in all 6 runs" in page.law_sentence("los", 6, 6, 0.0, 0.1)
    assert "meets the line-of-sight claim in both runs (" in page.law_sentence("los", 2, 2, 0.0, 0.0)
    assert "fails the line-of-sight claim in its one run" in page.law_sentence("x", 0, 1, 9.0, 9.0)
    assert "in 1 of 2 runs and fails it in 1" in page.law_sentence("los", 1, 2, 0.0, 3.0)
    mixed = page.law_sentence("x", 2, 6, 0.1, 40.0)
    assert "meets the line-of-sight claim in 2 of 6 runs and fails it in 4" in mixed
    assert "0.1° to 40°" in mixed


def _claim(scenario, model, claim, holds, value):
    return {"scenario": scenario, "model": model, "claim": claim, "holds": holds, "value": value,
            "final": value, "tolerance": 1.0, "unit": "deg", "required": False, "statement": ""}


def test_findings_name_the_runs_that_hold_fail_or_stopped():
    a = {"laws": {"s": "paper"}, "claims": [
        _claim("s", "paper", "line_of_sight", True, 0.1), _claim("s", "rolling", "line_of_sight", False, 9.0),
        _claim("s", "mujoco", "line_of_sight", False, None),
        *[_claim("s", m, "position", False, None) for m in ("paper", "rolling", "mujoco")],
        *[_claim("s", m, "spin", True, 0.0) for m in ("paper", "rolling", "mujoco")]],
         "no_slip": {}, "differences": {},
         "numerics": {"s": {"reference": None, "verdicts_independent": False}}}
    text = page.findings(a)
    assert "claim (c) line of sight holds in s/paper and <b>fails</b> in s/mujoco, s/rolling" in text
    assert "(s/mujoco stopped before the end)" in text
    assert "claim (a) position → origin <b>is not met</b>: every run stopped before its end" in text
    assert "claim (b) spin R ω → s e3 <b>holds</b> in every scenario and model" in text
    assert "every run of the numerics study stopped early" in text and "DEPEND" not in text
