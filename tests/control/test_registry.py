"""Laws by name: built-ins, a user's law from a file or module, and every way to get one wrong."""

import math
import subprocess
import sys

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.control import registry
from spherebot_mj.control.gains import Gains
from spherebot_mj.errors import ScenarioError
from spherebot_mj.sim import closed_loop, ideal

from .. import laws


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "spherebot_mj.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def with_law(law, name="paper-a", **changes):
    return scenario.load(name).replace(**{"controller.law": law, **changes})


def test_the_default_law_is_the_papers_and_old_files_keep_running(tmp_path):
    f = tmp_path / "old.toml"
    f.write_text("[controller]\nkp = 3.0\nkv = 2.0\n")
    s = scenario.load(f)
    assert s.controller.law == "paper" and (s.controller.kp, s.controller.kv) == (3.0, 2.0)
    assert s.law_values == (3.0, 2.0, 0.4, 0.3, 0.4, 0.5)  # kp, kv, then the beliefs r, J


@pytest.mark.parametrize("law, message", [
    ("pid", r"no such built-in law \(built-ins: paper, los, los-budget, los-momentum, los-slope, "
             r"los-integral\)"),
    ("nowhere/missing.py:f", "no file .*nowhere/missing.py, resolved from the working directory"),
    (f"{laws.HERE}:absent", r"has no function 'absent' \(functions there: broken, damping,"),
    ("no_such_module_xyz:f", "cannot import module 'no_such_module_xyz'"),
    (f"{laws.HERE}:needs_value", "controller.gain is missing: law .* needs a value"),
])
def test_a_law_that_cannot_be_had_is_one_line(law, message):
    with pytest.raises(ScenarioError, match=message) as info:
        with_law(law)
    assert "\n" not in str(info.value)


