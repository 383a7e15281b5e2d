"""validate and report end to end, on short scenarios with small studies."""

import json
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest

from spherebot_mj import report, scenario
from spherebot_mj.sim import closed_loop
from spherebot_mj.sim import ideal as ideal_mod
from spherebot_mj.validation import study

SMALL = study.Options(masses=(0.1,), timesteps=(0.002,), integrators=("rk4",))


@pytest.fixture(scope="module")
def validated(tmp_path_factory):
    out = tmp_path_factory.mktemp("val")
    scen = [scenario.load(n).replace(**{"simulation.duration": 8.0}) for n in ("paper-a", "paper-b")]
    study.execute(scen, out, SMALL, log=lambda _s: None)
    return out, report.build(out)


def test_report_references_only_existing_non_blank_images(validated):
    out, _ = validated
    page = (out / "report.html").read_text()
    srcs = [s.split('"')[0] for s in page.split('<img src="')[1:]]
    assert len(srcs) >= 16
    for src in srcs:
        img = mpimg.imread(out / src)
        assert img.shape[0] > 200 and img.shape[1] > 300
        assert img[..., :3].std() > 0.02, src  # not blank
    for section in ("Summary", "1. Do the laws", "2. Does the no-slip", "3. Is the controller",
                    "4. Are the numerics", "5. Is the contact model"):
        assert section in page


def test_metrics_json_has_the_documented_fields(validated):
    out, a = validated
    m = json.loads((out / "metrics.json").read_text())
    assert m["passed"] is a["passed"]
    keys = {(c["scenario"], c["model"], c["claim"]) for c in m["claims"]}
    assert len(keys) == 2 * 3 * 3
    for c in m["claims"]:
        assert {"scenario", "model", "claim", "holds", "value", "tolerance"} <= set(c)
        assert c["model"] in ("paper", "rolling", "mujoco")
        assert c["claim"] in ("position", "spin", "line_of_sight")
    for n in ("paper-a", "paper-b"):
        for model in ("paper", "rolling", "mujoco"):
            f = m["runs"][n][model]["final"]
            assert {"position_error", "los_tilt_deg", "spin_error"} <= set(f)
            assert len(f["angular_velocity"]) == 3
            assert (out / "runs" / n / "main" / f"{model}.npz").exists()
    assert m["mass_study"]["paper-a"] and m["numerics"]["paper-a"]["rows"]
    assert len(m["no_slip"]["paper-a"]["friction_bracket"]) == 2
    assert m["contact_checks"]["paper-a"][0]["relative_error"] < 1e-3


def test_report_rebuilds_without_simulating(validated, monkeypatch):
    out, a = validated
    page = (out / "report.html").read_text()

    def forbidden(*_a, **_k):
        raise AssertionError("report must not simulate")

    monkeypatch.setattr(closed_loop, "simulate", forbidden)
    monkeypatch.setattr(ideal_mod, "simulate", forbidden)
    (out / "report.html").unlink()
    b = report.build(out)
    assert (out / "report.html").read_text() == page
    a, b = dict(a), dict(b)
    a.pop("report_wall_time_s"), b.pop("report_wall_time_s")
    assert json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)


def test_required_line_of_sight_check_fails_the_paper_scenarios(validated):
    _, a = validated
    los = [c for c in a["claims"] if c["claim"] == "line_of_sight"]
    assert los and not any(c["holds"] for c in los)  # the paper's claim (c) does not hold
    assert not any(c["required"] for c in los)  # and is not required by default


def run_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "spherebot_mj.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)


def test_cli_exit_status_follows_the_required_checks(tmp_path):
    # Too short to converge: the required position check must fail (exit 1) ...
    (tmp_path / "short.toml").write_text('name = "short"\n[simulation]\nduration = 2.0\n')
    res = run_cli("validate", "short.toml", "--out", "v1", "--no-robustness", cwd=tmp_path)
    assert res.returncode == 1, res.stderr[-2000:]
    assert "FAILED" in res.stdout and (tmp_path / "v1" / "report.html").exists()
    m = json.loads((tmp_path / "v1" / "metrics.json").read_text())
    assert not m["passed"]
    # ... and requiring only no_warnings makes the same scenario pass (exit 0).
    res = run_cli("report", "v1", cwd=tmp_path)
    assert res.returncode == 1
    res = run_cli("validate", "short.toml", "--out", "v1", "--require", "no_warnings", "--no-videos",
                  "--no-robustness", cwd=tmp_path)  # the same runs, reused: only the verdicts differ
    assert res.returncode == 0, res.stdout[-2000:]
    assert res.stderr.count("reused") >= 20  # every run of the study


