"""Inputs a user can type that once crashed: each is a one-line error with exit 2 (or works),
fast, before any simulation; and names from a shared file never write outside the folder."""

import subprocess
import sys
import time

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj import sweeps as sweep
from spherebot_mj.errors import ScenarioError
from spherebot_mj.sim import closed_loop, engine

from . import laws


def cli(*args, cwd=None, timeout=120):
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", *args], capture_output=True,
                         text=True, timeout=timeout, cwd=cwd)
    return res, time.perf_counter() - t0


def one_line_exit_2(res, *words):
    assert res.returncode == 2, (res.returncode, res.stderr)
    assert "Traceback" not in res.stderr and res.stderr.strip().count("\n") == 0, res.stderr
    for w in words:
        assert w in res.stderr, res.stderr


def test_a_run_too_long_to_record_is_refused_naming_samples_memory_and_keys(tmp_path):
    f = tmp_path / "long.toml"
    f.write_text("[simulation]\nduration = 1e9\n")
    res, wall = cli("simulate", str(f), "--out", str(tmp_path / "o"))
    one_line_exit_2(res, "1e+11 samples", "GiB", "simulation.duration", "simulation.sample_rate")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", [
    ["simulate", "paper-a", "--out", "/proc/nope/x"],
    ["validate", "paper-a", "--no-videos", "--out", "/proc/nope/x"],
    ["sweep", "robustness", "--out", "/proc/nope/x"],
    ["render", "paper-a", "--out", "/proc/nope/x/a.mp4"],
    ["model", "paper-a", "--out", "/proc/nope/x/m.xml"],
])
def test_an_output_that_cannot_be_written_is_refused_before_simulating(command):
    res, wall = cli(*command)
    one_line_exit_2(res, "/proc/nope/x", "cannot be written" if command[0] in ("render", "model")
                    else "cannot write there")
    assert wall < 30  # no simulation ran (each would take seconds)


def test_negative_threads_and_a_bad_video_name_are_refused(tmp_path):
    one_line_exit_2(cli("sweep", "robustness", "--threads", "-3", "--out", str(tmp_path / "s"))[0],
                    "threads = -3 (--threads)")
    one_line_exit_2(cli("render", "paper-a", "--out", str(tmp_path / "a.avi"))[0], ".mp4 or .gif")


@pytest.mark.parametrize("name", ["../../x", "a/b", ".hidden", "with space", "", "é"])
def test_names_that_would_become_unsafe_paths_are_refused(name):
    with pytest.raises(ScenarioError, match="names become file names|non-empty"):
        scenario.from_dict({"name": name})
    with pytest.raises(ScenarioError, match="names become file names|non-empty"):
        sweep.spec.from_dict({"name": name, "base": "paper-a"}, source="spec")


def test_a_file_name_becomes_a_safe_scenario_name(tmp_path):
    f = tmp_path / "my run (v2).toml"
    f.write_text("")
    assert scenario.load(f).name == "my-run--v2-"


def test_a_shared_spec_named_to_escape_cannot_write_outside_its_folder(tmp_path):
    spec = tmp_path / "escape.toml"
    spec.write_text('name = "../../escape"\nbase = "paper-a"\n[set]\n"simulation.duration" = 0.5\n')
    res, _ = cli("sweep", str(spec), "--out", str(tmp_path / "a" / "b" / "out"))
    one_line_exit_2(res, "names become file names")
    assert not list(tmp_path.rglob("escape-*"))


def test_text_and_vector_keys_sweep_and_are_reported(tmp_path):
    spec = tmp_path / "kinds.toml"
    spec.write_text('name = "kinds"\nbase = "paper-a"\nkeep_worst = 0\n[set]\n"simulation.duration" = 1.0\n'
                    '[grid]\n"simulation.integrator" = ["euler", "implicitfast"]\n'
                    '"initial.position" = [[1, 0], [0, 2]]\n'
                    '[random]\nn = 1\n'
                    '"contact.cone" = { dist = "choice", values = ["elliptic", "pyramidal"] }\n')
    res, _ = cli("sweep", str(spec), "--out", str(tmp_path / "out"), timeout=300)
    assert res.returncode == 0, res.stderr
    page = (tmp_path / "out" / "report.html").read_text()
    assert "simulation.integrator = implicitfast, initial.position = [0, 2]" in page
    table = (tmp_path / "out" / "results.csv").read_text()
    assert "implicitfast" in table and "initial.position[1]" in table


