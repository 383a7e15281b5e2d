"""``sweep --engine mjx``: MuJoCo XLA on JAX's CPU backend gives the C engine's verdicts,
with final errors within stated float64 and float32 tolerances; one-line errors without
the extra and for a law JAX cannot trace."""

import json
import subprocess
import sys

import pandas as pd
import pytest

import spherebot_mj as sb
from spherebot_mj.cli.main import main

pytest.importorskip("jax", reason="the mjx extra is not installed (the test extra installs it)")

# los law, controller at 100 Hz with measurement noise: the held, noisy path. sigma = 2
# settles by 11 s, sigma = 0.5 not before 13.7 s: with the tail 12.6-14 s every verdict
# clears its tolerance by a margin (>= 1.7x) far above the engines' disagreement.
SPEC = {
    "name": "mjx-check", "base": "los-a", "seed": 5,
    "set": {"simulation.duration": 14.0, "simulation.integrator": "implicitfast",
            "controller.rate": 100.0, "controller.noise_position": 0.0005,
            "controller.noise_attitude": 0.0005, "controller.noise_angular_velocity": 0.0005},
    "grid": {"controller.sigma": [0.5, 2.0]},
    "random": {"n": 3, "initial.position": {"dist": "uniform", "low": [-0.5, -0.5], "high": [0.5, 0.5]},
               "initial.rotation": {"dist": "uniform_so3"}},
}
# Measured against the C engine on los-a runs of 8 s, implicitfast (scripts/bench_gpu.py --compare):
# float64 differs by up to 1.7e-5 m, 2.8e-5 rad/s, 0.002 deg; float32 by 1.2e-4 m,
# 3.8e-4 rad/s, 0.002 deg. The tolerances are about 5x those, 10x below the claims' own.
TOLERANCE = {"float64": {"final_position_error": 1e-4, "final_spin_error": 2e-4, "final_los_tilt_deg": 0.01},
             "float32": {"final_position_error": 1e-3, "final_spin_error": 2e-3, "final_los_tilt_deg": 0.05}}
VERDICTS = ["converged", "position_holds", "spin_holds", "line_of_sight_holds", "diverged", "airborne"]
# Slip here is ~0.02 mm/s against a 1 mm/s tolerance. float64 MJX agrees; float32 MJX reads
# ~0.2 mm/s everywhere and, in run 4, a spike of 13 mm/s: its slip-free verdicts are not
# to be trusted (docs/sweeps.md says so), and are compared in float64 only.
SLIP_VERDICTS = {"float64": ["slip_free"], "float32": []}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return sb.sweep(SPEC, tmp_path_factory.mktemp("c") / "out", keep=False, report=False).to_pandas()


def in_a_subprocess(code, *args):
    """JAX runs in a child process: once it has started its threads in a test worker, that
    worker's later subprocesses fork a multithreaded process (JAX warns of deadlocks)."""
    import os

    env = {**os.environ, "JAX_PLATFORMS": "cpu"}  # the figures below are the CPU's
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=600, env=env)


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_mjx_gives_the_c_engines_verdicts_and_final_errors(reference, tmp_path, precision):
    res = in_a_subprocess(
        "import json, sys, spherebot_mj as sb; "
        "t = sb.sweep(json.loads(sys.argv[1]), sys.argv[2], engine='mjx', precision=sys.argv[3], "
        "keep=False); print(t.report)", json.dumps(SPEC), str(tmp_path / "out"), precision)
    assert res.returncode == 0, res.stderr[-3000:]
    mjx = pd.read_csv(tmp_path / "out" / "results.csv")
    assert mjx["converged"].sum() == 3 and reference["converged"].sum() == 3  # a mixed outcome
    for column in VERDICTS + SLIP_VERDICTS[precision]:
        assert list(mjx[column]) == list(reference[column]), column
    for column, tol in TOLERANCE[precision].items():
        diff = (mjx[column] - reference[column]).abs().max()
        assert diff < tol, (column, diff)
    meta = json.loads((tmp_path / "out" / "spec.json").read_text())
    assert meta["engine"]["name"] == "mjx" and meta["engine"]["precision"] == precision
    assert meta["engine"]["device"].startswith("cpu")
    page = (tmp_path / "out" / "report.html").read_text()
    assert "<b>MJX</b>" in page and f"<b>{precision}</b>" in page and "cpu" in page


