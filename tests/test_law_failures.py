"""A law that fails never passes: on every path (the paper and rolling models, MuJoCo with the
compiled and the Python callback, the batched engine compiled and on numpy), a law that
raises, returns NaN or inf, the wrong number of values, the wrong type, or keeps state stops
its run at the time it failed, with the law, the time and the state in one line, and keeps
what came before. (MJX: tests/sim/test_mjx_engine.py.)"""

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spherebot_mj import scenario
from spherebot_mj.errors import LawError
from spherebot_mj.sim import closed_loop, engine, ideal

# the body torque that rolls the ball towards +x (about the world y axis, in body axes),
# so that from the paper's start x = 4 a law "fails once x > 4.05" fails mid-run
ROLL = "0.5 * R[3], 0.5 * R[4], 0.5 * R[5]"
BEHAVIOURS = {
    "raise": "raise ValueError('the law gave up')",
    "nan": "return math.nan, 0.0, 0.0",
    "inf": "return 0.0, -math.inf, 0.0",
    "two values": "return 0.0, 0.0",
    "None": "return None",
    "a string": "return 'torque'",
}
PATHS = ("paper", "rolling", "mujoco", "mujoco-python", "batch", "batch-numpy")


def law_file(folder, behaviour, threshold):
    """A user's law file whose law rolls the ball and fails as ``behaviour`` once x > threshold
    (3.9: at once); ``state``: a law that counts its calls (not a function of its arguments)."""
    if behaviour == "state":
        body = f"""
        _calls = []

        def law(x, y, R, w):
            _calls.append(x)
            return {ROLL.replace('0.5', '(0.5 + 1e-3 * len(_calls))')}
        """
    else:
        body = f"""
        def law(x, y, R, w):
            if x > {threshold}:
                {BEHAVIOURS[behaviour]}
            return {ROLL}
        """
    path = folder / f"law_{abs(hash((behaviour, threshold))) % 10**8}.py"
    path.write_text("import math\n" + textwrap.dedent(body))
    return f"{path}:law"


def scenario_with(spec, path):
    changes = {"controller.law": spec, "simulation.duration": 2.0}
    if path in ("mujoco-python", "batch-numpy"):
        changes["controller.rate"] = 1000.0  # a held controller runs on the Python / numpy path
    if path.startswith("batch"):
        changes["simulation.integrator"] = "implicitfast"
    return scenario.load("paper-a").replace(**changes)


def run(s, path):
    """The law's failure message on ``path``, and the samples kept (None: the run passed)."""
    if path in ("paper", "rolling"):
        sim = lambda: ideal.simulate(s, path)  # noqa: E731
    elif path.startswith("mujoco"):
        sim = lambda: closed_loop.simulate(s)  # noqa: E731
    else:
        other = s.replace(**{"initial.position": [-4.0, 3.0]})  # the same law, never past x = 4.05
        res = engine.simulate_batch([s, other])
        if "not a pure function" not in (res.diverged[0] or ""):
            assert res.diverged[1] is None  # the other robot of the batch runs on
        assert res.law_failed[0] == (res.diverged[0] is not None)
        return res.diverged[0], None
    try:
        sim()
    except LawError as exc:
        return str(exc), exc.partial
    return None, None


# a law returning two values where it returns three is not compiled: that warning is expected
@pytest.mark.filterwarnings("ignore:law .* runs as a Python callback:UserWarning")
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(behaviour=st.sampled_from([*BEHAVIOURS, "state"]), threshold=st.sampled_from([3.9, 4.05]),
       path=st.sampled_from(PATHS))