def test_cli_validate_user_errors(tmp_path):
    res = run_cli("validate", "paper-q", cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr and res.stderr.count("\n") == 1
    res = run_cli("validate", "--require", "speed", cwd=tmp_path)
    assert res.returncode == 2 and "valid checks" in res.stderr
    res = run_cli("report", str(tmp_path), cwd=tmp_path)
    assert res.returncode == 2 and "not the output folder" in res.stderr


def test_scenario_key_chooses_the_required_checks(tmp_path):
    text = ('name = "strict"\n[simulation]\nduration = 2.0\n'
            '[checks]\nrequired = ["no_warnings"]\n')
    (tmp_path / "strict.toml").write_text(text)
    out = tmp_path / "v"
    s = scenario.load(tmp_path / "strict.toml")
    study.execute([s], out, SMALL, log=lambda _s: None)
    a = report.build(out)
    assert a["passed"]  # only no_warnings is required, and the runs are clean
    assert not any(c["holds"] for c in a["claims"] if c["claim"] == "position" and c["model"] == "mujoco")
    assert np.isfinite([c["value"] for c in a["claims"]]).all()


def test_report_embeds_videos_rendered_from_stored_runs(validated, monkeypatch):
    from spherebot_mj.video import encode as video

    out, _ = validated
    monkeypatch.setattr(closed_loop, "simulate", lambda *a, **k: (_ for _ in ()).throw(AssertionError))
    opts = video.VideoOptions(width=96, height=64, fps=4, speed=4.0)
    paths = video.report_videos(out, ["paper-a", "paper-b"], opts, log=lambda _s: None)
    assert [p.name for p in paths] == ["paper-a.mp4", "paper-b.mp4"]
    report.build(out)
    page = (out / "report.html").read_text()
    assert page.count("<video") == 2
    for n in ("paper-a", "paper-b"):
        assert f'src="videos/{n}.mp4"' in page and f'poster="videos/{n}.png"' in page
        assert (out / "videos" / f"{n}.png").exists()


def test_an_interrupted_validate_resumes_to_the_same_metrics_recomputing_only_what_is_missing(tmp_path):
    s = scenario.load("paper-a").replace(**{"simulation.duration": 3.0})
    full, cut = tmp_path / "full", tmp_path / "cut"
    study.execute([s], full, SMALL, log=lambda _s: None)
    ref = report.build(full)

    class Interrupt(KeyboardInterrupt):
        pass

    lines = []

    def stop_after_five(line):
        lines.append(line)
        if len(lines) == 5:
            raise Interrupt  # as Ctrl-C would, between two runs

    with pytest.raises(Interrupt):
        study.execute([s], cut, SMALL, log=stop_after_five)
    assert json.loads((cut / "manifest.json").read_text())["complete"] is False
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "report", str(cut)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "interrupted" in res.stderr and "run the same validate" in res.stderr
    again = []
    study.execute([s], cut, SMALL, log=again.append)
    reused = [x for x in again if "reused" in x]
    assert len(reused) == 5 and not any("reused" in x for x in again[5:])
    got = report.build(cut)
    assert _untimed(got) == _untimed(ref)


def _untimed(x):
    """``x`` without its timings (keys holding 'wall_time'), at any depth."""
    if isinstance(x, dict):
        return {k: _untimed(v) for k, v in x.items() if "wall_time" not in k}
    if isinstance(x, list):
        return [_untimed(v) for v in x]
    return x


def test_runs_of_other_code_are_not_reused(tmp_path, monkeypatch):
    """The package's own source is in every digest: an edited clone recomputes (it used to be
    identified by __version__ alone), and so does an edited law file."""
    from spherebot_mj import _version
    from spherebot_mj.sim import trajectory

    law = tmp_path / "law.py"
    law.write_text("def f(x, y, R, w, k=1.0):\n    return -k * w[0], -k * w[1], -k * w[2]\n")
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.5, "controller.law": f"{law}:f"})
    tiny = study.Options(masses=(), timesteps=(), integrators=())
    study.execute([s], tmp_path / "out", tiny, log=lambda _s: None)
    again = []
    study.execute([s], tmp_path / "out", tiny, log=again.append)
    assert sum("reused" in x for x in again) == 5  # nothing changed: everything reused
    real = trajectory.versions

    def edited():
        return {**real(), "spherebot_mj_source": "0" * 16}

    monkeypatch.setattr(trajectory, "versions", edited)
    monkeypatch.setattr(study, "versions", edited)
    third = []
    study.execute([s], tmp_path / "out", tiny, log=third.append)
    assert not any("reused" in x for x in third)  # other code: recomputed
    monkeypatch.undo()
    law.write_text("def f(x, y, R, w, k=2.0):\n    return -k * w[0], -k * w[1], -k * w[2]\n")
    t = scenario.load("paper-a").replace(**{"simulation.duration": 0.5, "controller.law": f"{law}:f"})
    fourth = []
    study.execute([t], tmp_path / "out", tiny, log=fourth.append)
    assert not any("reused" in x for x in fourth)  # an edited law: recomputed
    assert _version.source_digest() == real()["spherebot_mj_source"]


