"""validation/no_slip.py: the no-slip verdict's words, and a scenario whose MuJoCo run failed."""

from __future__ import annotations

from spherebot_mj import scenario
from spherebot_mj.checks import metrics
from spherebot_mj.sim import ideal
from spherebot_mj.validation import no_slip


def test_the_window_and_the_contact_losses_in_words():
    assert no_slip.slip_window(0.0) == "over the whole run"
    assert no_slip.slip_window(2.5) == "after 2.5 s"
    calm = {"airborne": False, "contact_gap_samples": 0, "longest_contact_loss_s": 0.0}
    assert no_slip.contact_gaps(calm) == ""
    let_go = no_slip.contact_gaps({**calm, "contact_gap_samples": 3, "longest_contact_loss_s": 0.004})
    assert "contact lost in 3 samples" in let_go and "0.004 s" in let_go and "not flight" in let_go
    flown = no_slip.contact_gaps({**calm, "airborne": True, "longest_contact_loss_s": 0.25})
    assert "off the floor for 0.25 s" in flown and f"{metrics.AIRBORNE_TIME_CONSTANTS:g} contact" in flown


def test_a_failed_mujoco_run_fails_no_slip_and_keeps_the_rolling_models_need():
    """Without MuJoCo's run nothing is judged, and it never holds; the friction the rolling model
    needs is still reported, its largest over the run."""
    s = scenario.load("paper-a").replace(**{"simulation.duration": 2.0})
    ro = ideal.simulate(s, "rolling")
    out = no_slip.no_slip(s, {"mujoco": None, "rolling": ro}, {}, {"runs": []})
    assert out["holds"] is False and out["verdict"].startswith("not evaluated")
    assert out["mu_required_max"] == float(ro.extras["mu_required"].max()) > 0
    assert out["friction"] == s.contact.friction and "friction_bracket" not in out