def test_a_file_that_fails_to_import_is_one_line(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f(x, y, R, w):\n    return (0.0, 0.0, 0.0\n")
    with pytest.raises(ScenarioError, match=r"importing .*bad.py failed \(SyntaxError"):
        with_law(f"{bad}:f")


@pytest.mark.parametrize("source, message", [
    ("def f(x, y, R):\n    return 0, 0, 0\n", "signature must be"),
    ("def f(x, y, R, w, *more):\n    return 0, 0, 0\n", "named parameters only"),
    ("def f(x, y, R, w, k='a'):\n    return 0, 0, 0\n", "parameter k has the default 'a'"),
])
def test_a_signature_that_does_not_fit_is_refused(tmp_path, source, message):
    path = tmp_path / f"law_{abs(hash(source))}.py"
    path.write_text(source)
    with pytest.raises(ScenarioError, match=message):
        with_law(f"{path}:f")


def test_parameters_are_validated_for_their_law():
    with pytest.raises(ScenarioError, match="law 'los' has the parameters s, sigma, kw, u_max, direction"):
        scenario.from_dict({"controller": {"law": "los", "kp": 5.0}})
    with pytest.raises(ScenarioError, match="did you mean 'kp'"):
        scenario.from_dict({"controller": {"kpp": 5.0}})
    with pytest.raises(ScenarioError, match="did you mean 'noise_seed'"):
        scenario.from_dict({"controller": {"noise_sed": 5}})
    with pytest.raises(ScenarioError, match="controller.s = 0.0: must not be 0"):
        scenario.from_dict({"controller": {"law": "los", "s": 0.0}})
    with pytest.raises(ScenarioError, match="controller.direction = 0.5: must be 1 or -1"):
        scenario.from_dict({"controller": {"law": "los", "direction": 0.5}})
    with pytest.raises(ScenarioError, match="controller.sigma = 'fast': must be a number"):
        scenario.from_dict({"controller": {"law": "los", "sigma": "fast"}})
    with pytest.raises(ScenarioError, match=r"controller.steer = 1.5: must be from 0 to 1 \(far off"):
        scenario.from_dict({"controller": {"law": "los-momentum", "steer": 1.5}})
    with pytest.raises(ScenarioError, match=r"controller.spin_share = 0.0: must be > 0"):
        scenario.from_dict({"controller": {"law": "los-momentum", "spin_share": 0}})
    for steer in (0.0, 1.0):  # both ends are the law's: no steering, all of the offset
        scenario.from_dict({"controller": {"law": "los-momentum", "steer": steer, "torque_budget": 2.0}})
    unbounded = r"'los-momentum' budgets .*, and with body torques without actuators\.torque_limit it is"
    with pytest.raises(ScenarioError, match=unbounded):
        scenario.from_dict({"controller": {"law": "los-momentum"}})  # body torques without a limit: NaN
    for fix in ({"actuators.torque_limit": [2.0] * 3}, {"controller.torque_budget": 2.0},
                {"actuators.kind": "wheels"}):  # each fix the message names is accepted
        scenario.load("paper-a").replace(**{"controller.law": "los-momentum", **fix})
    wheeled = scenario.load("wheels-los-a")
    ideal_motors = {"controller.law": "los-momentum", "wheels.max_torque": math.inf,
                    "wheels.max_speed": math.inf}
    with pytest.raises(ScenarioError, match=r"with wheels.max_torque = inf \(motors without a stall"):
        wheeled.replace(**ideal_motors)
    with pytest.raises(ScenarioError, match=r"with controller.torque_budget = inf it is unbounded: give"):
        wheeled.replace(**{"controller.law": "los-momentum", "controller.torque_budget": math.inf})


def test_los_momentum_answers_finite_torques_given_a_body_torque_limit():
    """With a limit on the body torques (and no wheels: an unbounded momentum budget) the law
    answers three finite torques (the actuators clip them to the limit); without one the scenario
    is refused (above), where its first call answered NaN (inf - inf in its spin cut)."""
    s = scenario.load("paper-a").replace(**{"controller.law": "los-momentum",
                                            "actuators.torque_limit": [2.0] * 3})
    i = s.initial
    out = s.law(*i.position, tuple(np.ravel(i.rotation)), tuple(i.angular_velocity), s.law_values,
                s.initial_momentum)
    assert np.all(np.isfinite(out)) and np.linalg.norm(out) > 0


def test_values_come_from_the_table_then_the_default_then_the_belief():
    s = with_law(laws.spec("damping"))
    assert s.law.param_names == ("c", "mass")
    assert s.law_values == (2.0, 1.0)  # the function's default wins over the robot's mass ...
    s = s.replace(**{"controller.c": 3.0, "controller.mass": 9.0})
    assert s.law_values == (3.0, 9.0)  # ... and [controller] wins over the default
    los = with_law("los", **{"controller.mass": 3.5, "controller.radius": 0.5})
    assert los.law_values[:5] == (0.5, 3.5, 0.3, 0.4, 0.5)  # beliefs by name
    assert with_law("los").law_values[1] == 4.0  # unset belief: the robot's own mass


def test_changing_the_law_drops_the_old_laws_parameters_and_round_trips(tmp_path):
    s = scenario.load("paper-a").replace(**{"controller.kp": 7.0})
    los = s.replace(**{"controller.law": "los", "controller.sigma": 0.8})
    assert los.controller.law_params == {"s": 1.0, "sigma": 0.8, "kw": 8.0, "u_max": 2.0, "direction": 1.0}
    (tmp_path / "los.toml").write_text(scenario.to_toml(los, comments=True))
    assert scenario.load(tmp_path / "los.toml") == los


def test_a_user_copy_of_the_papers_law_reproduces_it_on_the_compiled_path():
    """tests/laws.py:paper_copy is transcribed from the paper independently of control/paper.py."""
    base = scenario.load("paper-b").replace(**{"simulation.duration": 8.0, "controller.kp": 3.0,
                                               "controller.radius": 0.35})
    user = base.replace(**{"controller.law": laws.spec("paper_copy"), "controller.kp": 3.0})
    a, b = closed_loop.simulate(base), closed_loop.simulate(user)
    assert b.info["controller"] == {"law": laws.spec("paper_copy"), "path": "compiled",
                                    "params": {"kp": 3.0, "kv": 1.0}}
    # the same law in another order of operations: equal to rounding, amplified a little over 8 s
    np.testing.assert_allclose(b.extras["qpos"], a.extras["qpos"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.torque, a.torque, rtol=0, atol=1e-9)
    r1, r2 = ideal.simulate(base, "rolling"), ideal.simulate(user, "rolling")
    np.testing.assert_allclose(r2.angular_velocity, r1.angular_velocity, rtol=0, atol=1e-9)


def test_user_laws_on_arrays_robot_by_robot_give_the_scalar_numbers():
    s = with_law(laws.spec("uncompilable"), **{"controller.kv": 2.5})
    g = Gains.stack([s, s.replace(**{"controller.kv": 0.5})])
    rng = np.random.default_rng(0)
    w = tuple(rng.normal(size=2) for _ in range(3))
    one, zero = np.ones(2), np.zeros(2)
    tau = g.torque_batch(zero, zero, (one, zero, zero, zero, one, zero, zero, zero, one), w)
    np.testing.assert_array_equal(tau[0], [-2.5 * w[0][0], -0.5 * w[0][1]])


def test_metrics_json_records_the_law_and_its_path(tmp_path):
    res = cli("simulate", "los-a", "--out", str(tmp_path / "r"))
    assert res.returncode == 0, res.stderr
    import json

    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert m["controller"] == {"law": "los", "path": "compiled",
                               "params": {"s": 1.0, "sigma": 0.5, "kw": 8.0, "u_max": 2.0, "direction": 1.0}}
    assert m["final"]["los_tilt_deg"] < 0.01 and "law los (compiled)" in res.stdout


def test_a_law_that_breaks_mid_run_exits_1_naming_it_and_keeps_the_partial_run(tmp_path):
    toml = tmp_path / "nan.toml"
    s = with_law(laws.spec("nan_after"), **{"simulation.duration": 5.0})
    toml.write_text(scenario.to_toml(s))
    for model in ("mujoco", "rolling"):
        res = cli("simulate", str(toml), "--model", model, "--out", str(tmp_path / model))
        assert res.returncode == 1, res.stderr
        line = res.stderr.strip().splitlines()[-1]
        assert "nan_after" in line and "t = " in line and "Traceback" not in res.stderr
        assert (tmp_path / model / "trajectory.partial.npz").exists()


def test_bad_laws_on_the_command_line_are_one_line_exit_2(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[controller]\nlaw = "los"\nkp = 5.0\n')
    res = cli("simulate", str(f), "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1 and "law 'los' has the parameters" in res.stderr


def test_a_relative_law_file_is_found_beside_the_scenario(tmp_path):
    (tmp_path / "mylaw.py").write_text("def f(x, y, R, w, k=1.0):\n"
                                       "    return -k * w[0], -k * w[1], -k * w[2]\n")
    (tmp_path / "s.toml").write_text('[controller]\nlaw = "mylaw.py:f"\nk = 2.0\n')
    s = scenario.load(tmp_path / "s.toml")  # from another working directory
    assert s.law.function(0, 0, (), (1.0, 2.0, 3.0), *s.law_values) == (-2.0, -4.0, -6.0)


def test_laws_command_lists_the_laws_and_their_parameters():
    res = cli("laws")
    assert res.returncode == 0
    assert "paper:" in res.stdout and "los:" in res.stdout and "sigma" in res.stdout
    assert "file.py:function" in res.stdout
    assert set(registry.names()) == {"paper", "los", "los-budget", "los-momentum", "los-slope",
                                     "los-integral"}


# --- no stale law, ever: a law is its code, and a relative path has one meaning -----------------

DAMP = "def f(x, y, R, w, k=1.0):\n    return {g} * w[0], {g} * w[1], {g} * w[2]\n"


def test_an_edited_law_file_runs_as_edited_in_the_same_process(tmp_path):
    """It used to keep running its old code (the cache was keyed by the spec string), compiled
    callback included, while its fingerprint (in every digest) was the new file's."""
    f = tmp_path / "law.py"
    f.write_text(DAMP.format(g="-20.0"))
    s = with_law(f"{f}:f", **{"simulation.duration": 0.3, "initial.angular_velocity": [0.0, 0.0, 1.0]})
    first = closed_loop.simulate(s)
    f.write_text(DAMP.format(g="-0.5"))
    t = with_law(f"{f}:f", **{"simulation.duration": 0.3, "initial.angular_velocity": [0.0, 0.0, 1.0]})
    second = closed_loop.simulate(t)
    assert s.law.fingerprint != t.law.fingerprint and s.law is not t.law
    assert first.info["controller"]["path"] == second.info["controller"]["path"] == "compiled"
    assert second.torque[0, 2] == pytest.approx(-0.5) and first.torque[0, 2] == pytest.approx(-20.0)
    assert s.law.source != t.law.source  # each scenario keeps the code it was built with
    assert closed_loop.simulate(s).torque[0, 2] == pytest.approx(-20.0)


def test_a_relative_law_means_one_file_whatever_the_working_directory_later(tmp_path, monkeypatch):
    for name, g in (("a", "-1.0"), ("b", "-2.0")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "law.py").write_text(DAMP.format(g=g))
    monkeypatch.chdir(tmp_path / "a")
    s = with_law("law.py:f")
    assert s.controller.law == f"{tmp_path / 'a' / 'law.py'}:f"  # made absolute where it was named
    monkeypatch.chdir(tmp_path / "b")
    assert s.law.function(0, 0, (), (1.0, 1.0, 1.0)) == (-1.0, -1.0, -1.0)
    assert with_law("law.py:f").law.function(0, 0, (), (1.0, 1.0, 1.0)) == (-2.0, -2.0, -2.0)


def test_a_relative_law_in_a_scenario_file_is_found_from_that_files_folder_or_refused(tmp_path,
                                                                                     monkeypatch):
    """It used to fall back silently to the working directory when not beside the scenario."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "law.py").write_text(DAMP.format(g="-1.0"))  # in the working directory only
    (tmp_path / "sub" / "s.toml").write_text('[controller]\nlaw = "law.py:f"\n')
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError, match=r"no file .*sub/law\.py"):
        scenario.load(tmp_path / "sub" / "s.toml")


def test_a_stored_run_reads_and_reproduces_after_its_law_file_is_edited_or_gone(tmp_path):
    from spherebot_mj.sim.trajectory import Trajectory

    f = tmp_path / "law.py"
    f.write_text(DAMP.format(g="-3.0"))
    s = with_law(f"{f}:f", **{"simulation.duration": 0.2})
    path = ideal.simulate(s, "rolling").save(tmp_path / "run.npz")
    f.write_text(DAMP.format(g="-7.0") + "\ndef g(x, y, R, w):\n    return 0.0, 0.0, 0.0\n")
    edited = Trajectory.load(path)
    assert edited.scenario.law.source == s.law.source  # the code that ran, not the file's
    f.unlink()
    gone = Trajectory.load(path)
    again = ideal.simulate(gone.scenario, "rolling")
    assert np.array_equal(again.angular_velocity, gone.angular_velocity)


def test_a_module_law_in_the_working_directory_imports_from_the_command_line(tmp_path):
    """A console script does not put the working directory on sys.path."""
    (tmp_path / "mylaws.py").write_text(DAMP.format(g="-1.0"))
    (tmp_path / "s.toml").write_text('[controller]\nlaw = "mylaws:f"\n[simulation]\nduration = 0.2\n')
    res = subprocess.run([str(__import__("pathlib").Path(sys.executable).parent / "spherebot-mj"),
                          "simulate", "s.toml", "--model", "rolling", "--out", "o"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    with pytest.raises(ScenarioError, match=r"cannot import module 'nowhere_xyz' \(not on sys.path, and no "
                                            r"nowhere_xyz.py in the working directory\): give the file"):
        with_law("nowhere_xyz:f")


def test_helper_functions_of_a_law_file_compile_with_it_and_failures_say_where(tmp_path, monkeypatch):
    from spherebot_mj.control import compiled
    from spherebot_mj.errors import SpherebotWarning

    (tmp_path / "helped.py").write_text(
        "def _damp(v, k):\n    return -k * v\n\n"
        "def f(x, y, R, w, k=2.0):\n    return _damp(w[0], k), _damp(w[1], k), _damp(w[2], k)\n\n"
        "_TABLE = {'k': 2.0}\n\n"
        "def g(x, y, R, w):\n    return -_TABLE['k'] * w[0], 0.0, 0.0\n")
    s = with_law(f"{tmp_path / 'helped.py'}:f", **{"simulation.duration": 0.2})
    assert closed_loop.simulate(s).info["controller"]["path"] == "compiled"
    monkeypatch.setattr(compiled, "_WARNED", set())
    t = with_law(f"{tmp_path / 'helped.py'}:g", **{"simulation.duration": 0.2})
    with pytest.warns(SpherebotWarning, match=r"numba cannot compile it: .*_TABLE.*\(helped\.py, line 10\)"):
        assert closed_loop.simulate(t).info["controller"]["path"] == "python"


def test_a_keyword_only_parameter_keeps_its_star_in_the_message(tmp_path):
    (tmp_path / "kw.py").write_text("def f(x, y, R, w, *, k=1.0):\n    return 0.0, 0.0, 0.0\n")
    with pytest.raises(ScenarioError, match=r"got \(x, y, R, w, \*, k=1\.0\)"):
        with_law(f"{tmp_path / 'kw.py'}:f")


def test_a_module_law_is_its_code_too_imported_edited_and_reverted(tmp_path, monkeypatch):
    """A module law was reloaded in place (earlier Law objects then read the new globals) or,
    once imported by the user, never reloaded while its new source went into the digests."""
    import importlib

    pkg = tmp_path / "mylawpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "helpers.py").write_text("def gain():\n    return 3.0\n")
    law = pkg / "laws.py"
    law.write_text("from . import helpers\nG = 1.0\n\ndef f(x, y, R, w):\n"
                   "    return -G * helpers.gain() * w[0], 0.0, 0.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    importlib.import_module("mylawpkg.laws")  # the user imported it (a notebook), then edits it
    first = with_law("mylawpkg.laws:f").law
    law.write_text(law.read_text().replace("G = 1.0", "G = 2.0"))
    second = with_law("mylawpkg.laws:f").law
    law.write_text(law.read_text().replace("G = 2.0", "G = 1.0"))
    third = with_law("mylawpkg.laws:f").law
    w = (1.0, 0.0, 0.0)
    assert first.function(0, 0, (), w)[0] == -3.0 and second.function(0, 0, (), w)[0] == -6.0
    assert third is first and third.function(0, 0, (), w)[0] == -3.0  # v1's Law still computes v1
    import copy
    import pickle

    assert pickle.loads(pickle.dumps(second)).function(0, 0, (), w)[0] == -6.0  # relative import too
    assert copy.deepcopy(first) is first


def test_scenario_replace_keeps_the_code_it_was_built_with(tmp_path):
    f = tmp_path / "law.py"
    f.write_text(DAMP.format(g="-1.0"))
    s = with_law(f"{f}:f")
    f.write_text(DAMP.format(g="-9.0"))
    derived = s.replace(**{"simulation.duration": 1.0})  # a study's variant of a validated scenario
    assert derived.law is s.law and derived.law.function(0, 0, (), (1.0, 1.0, 1.0))[0] == -1.0
    fresh = with_law(f"{f}:f")  # named afresh: the file as it is now
    assert fresh.law.function(0, 0, (), (1.0, 1.0, 1.0))[0] == -9.0


def test_a_sweep_runs_the_code_it_started_with_on_every_worker(tmp_path):
    from spherebot_mj.sweeps import runner

    f = tmp_path / "law.py"
    f.write_text(DAMP.format(g="-1.0"))
    spec = __import__("spherebot_mj").load_sweep({
        "name": "pin", "base": "paper-a",
        "set": {"simulation.duration": 0.3, "simulation.integrator": "implicitfast",
                "controller.law": f"{f}:f", "initial.angular_velocity": [0.0, 0.0, 1.0]}})
    laws = registry.sources_of(spec.laws())
    import dataclasses

    data = dataclasses.asdict(spec)
    before = runner.run_chunk(data, 0, 1, laws=laws)
    f.write_text(DAMP.format(g="-9.0"))  # edited while the sweep runs
    after = runner.run_chunk(data, 0, 1, laws=laws)
    assert before[0]["final_spin_error"] == after[0]["final_spin_error"]