def test_the_source_digest_changes_with_any_file_of_the_package(tmp_path):
    import shutil

    from spherebot_mj import _version

    root = __import__("pathlib").Path(_version.__file__).resolve().parent
    copy = tmp_path / "spherebot_mj"
    shutil.copytree(root, copy, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(root.parent / "models", tmp_path / "models")
    before = _version.digest_of(copy)
    assert before == _version.digest_of(root)  # the same files, wherever they are
    (copy / "checks" / "claims.py").write_text((copy / "checks" / "claims.py").read_text() + "\n# edited\n")
    assert _version.digest_of(copy) != before
    (tmp_path / "models" / "scene.xml").write_text("<mujoco/>")
    assert _version.digest_of(copy) not in (before,)


def test_a_failing_law_is_in_the_report_with_its_partial_runs(tmp_path):
    """validate used to crash building the report (None formatted), and report DIR too."""
    law = tmp_path / "late.py"
    law.write_text("def f(x, y, R, w):\n    if x > 4.1:\n        raise ValueError('x above 4.1')\n"
                   "    return 0.5 * R[3], 0.5 * R[4], 0.5 * R[5]\n")
    (tmp_path / "s.toml").write_text('name = "late"\n[controller]\nlaw = "late.py:f"\n'
                                     '[simulation]\nduration = 2.0\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "spherebot_mj.cli"]
    res = subprocess.run([*cmd, "validate", str(tmp_path / "s.toml"), "--out", str(out), "--no-videos",
                          "--no-robustness"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 1, res.stderr[-2000:]
    assert "Traceback" not in res.stderr and "FAILED: a required check does not hold" in res.stdout
    page = (out / "report.html").read_text()
    assert "Runs that stopped" in page and "raised ValueError: x above 4.1 at t = " in page
    assert (out / "figures" / "late-attitude.png").exists()  # the partial runs, drawn
    assert "is not met</b>: every run stopped before its end" in page
    res = subprocess.run([*cmd, "report", str(out)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    law.unlink()  # the stored runs keep the law's source: the report still rebuilds
    res = subprocess.run([*cmd, "report", str(out)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 1 and "Traceback" not in res.stderr, res.stderr


def test_runs_in_parallel_give_the_serial_runs_bit_for_bit(tmp_path):
    """validate's runs in worker processes: the stored runs and the analysis are the serial
    ones exactly (timings aside), the manifest in plan order either way."""
    from spherebot_mj.validation import analysis

    scen = [scenario.load(n).replace(**{"simulation.duration": 2.0})
            for n in ("paper-a", "wheels-los-b")]
    tiny = study.Options(masses=(), timesteps=(0.002,), integrators=("rk4",))
    a = study.execute(scen, tmp_path / "serial", tiny, log=lambda _s: None, jobs=1)
    b = study.execute(scen, tmp_path / "parallel", tiny, log=lambda _s: None, jobs=2)
    assert [r["key"] for r in a["runs"]] == [r["key"] for r in b["runs"]]
    for r in a["runs"]:
        with np.load(tmp_path / "serial" / r["file"]) as x, np.load(tmp_path / "parallel" / r["file"]) as y:
            assert all(np.array_equal(x[k], y[k]) for k in x.files if k != "metadata_json"), r["key"]
    serial, parallel = (analysis.analyze(tmp_path / x) for x in ("serial", "parallel"))
    assert _untimed(serial) == _untimed(parallel)


def test_a_slope_is_reported_against_its_closed_forms(tmp_path):
    """slope-paper-a: the claims measured, not required (validate passes), the paper's law
    ending m g sin(alpha) / kp downhill (0.684 m; measured 0.694 m: within 3 %) in the models
    that know the slope, the paper's model at home, and the report's slope section."""
    from spherebot_mj.validation import analysis

    s = scenario.load("slope-paper-a")
    tiny = study.Options(masses=(), timesteps=(), integrators=())
    study.execute([s], tmp_path, tiny, log=lambda _s: None, jobs=1)
    a = report.build(tmp_path)
    assert a["passed"] and not any(c["required"] for c in a["claims"])
    assert not [c for c in a["claims"] if c["model"] == "mujoco" and c["claim"] == "position"][0]["holds"]
    sl = a["slope"]["slope-paper-a"]
    assert sl["paper_offset_predicted"] == pytest.approx(4.0 * 9.81 * np.sin(np.radians(5.0)) / 5.0)
    for m in ("rolling", "mujoco"):
        assert sl["models"][m]["downhill"] == pytest.approx(sl["paper_offset_predicted"], rel=0.03)
        assert sl["models"][m]["spin_error"] >= sl["least_spin_error_at_rest"] * (1 - 1e-3)
    assert abs(sl["models"]["paper"]["downhill"]) < 1e-6 and not sl["models"]["paper"]["knows_the_slope"]
    page = (tmp_path / "report.html").read_text()
    assert "On a slope: what do the claims become?" in page and "(knows no slope)" in page
    assert analysis.analyze(tmp_path)["slope"] == json.loads((tmp_path / "metrics.json").read_text())["slope"]


def _field(path, ridge_x):
    """A 12 x 12 m field of 0.5 m cells, flat but for a ridge along y at x = ``ridge_x`` (m)."""
    x = np.linspace(-6, 6, 25)
    X, _ = np.meshgrid(x, x)
    np.save(path, np.exp(-((X - ridge_x) / 0.6) ** 2))


def test_an_edited_heightfield_is_recomputed(tmp_path):
    """The bytes of the height field are in every run's digest: a field copied over the file makes
    every run again (it used to reuse field A's runs, and validate PASSED on A's results)."""
    field = tmp_path / "field.npy"
    _field(field, -3.0)  # behind the start (4, 3), away from the target
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.5, "ground.heightfield": str(field),
                                             "ground.heightfield_size": [6, 6, 0.05]})
    tiny = study.Options(masses=(), timesteps=(), integrators=())
    study.execute([s], tmp_path / "out", tiny, log=lambda _s: None, jobs=1)
    again = []
    study.execute([s], tmp_path / "out", tiny, log=again.append, jobs=1)
    assert sum("reused" in x for x in again) == 5  # the same file: reused
    _field(field, -2.5)  # field B over field A, the scenario's text unchanged
    third = []
    study.execute([s], tmp_path / "out", tiny, log=third.append, jobs=1)
    assert not any("reused" in x for x in third)


def test_a_wall_climbed_in_mujoco_is_reported_as_an_artefact(tmp_path):
    """20 N m into a wall taller than the radius: the report and validate's summary call MuJoCo's
    run a contact artefact with its reasons, and it does not count as a result (validate fails)."""
    from spherebot_mj.cli.validate import _verdict_table
    from tests import laws

    s = scenario.load("paper-a").replace(**{
        "controller.law": laws.spec("push"), "initial.position": [1.4, 0.0], "simulation.duration": 2.0,
        "ground.obstacles": [[2.7, 0.0, 0.2, 4.0, 0.5, 0.0]]})
    tiny = study.Options(masses=(), timesteps=(), integrators=())
    study.execute([s], tmp_path, tiny, log=lambda _s: None, jobs=1)
    a = report.build(tmp_path)
    check = next(c for c in a["checks"] if c["check"] == "contact_physical")
    assert not check["holds"] and check["required"] and not a["passed"]
    assert "contact artefact" in check["detail"] and "into what it met" in check["detail"]
    assert "ARTEFACT" in _verdict_table(a)
    page = (tmp_path / "report.html").read_text()
    assert "contact artefact, not a result" in page
    assert "(an artefact)" not in page  # it hopped, but did not cross the wall


def test_two_validates_into_one_folder_cannot_mix(tmp_path):
    """A second validate into a folder that a first one is writing stops at once, in one line
    naming the first (exit 2), and the first's results are its own: its paper model's final
    error is that of the paper model run alone on its scenario (they once were the second's)."""
    import time

    from spherebot_mj.sim import ideal

    for name, kp in (("a", 5.0), ("b", 1.0)):  # the same scenario name, other gains
        (tmp_path / f"{name}.toml").write_text(f'name = "same"\n[controller]\nkp = {kp}\n'
                                               '[simulation]\nduration = 0.5\n')
    cmd = [sys.executable, "-m", "spherebot_mj.cli", "validate", "--out", "v", "--no-videos",
           "--no-robustness", "--jobs", "1"]
    first = subprocess.Popen([*cmd, "a.toml"], cwd=tmp_path, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (tmp_path / "v" / "manifest.json").exists():  # the first is writing its runs
        assert first.poll() is None and time.monotonic() < deadline, "the first never wrote a run"
        time.sleep(0.1)
    second = run_cli(*cmd[3:], "b.toml", cwd=tmp_path)
    assert second.returncode == 2 and "Traceback" not in second.stderr, second.stderr[-2000:]
    assert second.stderr.count("\n") == 1 and f"validate (pid {first.pid} on " in second.stderr
    assert "is writing there now" in second.stderr
    assert first.poll() is None, "the first validate ended before the second was refused: make it longer"
    _, err = first.communicate(timeout=600)
    assert first.returncode == 1, err[-2000:]  # 0.5 s: too short to converge
    m = json.loads((tmp_path / "v" / "metrics.json").read_text())
    alone = ideal.simulate(scenario.load(tmp_path / "a.toml"), "paper")
    assert m["runs"]["same"]["paper"]["final"]["position_error"] == pytest.approx(
        float(np.hypot(*alone.position[-1, :2])), rel=1e-9)


def test_a_plain_script_without_the_main_guard_validates(tmp_path):
    """Worker processes re-run the main script: one that calls validate at its top level, as a
    first script does, used to crash (freeze_support, BrokenProcessPool); it runs in its own
    process instead, and says so in one line."""
    (tmp_path / "first.py").write_text(
        "import spherebot_mj as sb\n"
        "s = sb.load_scenario('paper-a', simulation__duration=0.5)\n"
        "r = sb.validate([s], jobs=2)\n"
        "print('passed', r.passed, len(r.verdicts))\n")
    res = subprocess.run([sys.executable, "first.py"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr[-3000:]
    assert res.stdout.startswith("passed False")  # 0.5 s is too short to converge
    note = ('note: first.py:3 calls validate outside `if __name__ == "__main__":`, so its runs are made '
            "one after another in this process (worker processes re-run the script); put the call under "
            "that guard to run 2 at a time")
    assert res.stderr.strip() == (note if _cpus() > 1 else "")  # one CPU: one at a time anyway


def test_jobs_beyond_the_runs_or_the_cpus_start_no_more_processes(tmp_path, monkeypatch):
    """--jobs 1000 on 2 cores used to start 25 processes (3.4 GB, slower than --jobs 2)."""
    asked = []
    monkeypatch.setattr(study, "_pool", lambda n: asked.append(n))  # None: the runs go serially
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.2})
    m = study.execute([s], tmp_path, study.Options(masses=(), timesteps=(), integrators=()),
                      log=lambda _s: None, jobs=1000)
    assert len(m["runs"]) == 5  # 3 models and the friction bracket
    assert asked == [min(5, _cpus())] == [m["jobs"]]


def _cpus():
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def test_an_edited_estimator_file_changes_the_runs_digest_and_the_sweeps(tmp_path):
    """A user's estimator is code the run depends on, as a law is: editing its file changes the
    digest validate keys a stored run on (so the run is recomputed, not reused) and a sweep's."""
    import pathlib

    from spherebot_mj.sweeps import spec as sweep_spec

    src = pathlib.Path(__file__).resolve().parents[1] / "laws.py"
    mine = tmp_path / "est.py"
    mine.write_text(src.read_text())
    s = scenario.load("imu-los-a").replace(**{"sensing.estimator": f"{mine}:dead_reckoning"})
    run = study.Run(key="imu-los-a/main/mujoco", group="main", scenario=s, model="mujoco")
    data = {"name": "e", "base": "imu-los-a", "set": {"sensing.estimator": f"{mine}:dead_reckoning",
                                                      "simulation.duration": 0.1},
            "grid": {"controller.sigma": [0.4, 0.5]}}
    before, sweep_before = study._digest(run), sweep_spec.from_dict(data, source="t").digest()
    mine.write_text(src.read_text() + "\n# edited\n")
    assert study._digest(run) != before
    assert sweep_spec.from_dict(data, source="t").digest() != sweep_before
