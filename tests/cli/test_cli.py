"""The command line, as a user runs it: outputs, exit status, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

SHORT = """
name = "short"
[initial]
position = [1.0, -0.5]
angular_velocity = [0.2, 0.0, 0.1]
[simulation]
duration = 2.0
"""


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "spherebot_mj.cli", *args],
        capture_output=True, text=True, cwd=cwd, timeout=300,
    )


@pytest.fixture
def short(tmp_path):
    p = tmp_path / "short.toml"
    p.write_text(SHORT)
    return p


@pytest.mark.parametrize("model", ["paper", "rolling", "mujoco"])
def test_simulate_writes_metrics_and_trajectory(tmp_path, short, model):
    out = tmp_path / model
    res = run("simulate", str(short), "--model", model, "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "final position error" in res.stdout
    m = json.loads((out / "metrics.json").read_text())
    f = m["final"]
    for key in ("position_error", "los_tilt_deg", "spin_error"):
        assert isinstance(f[key], float)
    assert len(f["angular_velocity"]) == 3
    with np.load(out / "trajectory.npz", allow_pickle=False) as z:
        t = z["t"]
        assert np.all(np.diff(t) <= 0.01 + 1e-12) and t[-1] == 2.0  # 100 Hz or faster
        n = len(t)
        assert z["position"].shape in ((n, 2), (n, 3))
        assert z["rotation"].shape == (n, 3, 3)
        assert z["angular_velocity"].shape == (n, 3) and z["torque"].shape == (n, 3)
        np.testing.assert_allclose(z["position"][0, :2], [1.0, -0.5], atol=1e-12)
        assert np.array_equal(z["angular_velocity"][-1], f["angular_velocity"])
    assert (out / "scenario.toml").exists()


def test_model_command_writes_compilable_xml(tmp_path):
    import mujoco

    out = tmp_path / "m.xml"
    res = run("model", "paper-b", "--out", str(out))
    assert res.returncode == 0, res.stderr
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.body("spherebot").mass[0] == 4.0


def test_scenario_command_prints_a_loadable_template(tmp_path):
    res = run("scenario", "paper-a")
    assert res.returncode == 0 and "[robot]" in res.stdout
    p = tmp_path / "t.toml"
    p.write_text(res.stdout)
    assert run("simulate", str(p), "--model", "paper", "--out", str(tmp_path / "o")).returncode == 0


@pytest.mark.parametrize(
    "text, words",
    [
        ("[robot]\nradious = 0.4\n", "did you mean 'radius'"),
        ("[robot]\nradius = -1.0\n", "robot.radius = -1.0: must be > 0"),
        ("[robot]\ninertia = [0.1, 0.1, 1.0]\n", "triangle inequality"),
        ("[initial]\nrotation = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]\n", "not a rotation matrix"),
        ("[simulation]\ntimestep = \"fast\"\n", "simulation.timestep = 'fast'"),
        ("not toml at all [", "not valid TOML"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, text, words):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    res = run("simulate", str(p), "--out", str(tmp_path / "o"))
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and words in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args", [["simulate", "paper-z"], ["simulate", "paper-a", "--model", "x"],
                                  ["simulat", "paper-a"], ["simulate"]])
def test_bad_command_lines_exit_2(args):
    res = run(*args)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


def test_warnings_are_one_line_and_do_not_stop_the_run(tmp_path):
    p = tmp_path / "w.toml"
    p.write_text("[robot]\nmass = 0.5\n[simulation]\nduration = 0.5\n")
    res = run("simulate", str(p), "--model", "paper", "--out", str(tmp_path / "o"))
    assert res.returncode == 0
    assert res.stderr.startswith("warning:") and "below 3.75 kg" in res.stderr
    assert "Traceback" not in res.stderr


def test_divergence_exits_1_and_keeps_the_partial_run(tmp_path):
    p = tmp_path / "d.toml"
    p.write_text("[controller]\nkv = 50.0\n[simulation]\ntimestep = 0.05\nsample_rate = 20.0\n")
    out = tmp_path / "o"
    res = run("simulate", str(p), "--out", str(out))  # a damping gain too stiff for 50 ms
    assert res.returncode == 1
    assert res.stderr.count("\n") == 1 and "diverged at t =" in res.stderr
    assert "Traceback" not in res.stderr and "WARNING" not in res.stderr
    with np.load(out / "trajectory.partial.npz", allow_pickle=False) as z:
        assert len(z["t"]) > 1


def test_a_rerun_into_the_same_folder_never_leaves_another_runs_results(tmp_path, short):
    """A run that fails where an earlier one finished removes that run's metrics and trajectory
    (they would sit beside the new scenario.toml as if they were its results); a run that
    finishes where an earlier one failed removes its partial trajectory. The paper model:
    a divergence at a 50 ms step with a stiff damping gain, as above."""
    out = tmp_path / "o"
    assert run("simulate", str(short), "--model", "paper", "--out", str(out)).returncode == 0
    assert (out / "metrics.json").exists()
    bad = tmp_path / "d.toml"
    bad.write_text("[controller]\nkv = 50.0\n[simulation]\ntimestep = 0.05\nsample_rate = 20.0\n")
    assert run("simulate", str(bad), "--out", str(out)).returncode == 1
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "scenario.toml", "trajectory.partial.json", "trajectory.partial.npz"]
    assert "kv = 50.0" in (out / "scenario.toml").read_text()
    assert run("simulate", str(short), "--model", "paper", "--out", str(out)).returncode == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "metrics.json", "scenario.toml", "trajectory.json", "trajectory.npz"]


def test_a_folder_another_simulate_is_writing_is_refused_in_one_line(tmp_path, short):
    from spherebot_mj.paths import locked

    out = tmp_path / "o"
    out.mkdir()
    with locked(out, what="simulate short --model mujoco"):  # as the other process holds it
        res = run("simulate", str(short), "--model", "paper", "--out", str(out))
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert "simulate short --model mujoco (pid" in res.stderr and "is writing there now" in res.stderr
    assert not (out / "metrics.json").exists()


def test_simulate_says_before_running_that_no_law_can_reach_an_infeasible_start(tmp_path):
    """The paper's 45 degree start with a body spin of 2 rad/s, through the default wheels: the
    sentence comes first, the run goes on (exit 0), and metrics.json holds the prediction."""
    p = tmp_path / "spun.toml"
    p.write_text('[controller]\nlaw = "los-momentum"\n[actuators]\nkind = "wheels"\n'
                 "[initial]\nposition = [4.0, 3.0]\nrotation = [[1, 0, 0], [0, 0.7071067811865476, "
                 "-0.7071067811865476], [0, 0.7071067811865476, 0.7071067811865476]]\n"
                 "angular_velocity = [0, 0, 2]\n[simulation]\nduration = 1.0\n"
                 '[checks]\nrequired = ["position", "spin", "line_of_sight"]\n')
    res = run("simulate", str(p), "--model", "rolling", "--out", str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr
    first = res.stdout.splitlines()[0]
    assert "no law can meet the claims from this start with these wheels: it needs 1.61 N m, " \
           "the wheels give 0.5" in first
    f = json.loads((tmp_path / "out" / "metrics.json").read_text())["feasibility"]
    assert f["feasible"] is False and f["torque_needed"] == pytest.approx(1.612, abs=1e-3)


def test_a_run_that_fails_at_once_keeps_its_one_sample_in_words(tmp_path):
    (tmp_path / "now.py").write_text("def f(x, y, R, w):\n    raise ValueError('no')\n")
    (tmp_path / "now.toml").write_text('[controller]\nlaw = "now.py:f"\n')
    res = run("simulate", "now.toml", "--model", "rolling", "--out", "o", cwd=tmp_path)
    assert res.returncode == 1 and res.stderr.count("\n") == 1, res.stderr
    assert "(the 1 sample before it: " in res.stderr  # it said "the 1 samples"


def test_help_lists_the_registries_not_a_stale_copy():
    """The help of sweep, validate and the scenario's law key name what the registries hold (a
    built-in sweep or law added later is listed without editing the help)."""
    import contextlib
    import io

    from spherebot_mj.cli.main import build_parser
    from spherebot_mj.control import registry
    from spherebot_mj.scenario import REQUIRED_CHOICES
    from spherebot_mj.scenario.sections import Controller
    from spherebot_mj.sweeps.spec import BUILTIN

    def helptext(*args):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
            build_parser().parse_args([*args, "--help"])
        return " ".join(buf.getvalue().split()).replace("- ", "-")  # undo argparse's line breaks

    sweep = helptext("sweep")
    assert len(BUILTIN) >= 5 and all(name in sweep for name in BUILTIN)
    validate = helptext("validate")
    assert ", ".join(REQUIRED_CHOICES) in validate
    import dataclasses

    law = next(f for f in dataclasses.fields(Controller) if f.name == "law").metadata
    assert all(name in str(law) for name in registry.names())