def test_a_failing_law_stops_its_run_on_every_path(tmp_path, behaviour, threshold, path):
    spec = law_file(tmp_path, behaviour, threshold)
    message, partial = run(scenario_with(spec, path), path)
    assert message is not None, f"{behaviour} on {path}: the run passed"
    assert f"law '{spec}'" in message and "\n" not in message
    if behaviour == "state":
        assert "not a pure function of its arguments" in message
    else:
        assert "at t = " in message and "x = " in message and "w = [" in message
        if behaviour == "raise":
            assert "raised ValueError: the law gave up" in message
        else:
            assert "not three finite torques" in message
        t = float(message.split("at t = ")[1].split(" s")[0])
        assert (t == 0.0) == (threshold < 4.0)  # it stops where it failed: at once, or mid-run
        if partial is not None and threshold > 4.0:
            assert 1 < len(partial) and partial.t[-1] <= t + 1e-9 and partial.position[-1, 0] <= 4.05 + 1e-3


# a law with state (control/state.py) fails as a pure law does: it raises, its state's rate is NaN
# or inf, it answers with the wrong count (the torques only, or one rate too many)
STATE_BEHAVIOURS = {
    "raise": "raise ValueError('the law gave up')",
    "nan rate": f"return {ROLL}, math.nan",
    "inf rate": f"return {ROLL}, -math.inf",
    "torques only": f"return {ROLL}",
    "one rate too many": f"return {ROLL}, 0.0, 0.0",
}


def state_law_file(folder, behaviour, threshold):
    """A user's law with state (ix' = x) that rolls the ball and fails as ``behaviour`` once
    x > threshold (3.9: at once)."""
    body = f"""
    @spherebot_mj.law_state(("ix",))
    def law(x, y, R, w, state):
        if x > {threshold}:
            {STATE_BEHAVIOURS[behaviour]}
        return {ROLL}, x
    """
    path = folder / f"state_law_{abs(hash((behaviour, threshold))) % 10**8}.py"
    path.write_text("import math\nimport spherebot_mj\n" + textwrap.dedent(body))
    return f"{path}:law"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(behaviour=st.sampled_from(list(STATE_BEHAVIOURS)), threshold=st.sampled_from([3.9, 4.05]),
       path=st.sampled_from(PATHS))
def test_a_failing_law_with_state_stops_its_run_on_every_path(tmp_path, behaviour, threshold, path):
    spec = state_law_file(tmp_path, behaviour, threshold)
    message, partial = run(scenario_with(spec, path), path)
    assert message is not None, f"{behaviour} on {path}: the run passed"
    assert f"law '{spec}'" in message and "\n" not in message
    assert "at t = " in message and "x = " in message and "w = [" in message
    if behaviour == "raise":
        assert "raised ValueError: the law gave up" in message
    else:
        assert "not three finite torques and 1 finite rate of its state (ix)" in message
    t = float(message.split("at t = ")[1].split(" s")[0])
    assert (t == 0.0) == (threshold < 4.0)
    if partial is not None and threshold > 4.0:
        assert 1 < len(partial) and partial.t[-1] <= t + 1e-9 and partial.position[-1, 0] <= 4.05 + 1e-3
        assert partial.extras["law_state"].shape == (len(partial), 1)


def test_a_state_that_overflows_stops_the_run(tmp_path):
    """A finite rate can still carry the state past the floats: the next update says so."""
    path = tmp_path / "overflow.py"
    path.write_text("import spherebot_mj\n\n@spherebot_mj.law_state(('z',), initial=(1.7e308,))\n"
                    "def law(x, y, R, w, state):\n    return 0.0, 0.0, 0.0, 1e308\n")
    s = scenario_with(f"{path}:law", "mujoco")
    with pytest.raises(LawError, match=r"returned \(0.0, 0.0, 0.0, 1e\+308\), not three finite torques and "
                                       r"1 finite rate of its state \(z\) \(its state is \(inf,\)\), "
                                       r"at t = 0.09"):
        closed_loop.simulate(s)


def test_a_compiled_law_that_raises_exits_1_in_one_line_and_prints_nothing_from_numba(tmp_path):
    """It used to run on with its last torque, say (compiled), exit 0 and print thousands of
    numba 'Exception ignored' blocks."""
    spec = law_file(tmp_path, "raise", 4.05)
    toml = tmp_path / "s.toml"
    toml.write_text(scenario.to_toml(scenario_with(spec, "mujoco")))
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "simulate", str(toml), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=300,
                         env={**os.environ, "MUJOCO_GL": "egl"})
    assert res.returncode == 1, res.stdout + res.stderr
    assert "Exception ignored" not in res.stderr and "Traceback" not in res.stderr
    line = res.stderr.strip().splitlines()[-1]
    assert "raised ValueError: the law gave up at t = " in line
    assert (tmp_path / "out" / "trajectory.partial.npz").exists()


