"""Sweeps of robots whose law reads the estimate: the spec takes ``sensing.*`` keys and an
estimated base (a typo names the keys that exist; MJX refuses in one line), and each row carries
the belief against the truth, equal to what the run's own single run gives (checks/belief.py)."""

import csv
import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from spherebot_mj.checks import belief, believed
from spherebot_mj.report import sweep as sweep_report
from spherebot_mj.sim import closed_loop
from spherebot_mj.sweeps import runner
from spherebot_mj.sweeps import spec as sp
from spherebot_mj.sweeps.spec import SpecError

TINY = {"name": "tiny-belief", "base": "odometry-patch-paper-a", "seed": 1,
        "set": {"simulation.duration": 1.5, "simulation.integrator": "implicitfast",
                # wide, so that within 1.5 s the paper's law meets its claims, in truth and in belief
                "checks.position_tolerance": 3.0, "checks.spin_tolerance": 10.0},
        "grid": {"sensing.fix_rate": [0.0, 10.0], "controller.law": ["paper", "los"]}}


def test_spec_takes_sensing_keys_and_an_estimated_base():
    spec = sp.from_dict({**TINY, "random": {"n": 2, "sensing.seed": {"dist": "randint", "low": 0,
                                                                       "high": 99}}}, source="t")
    assert spec.n_runs == 8
    s = spec.scenario(7)
    assert s.sensing.estimated and s.sensing.fix_rate == 10.0 and s.controller.law == "los"
    assert s.sensing.seed == spec.parameters(7)["sensing.seed"]
    assert sp.load("sensing").n_runs == 96  # the built-in: 2 biases x 3 fix rates x 2 floors x 2 laws x 4


@pytest.mark.parametrize("grid, words", [
    ({"sensing.gyro_bais": [[0.0, 0.0, 0.0]]}, "did you mean 'sensing.gyro_bias'"),
    ({"sensing.fix_rate": [300.0]}, "sensing.fix_rate = 300 Hz is above sensing.rate = 200 Hz"),
    ({"controller.noise_attitude": [0.01]}, "controller.noise_attitude with [sensing]"),
])
def test_bad_sensing_keys_are_one_line(grid, words):
    with pytest.raises(SpecError) as info:
        sp.from_dict({**TINY, "grid": grid}, source="t")
    assert words in str(info.value) and "\n" not in str(info.value)


def test_a_typod_sensing_key_exits_2_in_one_line(tmp_path):
    (tmp_path / "bad.toml").write_text('base = "imu-los-a"\n[grid]\n"sensing.fix_rte" = [1.0]\n')
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "sweep", str(tmp_path / "bad.toml"),
                          "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "did you mean 'sensing.fix_rate'" in res.stderr
    assert res.stderr.strip().count("\n") == 0 and not (tmp_path / "o").exists()


@pytest.mark.parametrize("data", [TINY, {"name": "mixed", "base": "paper-a",
                                          "grid": {"sensing.state": ["truth", "estimated"]}}])
def test_mjx_refuses_an_estimated_run_in_one_line_before_anything_is_written(data):
    """The check ``sweep(engine="mjx")`` makes before it claims a folder (api/sweeps.py), on the
    base and on every value a grid gives ``sensing.state``."""
    from spherebot_mj.api.sweeps import _check_for_mjx
    from spherebot_mj.errors import EngineError

    with pytest.raises(EngineError) as info:
        _check_for_mjx(sp.from_dict(data, source="t"))
    assert "estimated" in str(info.value) and "--engine mujoco" in str(info.value)
    assert "\n" not in str(info.value)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("belief") / "out"
    spec = sp.from_dict(TINY, source="t")
    runner.run(spec, out, nthread=2)
    with open(out / "results.csv", newline="") as f:
        return spec, out, list(csv.DictReader(f))


def test_each_row_carries_its_single_runs_belief(tiny):
    """The row's gaps, believed errors and believed verdicts are those checks/belief.py gives on the
    run's own single run (the batch reproduces it bit for bit, so they are equal, not close)."""
    spec, _, rows = tiny
    assert len(rows) == 4
    for r in rows:
        tr = closed_loop.simulate(spec.scenario(int(r["run"])))
        assert float(r["belief_final_gap"]) == belief.gap(tr)[-1]
        assert float(r["belief_max_gap"]) == belief.gap(tr).max()
        assert float(r["belief_final_attitude_error_deg"]) == belief.attitude_error_deg(tr)[-1]
        assert float(r["belief_final_heading_error_deg"]) == belief.heading_error_deg(tr)[-1]
        assert float(r["believed_final_position_error"]) == believed.errors(tr)["position"][-1]
        verdicts = believed.claims(tr)
        for c in ("position", "spin", "line_of_sight"):
            assert r[f"believes_{c}_holds"] == str(verdicts[c][0])
        believes = all(verdicts[c][0] for c in tr.scenario.law.guarantees)
        assert r["believes_converged"] == str(believes)
        assert r["false_confidence"] == str(believes and r["converged"] != "True")
        assert int(r["belief_fixes"]) == (16 if tr.scenario.sensing.fix_rate else 0)  # 10 Hz, 0 to 1.5 s
    # the gap is odometry's: the true centre where the believed one is, within what fixes allow
    assert all(0 < float(r["belief_final_gap"]) < 0.5 for r in rows)


def test_runs_on_the_truth_carry_no_belief_columns():
    spec = sp.from_dict({"name": "truth", "base": "paper-a", "set": {"simulation.duration": 0.2,
                                                                   "controller.rate": 100.0}}, source="t")
    rows = runner.run_chunk(dataclasses.asdict(spec), 0, 1)
    assert "false_confidence" not in rows[0] and "belief_final_gap" not in rows[0]


def test_the_report_says_how_often_the_robot_is_falsely_confident(tiny):
    _, out, rows = tiny
    page = sweep_report.build(out).read_text()
    n_false = sum(r["false_confidence"] == "True" for r in rows)
    n_believes = sum(r["believes_converged"] == "True" for r in rows)
    assert "<h2>What the robot believes</h2>" in page
    assert f"False confidence: in {n_false} of 4 runs" in page
    assert f"{n_false} of the {n_believes} runs that believe they succeeded" in page
    assert page.index("What the robot believes") < page.index("Where the controller stops working")
    assert (out / "figures" / "belief.png").stat().st_size > 10_000
    assert np.isfinite([float(r["belief_final_gap"]) for r in rows]).all()
