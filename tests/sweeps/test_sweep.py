"""Sweeps: specs, resumable storage (killed and restarted for real), Dask, determinism."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from spherebot_mj import sweeps as sweep
from spherebot_mj.sweeps import runner
from spherebot_mj.sweeps.spec import SpecError

SPEC = """
name = "tiny"
base = "paper-a"
seed = 7
[set]
"simulation.duration" = 2.0
"simulation.integrator" = "implicitfast"
[grid]
"contact.friction" = [0.3, 1.0]
"robot.mass" = [4.0, 6.0]
[random]
n = 6
"initial.rotation" = { dist = "uniform_so3" }
"initial.position" = { dist = "uniform", low = [-3, -3], high = [3, 3] }
"controller.kp" = { dist = "loguniform", low = 2.0, high = 10.0 }
"""


def cli(*args, timeout=600, **kw):
    return subprocess.run([sys.executable, "-m", "spherebot_mj.cli", *args], capture_output=True,
                          text=True, timeout=timeout, **kw)


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: v for k, v in r.items() if not k.endswith("wall_time_s")} for r in rows]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    (d / "tiny.toml").write_text(SPEC)
    res = cli("sweep", str(d / "tiny.toml"), "--out", str(d / "out"), "--chunk-size", "4")
    assert res.returncode == 0, res.stderr[-3000:]
    return d, table(d / "out" / "results.csv")


def test_spec_expands_grid_times_draws_deterministically(tmp_path):
    (tmp_path / "s.toml").write_text(SPEC)
    spec = sweep.load(tmp_path / "s.toml")
    assert spec.n_runs == 2 * 2 * 6
    assert spec.parameters(5) == spec.parameters(5)
    R = np.array(spec.parameters(3)["initial.rotation"])
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    # grid points in order (0.3, 4), (0.3, 6), (1.0, 4), (1.0, 6); 6 draws each
    assert spec.scenario(7).contact.friction == 0.3 and spec.scenario(7).robot.mass == 6.0
    assert spec.scenario(13).contact.friction == 1.0 and spec.scenario(13).robot.mass == 4.0
    assert 2.0 <= spec.scenario(0).controller.kp <= 10.0


def test_uniform_so3_is_uniform():
    spec = sweep.SweepSpec(name="u", base=sweep.spec.sc.to_dict(sweep.spec.sc.load("paper-a")),
                           random={"initial.rotation": {"dist": "uniform_so3"}}, n_random=4000)
    z = np.array([spec.parameters(i)["initial.rotation"][2][2] for i in range(4000)])
    # For uniform rotations, R33 = cos(tilt) is uniform on [-1, 1]: mean 0, variance 1/3.
    assert abs(z.mean()) < 0.05 and abs(z.var() - 1 / 3) < 0.03


def test_table_has_the_documented_columns(reference):
    _, rows = reference
    assert len(rows) == 24 and [int(r["run"]) for r in rows] == list(range(24))
    for key in ("contact.friction", "robot.mass", "controller.kp", "final_position_error",
                "settling_time", "converged", "max_slip_speed", "max_friction_utilization",
                "diverged", "diverged_reason"):
        assert key in rows[0]


def test_killed_sweep_resumes_to_the_same_table(reference, tmp_path):
    _, ref = reference
    (tmp_path / "tiny.toml").write_text(SPEC)
    out = tmp_path / "out"
    # one run a chunk (24 chunks) on one thread; frozen (SIGSTOP) the moment two chunks are on
    # disk, then killed: the kill lands mid-sweep however fast the machine (a chunk takes tens
    # of ms at least), instead of racing a polling window
    proc = subprocess.Popen([sys.executable, "-m", "spherebot_mj.cli", "sweep", str(tmp_path / "tiny.toml"),
                             "--out", str(out), "--chunk-size", "1", "--threads", "1"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and len(list((out / "chunks").glob("chunk-*.json"))) < 2:
        time.sleep(0.005)
    proc.send_signal(signal.SIGSTOP)
    done = sorted((out / "chunks").glob("chunk-*.json"))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert 2 <= len(done) < 24, "the kill came too late to test resumption"
    done = sorted((out / "chunks").glob("chunk-*.json"))  # a chunk may have landed in between
    before = {p.name: p.stat().st_mtime_ns for p in done}
    assert not (out / "results.csv").exists()
    res = cli("sweep", str(tmp_path / "tiny.toml"), "--out", str(out))
    assert res.returncode == 0, res.stderr[-3000:]
    assert f"{24 - len(done)} of 24 chunks computed now" in res.stdout
    for p in done:  # finished chunks were not recomputed
        assert p.stat().st_mtime_ns == before[p.name]
    assert table(out / "results.csv") == ref


def test_truncated_chunk_is_recomputed(reference, tmp_path):
    d, ref = reference
    import shutil

    out = tmp_path / "out"
    shutil.copytree(d / "out", out)
    chunk = out / "chunks" / "chunk-000002.json"
    chunk.write_bytes(chunk.read_bytes()[:100])  # a partial write
    (out / "results.csv").unlink()
    res = cli("sweep", str(d / "tiny.toml"), "--out", str(out))
    assert res.returncode == 0 and "1 of 6 chunks computed now" in res.stdout
    assert table(out / "results.csv") == ref


def test_changed_spec_is_refused_unless_asked(reference, tmp_path):
    d, _ = reference
    import shutil

    out = tmp_path / "out"
    shutil.copytree(d / "out", out)
    (tmp_path / "other.toml").write_text(SPEC.replace("seed = 7", "seed = 8"))
    res = cli("sweep", str(tmp_path / "other.toml"), "--out", str(out))
    assert res.returncode == 2 and "another sweep spec" in res.stderr
    assert res.stderr.strip().count("\n") <= 1 and "Traceback" not in res.stderr
    res = cli("sweep", str(tmp_path / "other.toml"), "--out", str(out), "--overwrite")
    assert res.returncode == 0


def test_same_table_whatever_the_threads_and_chunking(reference, tmp_path):
    d, ref = reference
    res = cli("sweep", str(d / "tiny.toml"), "--out", str(tmp_path / "o"), "--threads", "1",
              "--chunk-size", "7")
    assert res.returncode == 0, res.stderr[-2000:]
    assert table(tmp_path / "o" / "results.csv") == ref


def test_worst_runs_are_kept_and_reproduce(reference):
    d, ref = reference
    out = d / "out"
    kept = sorted((out / "runs").glob("*.toml"))
    assert kept and (out / "report.html").exists()
    name = kept[0].stem
    run = int(name.rsplit("-", 1)[1])
    res = cli("simulate", str(kept[0]), "--out", str(d / "repro"))
    assert res.returncode == 0
    m = json.loads((d / "repro" / "metrics.json").read_text())
    row = next(r for r in ref if int(r["run"]) == run)
    assert m["final"]["position_error"] == float(row["final_position_error"])  # bit for bit
    page = (out / "report.html").read_text()
    assert "spherebot-mj simulate" in page and "Region of attraction" in page


@pytest.mark.parametrize("text, words", [
    ('base = "paper-a"\n[grid]\n"robot.mas" = [1.0]\n', "did you mean 'robot.mass'"),
    ('base = "paper-a"\n[grid]\n"robot.mass" = 3.0\n', "must be a non-empty list"),
    ('base = "paper-a"\n[random]\nn = 2\n"robot.mass" = { dist = "uniform", low = 1 }\n', "missing high"),
    ('base = "paper-a"\n[random]\n"robot.mass" = { dist = "uniform", low = 1, high = 2 }\n', "needs n"),
    ('base = "paper-a"\n[random]\nn = 3\n"robot.mass" = { dist = "gauss" }\n', "unknown dist"),
    ('base = "paper-a"\n[grid]\n"robot.mass" = [-1.0]\n', "robot.mass = -1.0: must be > 0"),
    ('bases = "paper-a"\n', "did you mean 'base'"),
    ('base = "paper-z"\n', "no built-in scenario"),
])
def test_spec_errors_are_one_line_exit_2(tmp_path, text, words):
    (tmp_path / "bad.toml").write_text(text)
    with pytest.raises(SpecError):
        sweep.load(tmp_path / "bad.toml")
    res = cli("sweep", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and words in res.stderr
    assert res.stderr.strip().count("\n") == 0 and "Traceback" not in res.stderr


def test_dask_cluster_gives_the_same_table_and_survives_a_killed_worker(reference, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    d, ref = reference
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        env = dict(os.environ)
        proc = subprocess.Popen([sys.executable, "-m", "spherebot_mj.cli", "sweep", str(d / "tiny.toml"),
                                 "--out", str(tmp_path / "o"), "--chunk-size", "1", "--threads", "1",
                                 "--scheduler", cluster.scheduler_address],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        deadline = time.time() + 300
        while time.time() < deadline and len(list((tmp_path / "o" / "chunks").glob("*.json"))) < 2:
            time.sleep(0.005)
        victim = next(iter(cluster.workers.values()))
        os.kill(victim.process.pid, signal.SIGKILL)  # a worker dies mid-sweep ...
        at_kill = len(list((tmp_path / "o" / "chunks").glob("*.json")))
        assert proc.poll() is None and at_kill < 24, "the worker died after the sweep: nothing tested"
        stdout, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 0, stderr[-3000:]

    rows = table(tmp_path / "o" / "results.csv")
    assert [int(r["run"]) for r in rows] == list(range(24))  # nothing lost, nothing twice
    assert rows == ref


def test_report_command_rebuilds_a_sweep_report(reference):
    d, _ = reference
    page = d / "out" / "report.html"
    page.unlink()
    res = cli("report", str(d / "out"))
    assert res.returncode == 0, res.stderr[-2000:]
    text = page.read_text()
    assert "Where the controller stops working" in text and "95 % interval" in text
    assert (d / "out" / "figures" / "heatmaps.png").exists()


def test_sweeps_over_solver_settings_and_torsional_friction_equal_single_runs():
    """Each robot settles in its own model: the resting height once came from whichever
    scenario of the process ran first when only the solver or friction kind differed."""
    from spherebot_mj.checks import metrics
    from spherebot_mj.sim import closed_loop
    from spherebot_mj.sim import model as mdl
    from spherebot_mj.sweeps.runner import run_chunk

    spec = sweep.spec.from_dict({
        "name": "solver", "base": "paper-a", "keep_worst": 0,
        "set": {"simulation.duration": 1.0, "simulation.integrator": "implicitfast", "contact.condim": 4,
                "contact.solref": [0.05, 1.0]},
        "grid": {"simulation.solver": ["newton", "cg"], "simulation.iterations": [100, 2],
                 "simulation.tolerance": [1e-8, 1e-2], "contact.torsional_friction": [0.0, 0.05]},
    }, source="test")
    import dataclasses

    mdl._REST.clear()
    rows = run_chunk(dataclasses.asdict(spec), 0, spec.n_runs)
    heights = set()
    for row in rows:
        s = spec.scenario(row["run"])
        mdl._REST.clear()  # the single run settles its robot afresh
        tr = closed_loop.simulate(s)
        heights.add(tr.info["rest_height"])
        assert row["final_position_error"] == metrics.position_error(tr)[-1], row["run"]
        assert row["final_los_tilt_deg"] == metrics.los_tilt_deg(tr)[-1], row["run"]
    assert len(heights) > 1  # the settings do change where the robot rests


def test_a_sweep_over_ground_says_why_its_runs_fail(tmp_path):
    """Slope x friction x law, briefly: on 5 degrees no law can meet its spin claim at rest (it
    misses by sin 5 deg = 0.087 > 0.01), and at mu = 0.05 < tan 5 deg the ball cannot even hold
    still; the report counts each reason, and each law's own claims (los: the line of sight)."""
    (tmp_path / "ground.toml").write_text(
        'name = "ground"\nbase = "paper-a"\n[set]\n"simulation.duration" = 3.0\n'
        '"simulation.integrator" = "implicitfast"\n"initial.position" = [1.0, 0.5]\n'
        '[grid]\n"ground.slope_deg" = [0.0, 5.0]\n"contact.friction" = [0.05, 1.0]\n'
        '"controller.law" = ["paper", "los"]\n')
    res = cli("sweep", str(tmp_path / "ground.toml"), "--out", str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr[-3000:]
    rows = table(tmp_path / "out" / "results.csv")
    assert len(rows) == 8 and all(r["diverged"] == "False" for r in rows)
    page = (tmp_path / "out" / "report.html").read_text()
    assert "friction below tan α (it cannot hold still on the slope)</td><td>2 of" in page
    assert "the spin claim cannot be met at rest (|s| sin α &gt; its tolerance)</td><td>4 of" in page
    assert "line_of_sight not within tolerance" in page  # the los rows' own claim
    level = [r for r in rows if r["ground.slope_deg"] == "0.0" and r["contact.friction"] == "1.0"]
    assert {r["controller.law"] for r in level} == {"paper", "los"}


def test_wheel_sizing_samples_spinning_moving_starts_on_both_sides_of_the_bounds():
    """The built-in wheel-sizing draws starts spinning at up to 2 rad/s about Z_b and kicked
    across it, under los-momentum, over a horizon long enough to converge at all (150 s), and
    its rows carry the closed-form prediction: for the smallest wheels of its grid some starts
    are feasible and some are not (the original sampled only starts at rest: all feasible)."""
    from spherebot_mj.checks import feasibility
    from spherebot_mj.sweeps import rows

    spec = sweep.load("wheel-sizing")
    cell = {"wheels.inertia": [0.003, 0.0015], "wheels.max_torque": 0.35, "wheels.max_speed": 450.0}
    smallest = [i for i in range(spec.n_runs) if all(spec.parameters(i)[k] == v for k, v in cell.items())]
    scen = [spec.scenario(i) for i in smallest]
    assert all(s.controller.law == "los-momentum" and s.simulation.duration >= 120 for s in scen)
    spins = [abs(float(np.array(s.initial.angular_velocity)[2])) for s in scen]
    assert max(spins) > 1.5
    cols = [rows.feasibility_columns(s) for s in scen]
    assert {c["feasible"] for c in cols} == {True, False}
    for c, s in zip(cols, scen):
        f = feasibility.assess(s, "mujoco")
        assert c["momentum_horizontal"] == f.horizontal
        assert c["horizontal_limit"] == pytest.approx(feasibility.horizontal_limit(1.0, 0.35, 0.003, 450.0))


def test_an_edited_heightfield_is_not_reused(tmp_path):
    """The bytes of every data file a sweep's runs read are in its digest: field B copied over
    field A is another sweep, whose folder is not resumed from A's rows but refused, naming the
    file (--overwrite recomputes)."""
    x = np.linspace(-6, 6, 25)
    X, _ = np.meshgrid(x, x)
    field = tmp_path / "field.npy"
    np.save(field, np.exp(-((X - 2.0) / 0.6) ** 2))
    (tmp_path / "hf.toml").write_text(
        'name = "hf"\nbase = "paper-a"\n[set]\n"simulation.duration" = 0.3\n'
        f'"ground.heightfield" = "{field}"\n"ground.heightfield_size" = [6, 6, 0.05]\n'
        '[grid]\n"contact.friction" = [1.0]\n')
    spec = sweep.load(tmp_path / "hf.toml")
    assert spec.files() == [str(field)]
    before = spec.digest()
    runner.prepare(spec, tmp_path / "out")
    assert runner.prepare(spec, tmp_path / "out") == runner.CHUNK_SIZE  # the same: resumed
    np.save(field, np.exp(-((X - 2.5) / 0.6) ** 2))
    assert spec.digest() != before
    with pytest.raises(sweep.SweepError, match="another version of") as err:
        runner.prepare(spec, tmp_path / "out")
    assert str(field) in str(err.value)
    runner.prepare(spec, tmp_path / "out", overwrite=True)