def test_one_physics_step_per_sample_works_in_sweeps_as_in_simulate():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.3, "simulation.sample_rate": 1000.0,
                                            "simulation.integrator": "implicitfast"})
    res = engine.simulate_batch([s], record=True)
    assert np.array_equal(res.qpos[0], closed_loop.simulate(s).extras["qpos"])


def test_a_law_returning_nan_fails_the_run_in_the_same_words_on_both_paths():
    """A law that returns NaN mid-run: the engine once reported the run clean, and then both
    paths blamed MuJoCo's physics ("try a smaller timestep"); it is the law's failure."""
    from spherebot_mj.errors import LawError

    s = scenario.load("paper-a").replace(**{"controller.law": laws.spec("nan_after"),
                                            "simulation.duration": 4.0,
                                            "simulation.integrator": "implicitfast"})
    with pytest.raises(LawError, match="returned .nan, 0.0, 0.0., not three finite torques") as info:
        closed_loop.simulate(s)
    healthy = s.replace(**{"initial.position": [-4.0, 3.0]})  # rolls away from x_max: never NaN
    res = engine.simulate_batch([s, healthy])
    assert res.law_failed == [True, False] and res.diverged[1] is None
    assert str(info.value).split(": ", 1)[1] == res.diverged[0]  # the same words, the same time


def test_a_sweep_can_switch_the_law_and_times_follows_a_key_drawn_after_it():
    spec = sweep.spec.from_dict({
        "name": "laws", "base": "paper-a", "set": {"simulation.duration": 0.5},
        "grid": {"controller.law": ["paper", "los"]},
        "random": {"n": 2, "controller.mass": {"dist": "uniform", "low": 0.9, "high": 1.1,
                                               "times": "robot.mass"},
                   "robot.mass": {"dist": "uniform", "low": 1.0, "high": 2.0}},
    }, source="test")
    for i in range(spec.n_runs):
        s = spec.scenario(i)
        assert s.controller.law == ("paper" if i < 2 else "los")
        assert 0.9 <= s.controller.mass / s.robot.mass <= 1.1  # relative to this run's drawn mass


def test_a_bad_draw_anywhere_is_refused_at_load_not_midway():
    with pytest.raises(ScenarioError, match="run .* is not a valid scenario.*robot.mass"):
        sweep.spec.from_dict({"name": "neg", "base": "paper-a", "set": {"simulation.duration": 0.5},
                              "random": {"n": 300,
                                         "robot.mass": {"dist": "normal", "mean": 4.0, "std": 1.5}}},
                             source="test")


def test_a_law_parameter_may_not_take_a_controller_keys_name(tmp_path):
    f = tmp_path / "law.py"
    f.write_text("def f(x, y, R, w, rate=0.5):\n    return 0.0, 0.0, 0.0\n")
    with pytest.raises(ScenarioError, match="parameter rate is also a \\[controller\\] key"):
        scenario.load("paper-a").replace(**{"controller.law": f"{f}:f"})


def test_a_law_that_raises_for_one_robot_of_a_batch_fails_that_robot_only(tmp_path):
    f = tmp_path / "law.py"
    f.write_text("def f(x, y, R, w, k=1.0):\n    if x < 0:\n        raise ZeroDivisionError('left half')\n"
                 "    return -k * w[0], -k * w[1], -k * w[2]\n")
    base = scenario.load("paper-a").replace(**{"controller.law": f"{f}:f", "simulation.duration": 0.5,
                                               "controller.rate": 100.0})  # the numpy path
    res = engine.simulate_batch([base, base.replace(**{"initial.position": [-1.0, 0.0]})])
    assert res.diverged[0] is None
    assert "raised ZeroDivisionError: left half" in res.diverged[1]