def test_a_compiled_law_returning_nan_is_the_laws_failure_not_physics():
    spec_dir = __import__("pathlib").Path(__file__).parent
    s = scenario.load("paper-a").replace(**{"controller.law": f"{spec_dir / 'laws.py'}:nan_after",
                                            "simulation.duration": 4.0})
    with pytest.raises(LawError, match=r"nan_after' returned \(nan, 0.0, 0.0\), not three finite") as info:
        closed_loop.simulate(s)
    assert "timestep" not in str(info.value)  # not "try a smaller timestep"
    assert info.value.partial is not None and len(info.value.partial) > 10


def test_the_callers_progress_callback_errors_are_its_own():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 3.0})

    class Mine(Exception):
        pass

    def progress(t):
        raise Mine("my progress bar broke")

    for sim in (lambda: ideal.simulate(s, "rolling", progress=progress),
                lambda: closed_loop.simulate(s, progress=progress)):
        with pytest.raises(Mine, match="my progress bar broke"):
            sim()


@pytest.mark.parametrize("changes", [
    {"controller.law": "stiff"},  # a law returning 1e30 N m
    {"robot.radius": 1e6},
    {"initial.position": [1e9, 0.0]},
    {"robot.inertia": [1e-9, 1e-9, 1e-9]},
])
@pytest.mark.parametrize("model", ["paper", "rolling"])
def test_the_idealized_models_stop_on_stiff_inputs_instead_of_hanging(tmp_path, changes, model):
    """Each of these ran for more than 8 minutes without progress for 1 s simulated; MuJoCo
    diverges or runs in under a second."""
    import time
    import warnings

    from spherebot_mj.errors import DivergenceError, SpherebotWarning

    if changes.get("controller.law") == "stiff":
        (tmp_path / "stiff.py").write_text("def law(x, y, R, w):\n    return 1e30, 0.0, 0.0\n")
        changes = {"controller.law": f"{tmp_path / 'stiff.py'}:law"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        s = scenario.load("paper-a").replace(**{**changes, "simulation.duration": 1.0})
    import signal

    def hung(*_):
        raise TimeoutError("the idealized model ran for 120 s of CPU time on 1 s simulated")

    start = time.process_time()  # CPU time of this process: not the machine's load
    signal.signal(signal.SIGPROF, hung)
    signal.setitimer(signal.ITIMER_PROF, 120.0)  # a hang fails this test, instead of the suite
    try:
        try:
            ideal.simulate(s, model)  # it may run (the rolling model at r = 1e6: see below) ...
        except DivergenceError as exc:  # ... or stop, in one line, at its bound on work
            assert f"the {model} model diverged by t = " in str(exc) and "\n" not in str(exc)
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0.0)
        signal.signal(signal.SIGPROF, signal.SIG_DFL)
    assert time.process_time() - start < 30  # the work is bounded (about a second here)


def test_a_law_that_keeps_state_is_refused_before_it_runs(tmp_path):
    spec = law_file(tmp_path, "state", 0)
    s = scenario_with(spec, "rolling")
    with pytest.raises(LawError, match="not a pure function of its arguments"):
        ideal.simulate(s, "rolling")


def test_no_nan_torque_is_recorded_for_a_run_that_passed():
    tr = ideal.simulate(scenario.load("paper-a").replace(**{"simulation.duration": 2.0}), "rolling")
    assert np.isfinite(tr.torque).all() and math.isfinite(float(tr.extras["mu_required"].max()))


