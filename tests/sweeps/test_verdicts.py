"""A sweep's rows carry the single run's verdicts on what is no result: motors saturated, and a
contact artefact. Such a run does not count as converged, even where its claims hold, and the
report says how many were excluded and why."""

import csv

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj import sweeps as sweep
from spherebot_mj.checks import artefacts
from spherebot_mj.checks import wheels as wheel_checks
from spherebot_mj.report import sweep as sweep_report
from spherebot_mj.sweeps import spec as sweep_spec
from tests import laws

WALL = [[2.7, 0.0, 0.2, 4.0, 0.5, 0.0]]  # 0.5 m tall, taller than the 0.4 m radius
LOOSE = {"checks.position_tolerance": 100.0, "checks.spin_tolerance": 100.0}  # claims that cannot miss


def rows(out):
    with open(out / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """Three cells of 1.5 s (claims loose enough that every run meets them): a law asking
    (100, -100, 100) N m of the default wheels' 0.5 N m motors, 20 N m pushing the ball into a
    wall taller than its radius, and the paper's law on a plain floor."""
    out = tmp_path_factory.mktemp("verdicts") / "out"
    spec = sweep_spec.from_dict({
        "name": "verdicts", "base": "paper-a",
        "set": {"simulation.duration": 1.5, **LOOSE,
                "ground.obstacles": WALL, "initial.position": [1.4, 0.0]},
        "grid": {"controller.law": ["paper", laws.spec("overdrive"), laws.spec("push")],
                 "actuators.kind": ["body-torque", "wheels"]},
        "keep_worst": 0}, source="test")
    return spec, out, sweep.run(spec, out)


def test_saturated_motors_and_a_contact_artefact_do_not_count_as_converged(swept):
    """The overdriven wheels sit at their limit in every sample of the last quarter (the single
    run's verdict: at most half), the pushed ball's contact is an artefact: their claims hold,
    yet neither converges, and each row says why; the paper's law on the plain floor with body
    torques is a result and converges. (Before, every one of these rows read converged.)"""
    spec, out, summary = swept
    table = rows(out)
    by = {(r["controller.law"].rsplit(":", 1)[-1], r["actuators.kind"]): r for r in table}
    used = [("overdrive", "wheels"), ("paper", "body-torque"), ("push", "body-torque")]
    assert all(by[k]["claims_hold"] == "True" for k in used)
    over = by[("overdrive", "wheels")]
    assert float(over["saturated_tail_fraction"]) == 1.0 and over["saturation_holds"] == "False"
    assert over["converged"] == "False" and "a motor at its limit" in over["excluded"]
    paper = by[("paper", "body-torque")]
    assert paper["converged"] == "True" and paper["excluded"] == "" and paper["contact_physical"] == "True"
    assert "saturation_holds" not in paper or paper["saturation_holds"] == ""  # no wheels, no verdict
    wall = by[("push", "body-torque")]
    assert wall["contact_physical"] == "False" and wall["converged"] == "False"
    assert "a contact artefact" in wall["excluded"] and "into what it met" in wall["artefact_reason"]
    assert float(wall["max_penetration_over_radius"]) > artefacts.PENETRATION_LIMIT
    excluded = [r for r in table if r["claims_hold"] == "True" and r["converged"] == "False"]
    assert summary["excluded"] == len(excluded) >= 2
    assert summary["converged"] == sum(r["converged"] == "True" for r in table)


def test_the_row_verdicts_are_the_single_runs(swept):
    """The row's penetration, push and saturation are the single MuJoCo run's (the same run,
    RK4 at 1 ms: the deepest penetration to 1e-9 m, the largest push to 1e-6 of it, the motors'
    time at their limit exactly), and so are the verdicts."""
    spec, out, _ = swept
    for r in rows(out):
        if r["actuators.kind"] != ("wheels" if "overdrive" in r["controller.law"] else "body-torque"):
            continue
        s = spec.scenario(int(r["run"]))
        tr = sb.simulate(s, model="mujoco")
        a = artefacts.assess(tr)
        assert float(r["max_penetration_over_radius"]) * s.robot.radius == pytest.approx(
            a["max_penetration_over_radius"] * s.robot.radius, abs=1e-9)
        assert float(r["max_normal_force_over_weight"]) == pytest.approx(a["max_normal_force_over_weight"],
                                                                         rel=1e-6)
        assert (r["contact_physical"] == "True") == (not a["artefact"])
        if s.wheels is not None:
            w = wheel_checks.assess(tr)
            assert float(r["saturated_tail_fraction"]) == w["saturated_tail_fraction"]
            assert (r["saturation_holds"] == "True") == w["checks"]["saturation"]["holds"]


def test_the_report_says_how_many_runs_were_excluded_and_why(swept):
    """The report counts the excluded runs among those whose claims held, with each reason, and
    lists the verdicts among the reasons runs fail."""
    _, out, summary = swept
    page = sweep_report.build(out).read_text()
    held = sum(r["claims_hold"] == "True" for r in rows(out))
    assert f"{summary['excluded']} of the {held} runs whose claims held are excluded" in page
    assert "a contact artefact: " in page
    assert "a motor at its limit in more than half of the last quarter: " in page
    assert "a contact artefact (checks/artefacts.py" in page


def test_the_batched_penetration_is_the_floor_overlap():
    """On a level plane and on a slope the engine's penetration is r less the centre's distance from
    the plane, and its push the contact's share of the centre's acceleration: at rest, m g (the
    normal share, g cos alpha, on a slope)."""
    from spherebot_mj.sim import engine

    q = np.zeros((2, 7))
    q[:, 3] = 1.0
    q[:, 2] = 0.3996
    acc = np.zeros((2, 3))
    res = engine.sample_metrics(q, np.zeros((2, 6)), acc, radius=np.array([0.4, 0.4]), mu=np.ones(2),
                                g=np.full(2, 9.81), spin_rate=np.ones(2))
    np.testing.assert_allclose(res["penetration"], 4e-4, rtol=1e-9)
    np.testing.assert_allclose(res["normal_force_over_weight"], 1.0)
    n = np.array([[np.sin(0.1), 0.0, np.cos(0.1)]] * 2)
    q[:, 0:3] = 0.3996 * n
    res = engine.sample_metrics(q, np.zeros((2, 6)), acc, radius=np.array([0.4, 0.4]), mu=np.ones(2),
                                g=np.full(2, 9.81), spin_rate=np.ones(2), normal=n)
    np.testing.assert_allclose(res["penetration"], 4e-4, rtol=1e-9)
    np.testing.assert_allclose(res["normal_force_over_weight"], np.cos(0.1))