def test_a_run_that_slips_past_the_load_check_becomes_a_row_that_says_so():
    """Past FULL_CHECK runs not every run is built at load; one that is invalid must not stop
    the sweep (every resumption would stop at the same chunk)."""
    import dataclasses

    from spherebot_mj.sweeps.runner import run_chunk

    ok = sweep.spec.from_dict({"name": "rows", "base": "paper-a", "set": {"simulation.duration": 0.3}},
                              source="test")
    bad = dataclasses.replace(ok, grid={"robot.mass": [4.0, -1.0]})  # as if never checked
    rows = run_chunk(dataclasses.asdict(bad), 0, 2)
    assert rows[0]["diverged"] is False and rows[0]["final_position_error"] is not None
    assert rows[1]["diverged"] is True and "not a valid scenario" in rows[1]["diverged_reason"]
    assert rows[1]["robot.mass"] == -1.0 and rows[1]["converged"] is False


def test_side_by_side_without_a_ghost_is_refused(tmp_path):
    res, _ = cli("render", "paper-a", "--side-by-side", "--ghost", "none", "--out", str(tmp_path / "a.mp4"))
    one_line_exit_2(res, "--side-by-side", "--ghost")


def test_a_gif_rate_it_cannot_show_is_said(tmp_path):
    from spherebot_mj.errors import SpherebotWarning
    from spherebot_mj.sim import ideal
    from spherebot_mj.video import encode, render

    tr = ideal.simulate(scenario.load("paper-a").replace(**{"simulation.duration": 0.5}), "paper")
    opts = render.VideoOptions(width=64, height=48, fps=30.0, speed=2.0)
    with pytest.warns(SpherebotWarning, match="30 frames/s plays at 33.3"):
        encode.write_video(tr, tmp_path / "a.gif", opts)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", SpherebotWarning)  # 25 frames/s: whole hundredths, no word
        encode.write_video(tr, tmp_path / "b.gif", render.VideoOptions(width=64, height=48, fps=25.0))


def test_the_sweep_report_shows_the_spec_as_toml_that_loads_back():
    import dataclasses
    import tomllib

    s = sweep.load("los-robustness")
    text = sweep.spec.spec_toml(dataclasses.asdict(s))
    back = sweep.spec.from_dict(tomllib.loads(text), source="toml")
    assert back == s and 'times = "robot.mass"' in text


@pytest.mark.parametrize("doc", [{"robot": {"\n": None}}, {"controller": {"law": "a\nb"}}, {"name": "x\ny"}])
def test_a_key_or_value_holding_a_newline_still_gives_one_line(doc):
    """Found by the property test: an unknown key '\\n' made a two-line message."""
    with pytest.raises(ScenarioError) as info:
        scenario.from_dict(doc)
    assert "\n" not in str(info.value) and "\\n" in str(info.value)


def test_a_video_larger_than_the_stated_maximum_is_refused_before_simulating(tmp_path, monkeypatch,
                                                                             capsys):
    """--width 20000 simulated, then failed setting up GL ('framebuffer is not complete')."""
    from spherebot_mj.cli import render
    from spherebot_mj.cli.main import main

    res, _ = cli("render", "paper-a", "--width", "20000", "--out", str(tmp_path / "a.mp4"))
    one_line_exit_2(res, "width = 20000 (--width)", "above 8192 px")
    assert not (tmp_path / "a.mp4").exists()

    def no_simulation(*_args, **_kw):
        raise AssertionError("simulated before checking the size")

    monkeypatch.setattr(render, "run_model", no_simulation)
    assert main(["render", "paper-a", "--height", "8194", "--out", str(tmp_path / "b.mp4")]) == 2
    assert "height = 8194 (--height)" in capsys.readouterr().err