def test_a_huge_ball_rolls_in_the_rolling_model_as_in_mujoco():
    """At r = 1e6 m the rolling model's solve cancelled (1 - mr2 n.D^-1 n with mr2 >> J) and the
    solver crawled; it now follows MuJoCo (which ran all along) to 1e-5 m over 1 s."""
    import warnings

    from spherebot_mj.errors import SpherebotWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        s = scenario.load("paper-a").replace(**{"robot.radius": 1e6, "simulation.duration": 1.0})
    a, b = ideal.simulate(s, "rolling"), closed_loop.simulate(s)
    assert np.abs(a.position[:, :2] - b.position[:, :2]).max() < 1e-4


def test_a_compiled_law_failing_at_the_last_samples_state_is_caught(tmp_path):
    """The status was read after steps only: a law failing in the final forward (or an RK4
    sample's) passed with a recorded torque of 0."""
    base = scenario.load("paper-a").replace(**{"simulation.duration": 0.5,
                                               "simulation.integrator": "implicitfast"})
    probe = base.replace(**{"controller.law": law_file(tmp_path, "raise", 99.0)})
    final_x = float(closed_loop.simulate(probe).position[-1, 0])
    spec = law_file(tmp_path, "raise", final_x - 1e-12)  # fails exactly at the final state
    s = base.replace(**{"controller.law": spec})
    with pytest.raises(LawError, match="raised ValueError: the law gave up at t = 0.5000 s"):
        closed_loop.simulate(s)
    res = engine.simulate_batch([s])
    assert res.law_failed == [True] and "at t = 0.5000 s" in res.diverged[0]


def test_validate_fails_when_the_law_fails_in_any_run_of_its_study(tmp_path):
    from spherebot_mj.validation import analysis, study

    (tmp_path / "light.py").write_text(
        "def f(x, y, R, w, mass):\n    if mass < 3.0:\n        raise ValueError('too light')\n"
        "    return -w[0], -w[1], -w[2]\n")
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.5,
                                            "controller.law": f"{tmp_path / 'light.py'}:f",
                                            "checks.required": ["no_warnings"]})
    study.execute([s], tmp_path / "out", study.Options(masses=(1.0,), timesteps=(), integrators=()),
                  log=lambda _l: None)
    a = analysis.analyze(tmp_path / "out")
    check = next(c for c in a["checks"] if c["check"] == "law_answered")
    assert not a["passed"] and not check["holds"] and "too light" in check["detail"]


@pytest.mark.parametrize("model", ["paper", "rolling"])
def test_a_wheel_that_diverges_is_the_models_divergence_not_the_laws_failure(model, recwarn):
    """A wheel at 1e9 rad/s (accepted, with a warning) used to end in numpy's overflow warnings
    and "law 'paper' returned (nan, nan, nan)": the solver had fed the law a NaN state. The
    body-torque path said the model diverged; so does this one now, and nothing else."""
    import warnings

    from spherebot_mj.errors import DivergenceError, SpherebotWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        s = scenario.load("wheels-paper-a").replace(**{"initial.wheel_speeds": [1e9, 0.0, 0.0],
                                                       "simulation.duration": 1.0})
    with pytest.raises(DivergenceError, match=f"the {model} model diverged by t = .*the state is beyond"):
        ideal.simulate(s, model)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


@pytest.mark.parametrize("model", ["paper", "rolling"])
def test_an_idealized_runs_partial_keeps_every_sample_before_the_law_failed(tmp_path, model):
    """The samples of the solver's step that failed used to be dropped (e.g. 83 kept where the
    run reaches 105 samples before x = 4.1). Oracle: the same law without its failure, run to the
    end: the partial is its samples before the first beyond x = 4.1 (the law's limit), alike
    within the solver's tolerances."""
    spec = law_file(tmp_path, "raise", 4.1)
    partial = run(scenario_with(spec, model), model)[1]
    whole = ideal.simulate(scenario_with(law_file(tmp_path, "raise", 99.0), model), model)
    first_beyond = int(np.argmax(whole.position[:, 0] > 4.1))
    assert first_beyond > 10
    assert len(partial) == first_beyond
    assert np.allclose(partial.position, whole.position[:first_beyond], atol=1e-6)
    assert np.isfinite(partial.torque).all()  # every kept sample's law answered