def test_without_the_extra_it_says_what_to_install(monkeypatch, capsys, tmp_path):
    import sys

    monkeypatch.setitem(sys.modules, "jax", None)  # import jax now fails
    code = main(["sweep", "robustness", "--engine", "mjx", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "pip install 'spherebot-mj[mjx]'" in err
    assert not (tmp_path / "s").exists()  # refused before anything was written


def test_a_law_jax_cannot_trace_is_one_line(tmp_path):
    (tmp_path / "branchy.py").write_text(
        "def branchy(x, y, R, w, k=1.0):\n"
        "    if x > 0:  # a Python branch on the state: numba compiles it, JAX cannot trace it\n"
        "        return -k * w[0], -k * w[1], -k * w[2]\n"
        "    return 0.0, 0.0, 0.0\n")
    (tmp_path / "spec.toml").write_text(
        'name = "branchy"\nbase = "paper-a"\n[set]\n"simulation.duration" = 1.0\n'
        f'"controller.law" = "{tmp_path / "branchy.py"}:branchy"\n')
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "sweep", str(tmp_path / "spec.toml"),
                          "--engine", "mjx", "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0, res.stderr
    assert "cannot be traced by JAX" in res.stderr and "--engine mujoco" in res.stderr


def test_batches_are_padded_to_powers_of_two_and_groups_merge_back_in_place():
    """Without JAX compiling: the padding size, and _merge putting each group's robots back
    at their own indices (robots with and without torque limits compile apart)."""
    import numpy as np

    from spherebot_mj.sim import mjx_engine
    from spherebot_mj.sim.engine import BatchResult

    assert [mjx_engine._bucket(n) for n in (1, 2, 3, 6, 8, 9, 1000)] == [1, 2, 4, 8, 8, 16, 1024]

    def result(ids):
        k = np.array(ids, float)[:, None] * np.ones((1, 4))
        return BatchResult(t=np.arange(4.0), qpos=None, qvel=None, position_error=k, spin_error=k,
                           los_tilt_deg=k, slip_speed=k, friction_utilization=k,
                           final_angular_velocity=np.array(ids, float)[:, None] * np.ones((1, 3)),
                           diverged=[f"robot {i}" for i in ids])

    merged = mjx_engine._merge(5, [([0, 3], result([0, 3])), ([1, 2, 4], result([1, 2, 4]))], 0.0)
    assert merged.position_error[:, 0].tolist() == [0, 1, 2, 3, 4]
    assert merged.final_angular_velocity[:, 2].tolist() == [0, 1, 2, 3, 4]
    assert merged.diverged == [f"robot {i}" for i in range(5)]


def test_a_folder_never_mixes_the_rows_of_two_engines(tmp_path):
    spec = {"name": "mix", "base": "paper-a", "set": {"simulation.duration": 0.5,
                                                      "simulation.integrator": "implicitfast"}}
    sb.sweep(spec, tmp_path / "out", keep=False, report=False)
    (tmp_path / "mix.toml").write_text('name = "mix"\nbase = "paper-a"\n[set]\n"simulation.duration" = 0.5\n'
                                       '"simulation.integrator" = "implicitfast"\n')
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "sweep", str(tmp_path / "mix.toml"),
                          "--engine", "mjx", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=300, env={**__import__("os").environ,
                                                                           "JAX_PLATFORMS": "cpu"})
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0, res.stderr
    assert "holds rows of engine mujoco" in res.stderr and "--overwrite" in res.stderr


def test_a_law_returning_nan_is_its_failure_on_mjx_too(tmp_path):
    """MJX's traced law cannot raise; a torque that is not finite stops that robot as the law's
    failure (the C engine's words), and the other robot of the batch runs on."""
    (tmp_path / "late.py").write_text(
        "import numpy as np\n\n"
        "def late(x, y, R, w):\n"
        "    bad = np.where(x > 4.05, np.nan, 0.0)  # traceable: no branch on the state\n"
        "    return 0.5 * R[3] + bad, 0.5 * R[4], 0.5 * R[5]\n")
    spec = {"name": "late", "base": "paper-a", "set": {"simulation.duration": 2.0,
                                                       "simulation.integrator": "implicitfast",
                                                       "controller.law": f"{tmp_path / 'late.py'}:late"},
            "grid": {"initial.position": [[4.0, 3.0], [-4.0, 3.0]]}}
    res = in_a_subprocess(
        "import json, sys, spherebot_mj as sb; "
        "t = sb.sweep(json.loads(sys.argv[1]), sys.argv[2], engine='mjx', precision='float64', keep=False, "
        "report=False)", json.dumps(spec), str(tmp_path / "out"))
    assert res.returncode == 0, res.stderr[-3000:]
    rows = pd.read_csv(tmp_path / "out" / "results.csv")
    assert list(rows["law_failed"]) == [True, False] and list(rows["diverged"]) == [False, False]
    reason = rows["diverged_reason"][0]
    assert "late' returned (nan, " in reason and "not three finite torques, at t = " in reason
    t_mjx = float(reason.split("at t = ")[1].split(" s")[0])
    assert 0.5 < t_mjx < 2.0  # x passes 4.05 after about a second, as the C engine has it


def test_an_option_mjx_lacks_is_refused_for_any_run_not_only_the_first(tmp_path):
    """MJX checked the first robot of a batch only: a sweep drawing noslip_iterations ran the
    others without the no-slip pass, silently. (Seed 1: run 0 draws 0, run 5 draws 5.)"""
    (tmp_path / "spec.toml").write_text(
        'name = "noslip"\nbase = "paper-a"\nseed = 1\n[set]\n"simulation.duration" = 0.5\n'
        '[random]\nn = 6\n"simulation.noslip_iterations" = { dist = "choice", values = [0, 0, 0, 5] }\n')
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "sweep", str(tmp_path / "spec.toml"),
                          "--engine", "mjx", "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=300,
                         env={**__import__("os").environ, "JAX_PLATFORMS": "cpu"})
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0, res.stderr
    assert "noslip_iterations = 5" in res.stderr and "MJX-JAX has no no-slip pass" in res.stderr


def test_mjx_compiles_into_the_packages_cache_unless_jax_has_one(tmp_path):
    """JAX's persistent compilation cache goes to the package's cache folder (control/cache.py),
    is off with it, and a folder the user gave JAX is kept."""
    code = ("import os, jax; from spherebot_mj.sim import mjx_engine as e\n"
            "if os.environ.get('MINE'): jax.config.update('jax_compilation_cache_dir', os.environ['MINE'])\n"
            "e.modules(); print(jax.config.jax_compilation_cache_dir)")
    import os

    def where(**env):
        res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                             env={**os.environ, "JAX_PLATFORMS": "cpu", **env})
        assert res.returncode == 0, res.stderr[-2000:]
        return res.stdout.strip()

    import jax

    assert where(SPHEREBOT_CACHE_DIR=str(tmp_path)) == str(tmp_path / f"xla-jax-{jax.__version__}")
    assert where(SPHEREBOT_CACHE_DIR="off") == "None"
    assert where(SPHEREBOT_CACHE_DIR=str(tmp_path), MINE=str(tmp_path / "mine")) == str(tmp_path / "mine")
