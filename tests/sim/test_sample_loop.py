"""The single run's compiled sample loop gives the Python loop's run bit for bit: on every
integrator, off the plane, with wheels, and where the law fails or the run diverges (at a
sample's first step or in the rest of it), with the same error and the same partial run."""

import warnings

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import SimulationError, SpherebotWarning
from spherebot_mj.sim import closed_loop, sample_loop

LATE = '''
import math


def late(x, y, R, w, at=4.02, blow=1.0):
    """Rolls the ball along +x; past x = at, a torque that blows the run up (blow > 0) or NaN."""
    if x > at:
        if blow > 0:
            return 1e14, 1e14, 1e14
        return math.nan, 0.0, 0.0
    return 0.5 * R[3], 0.5 * R[4], 0.5 * R[5]
'''


def run_both(s, monkeypatch):
    """(trajectory or partial, error, codes the blocks stopped with) on the compiled loop, then on
    the Python loop; each reports its progress, at the same times."""
    codes = []
    prepare = sample_loop.prepare

    def spy(*args, **kw):
        run = prepare(*args, **kw)
        assert run is not None, "the compiled loop should run here"

        def spied(i0, i1, report_at):
            got = run(i0, i1, report_at)
            codes.append(got[1])
            return got

        return spied

    out = []
    for loop in (spy, lambda *a, **k: None):
        monkeypatch.setattr(sample_loop, "prepare", loop)
        said = []
        try:
            tr, err = closed_loop.simulate(s, progress=said.append), None
        except SimulationError as exc:
            tr, err = exc.partial, str(exc)
        out.append((tr, err, said))
    monkeypatch.undo()
    (a, err_a, said_a), (b, err_b, said_b) = out
    assert err_a == err_b
    assert said_a == said_b  # at the same times: about once a simulated second
    assert [round(t) for t in said_a] == list(range(1, len(said_a) + 1)) and len(said_a) >= int(a.t[-1]) - 1
    assert len(a.t) == len(b.t) > 0
    for name in ("t", "position", "rotation", "angular_velocity", "torque"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert a.extras.keys() == b.extras.keys()
    for name in a.extras:
        assert np.array_equal(a.extras[name], b.extras[name], equal_nan=True), name
    return a, err_a, codes


def quiet(name, **changes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        return scenario.load(name).replace(**changes)


@pytest.mark.parametrize("name, changes", [
    ("paper-a", {"simulation.integrator": "rk4"}),
    ("los-b", {"simulation.integrator": "implicitfast"}),
    ("paper-b", {"simulation.integrator": "euler"}),
    ("paper-a", {"simulation.integrator": "implicitfast", "ground.roughness_amplitude": 0.02}),
    ("wheels-los-a", {"simulation.integrator": "euler"}),
    ("wheels-paper-b", {"simulation.integrator": "rk4"}),  # the motors' work tallied, recorded
    ("patch-paper-a", {"simulation.integrator": "rk4"}),  # across the wet strip (x 1.5-3 m) by 2 s
    ("patch-paper-a", {"simulation.integrator": "implicitfast"}),
])
def test_a_whole_run_is_the_python_loops_bit_for_bit(name, changes, monkeypatch):
    s = quiet(name, **{"simulation.duration": 2.5, **changes})
    tr, err, codes = run_both(s, monkeypatch)
    assert err is None and set(codes) == {sample_loop.DONE} and len(codes) >= 3 and len(tr.t) == s.n_samples
    assert tr.info["compiled_controller"]
    tallied = name.startswith("wheels") and changes["simulation.integrator"] == "rk4"
    assert ("wheel_work" in tr.extras) == tallied
    if name.startswith("patch"):  # on the strip (friction 0.05) the contact slides: it was crossed
        assert np.nanmax(tr.extras["friction_utilization"]) > 0.99 and tr.position[-1, 0] < 1.5


def test_where_the_law_fails_or_the_run_diverges_it_stops_as_the_python_loop_does(tmp_path, monkeypatch):
    """The law turns at x = at, at some step of some sample (about 0.46 s in, within the first
    block, or later, after a progress report): thresholds a step's travel apart meet a
    sample's first step and the rest of it, on RK4 (a forward, then every step) and
    implicitfast (the first step, then the rest)."""
    (tmp_path / "late.py").write_text(LATE)
    seen = set()
    # the wheels' motors clip a torque that would blow the run up: with wheels, NaN only
    for base, integrator, blows in (("paper-a", "rk4", (1.0, 0.0)), ("paper-a", "implicitfast", (1.0, 0.0)),
                                    ("wheels-los-a", "rk4", (0.0,))):
        for blow in blows:
            for at in [4.02 + 0.00013 * j for j in range(6)] + [4.1]:  # 4.1: after a progress report
                s = quiet(base, **{"simulation.duration": 2.0, "simulation.integrator": integrator,
                                        "controller.law": f"{tmp_path / 'late.py'}:late",
                                        "controller.at": at, "controller.blow": blow})
                tr, err, codes = run_both(s, monkeypatch)
                assert err is not None and len(tr.t) < s.n_samples
                assert ("diverged" in err) == (blow > 0)
                assert ("not three finite torques" in err) == (blow == 0)
                seen.update(codes)
    assert {sample_loop.LAW_BEFORE, sample_loop.LAW_AFTER, sample_loop.DIVERGED_FIRST,
            sample_loop.DIVERGED_REST} <= seen, seen


def test_an_error_in_the_progress_report_is_the_callers_and_frees_the_hook():
    s = quiet("paper-a", **{"simulation.duration": 3.0})

    def enough(t):
        if t > 1.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        closed_loop.simulate(s, progress=enough)
    assert len(closed_loop.simulate(s.replace(**{"simulation.duration": 0.5})).t) == 51


def test_on_patches_under_another_contact_filter_the_python_loop_runs_with_the_same_result(monkeypatch):
    """Where other code holds the contact filter, the friction under the ball is set in Python
    before each step: no block runs, and the run is the one without that filter."""
    s = quiet("patch-paper-a", **{"simulation.duration": 2.5, "simulation.integrator": "implicitfast"})
    alone = closed_loop.simulate(s)
    ran = []
    prepare = sample_loop.prepare

    def spy(*args, **kw):
        run = prepare(*args, **kw)
        return lambda *a: ran.append(a) or run(*a)

    monkeypatch.setattr(sample_loop, "prepare", spy)
    mujoco.set_mjcb_contactfilter(lambda m, d, g1, g2: 0)  # collide every pair, as MuJoCo would
    try:
        beside = closed_loop.simulate(s)
    finally:
        mujoco.set_mjcb_contactfilter(None)
    assert ran == []
    assert np.array_equal(alone.extras["qpos"], beside.extras["qpos"])
    assert np.array_equal(alone.extras["friction_utilization"], beside.extras["friction_utilization"],
                          equal_nan=True)
