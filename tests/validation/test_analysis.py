"""What validate's analysis makes of the closed-form feasibility prediction: an infeasible
start's claims are marked so, and the verdict compares the prediction with the run."""

from spherebot_mj.validation import analysis


def claims(holds):
    return [{"scenario": "s", "model": "rolling", "claim": c, "holds": holds, "required": True,
             "statement": c} for c in ("position", "spin")]


def test_an_infeasible_start_that_failed_is_reported_as_predicted():
    result = {"claims": claims(False), "checks": [], "feasibility": {}}
    f = {"feasible": False, "sentence": "no law can meet the claims from this start with these wheels: x"}
    analysis._feasibility(result, "s", "rolling", f, ("position", "spin"))
    assert all(c["infeasible"] and "infeasible, predicted before the run" in c["statement"]
               for c in result["claims"])
    check = result["checks"][0]
    assert check["check"] == "feasible" and not check["holds"] and not check["required"]
    assert check["detail"].endswith("the run then missed its required claims (as predicted)")
    assert result["feasibility"]["s"]["rolling"]["agrees"]


def test_an_infeasible_start_that_met_its_claims_contradicts_the_bounds():
    result = {"claims": claims(True), "checks": [], "feasibility": {}}
    f = {"feasible": False, "sentence": "no law ..."}
    analysis._feasibility(result, "s", "rolling", f, ("position",))
    assert not result["feasibility"]["s"]["rolling"]["agrees"]
    assert "against the prediction" in result["checks"][0]["detail"]


def test_a_feasible_start_may_still_fail():
    result = {"claims": claims(False), "checks": [], "feasibility": {}}
    analysis._feasibility(result, "s", "rolling", {"feasible": True, "sentence": "the wheels can hold"}, ())
    assert result["feasibility"]["s"]["rolling"]["agrees"] and result["checks"][0]["holds"]
    assert "infeasible" not in result["claims"][0]
