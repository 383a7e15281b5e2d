"""Friction patches inside mj_step (sim/ground_step.py): the compiled contact filter sets the
friction under the ball at each step's first collision, so the loops step whole intervals; the
runs are those of the Python path, which sets it before every step, bit for bit."""

from __future__ import annotations

import contextlib

import mujoco
import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj.sim import engine, ground_step, patches
from spherebot_mj.sim import model as M


@contextlib.contextmanager
def _python_path(self):  # FloorFriction.stepping as it was: apply() before every step
    yield False


def _single(s):
    tr = sb.simulate(s, model="mujoco")
    return [tr.extras["qpos"], tr.extras["qvel"], tr.torque,
            *(tr.extras[k] for k in ("normal_force", "tangential_force", "friction_utilization",
                                     "slip_speed", "penetration", "contact_count"))]


def _batch(scs):
    r = engine.simulate_batch(scs, record=True)
    return [r.qpos, r.qvel, r.friction_utilization, r.slip_speed, r.penetration, r.normal_force_over_weight]


@pytest.mark.parametrize("integrator", ["implicitfast", "rk4"])
def test_a_run_on_patches_is_the_python_paths_bit_for_bit(integrator, monkeypatch):
    """The single run and the batch (two robots, one of them starting on the strip) on the filter
    against the same with the friction set in Python before each step: every recorded array
    equal; and the patch changed the run (it slides there), so the filter did set it."""
    s = sb.load_scenario("patch-paper-a", **{"simulation.duration": 3.0, "simulation.integrator": integrator})
    scs = [s, s.replace(**{"initial.position": [2.0, 0.5]})]
    new_single, new_batch = _single(s), _batch(scs)
    with monkeypatch.context() as mp:
        mp.setattr(patches.FloorFriction, "stepping", _python_path)
        old_single, old_batch = _single(s), _batch(scs)
    for a, b in zip(new_single + new_batch, old_single + old_batch):
        np.testing.assert_array_equal(a, b)
    plain = _single(s.replace(**{"ground.patches": []}))
    assert not np.array_equal(plain[0], new_single[0])
    assert mujoco.get_mjcb_contactfilter() is None  # installed only while a run steps


def test_the_filter_is_the_bitmask_and_sets_the_friction_once_a_step():
    """On a model of the floor with a patch under the ball: mj_step with the filter installed and
    the table released makes contacts of the patch's friction, and the pairs MuJoCo keeps are its
    own filter's (contype against conaffinity); held, the friction stays where it was; another
    model (no table) is filtered as MuJoCo does."""
    s = sb.load_scenario("paper-a", **{"ground.patches": [[-1.0, -1.0, 1.0, 1.0, 0.05]],
                                       "ground.obstacles": [[3.0, 0.0, 0.2, 2.0, 0.05, 0.0]]})
    m = M.compile_model(s)
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = M.initial_state(s, m)
    d.qpos[0:2] = 0.0  # on the patch
    f = patches.FloorFriction([m], [s])
    floor = m.geom(M.FLOOR).id
    assert f.tables and m.geom_friction[floor, 0] == 1.0
    with f.stepping() as inside:
        assert inside
        mujoco.mj_step(m, d, nstep=3)
    assert m.geom_friction[floor, 0] == 0.05
    assert d.ncon and all(d.contact[i].friction[0] == 0.05 for i in range(d.ncon))
    d.qpos[0] = 2.0  # off the patch, held: no step sets it
    with ground_step.installed():
        mujoco.mj_forward(m, d)
    assert m.geom_friction[floor, 0] == 0.05
    with f.stepping():
        mujoco.mj_step(m, d)
    assert m.geom_friction[floor, 0] == 1.0
    plain = M.compile_model(sb.load_scenario("sill-paper-a"))  # no patches, no table
    dp = mujoco.MjData(plain)
    mujoco.mj_forward(plain, dp)
    want = [(c.geom1, c.geom2) for c in dp.contact]
    with ground_step.installed():
        mujoco.mj_forward(plain, dp)
    assert [(c.geom1, c.geom2) for c in dp.contact] == want and want


def test_another_contact_filter_keeps_the_python_path():
    """A contact filter installed by other code is left alone: the loops set the friction in
    Python before each step, with the same results."""
    s = sb.load_scenario("patch-paper-a", **{"simulation.duration": 1.0})
    m = M.compile_model(s)
    f = patches.FloorFriction([m], [s])
    def theirs(m, d, g1, g2):
        return 0

    mujoco.set_mjcb_contactfilter(theirs)
    try:
        with f.stepping() as inside:
            assert not inside
        assert mujoco.get_mjcb_contactfilter() is theirs
    finally:
        mujoco.set_mjcb_contactfilter(None)


def test_the_batchs_forwarded_samples_read_the_friction_under_the_ball():
    """RK4 (and every run's last sample) records from a forward at the sample's state, outside
    the steps, where the filter is held: the batch sets the friction under each ball first, as
    the single run does. A robot starting on the wet strip (friction 0.05) then uses at most its
    friction at every sample (it measured 3.05 at the first, read with the dry floor's 1.0)."""
    s = sb.load_scenario("patch-paper-a", **{"simulation.duration": 1.0, "simulation.integrator": "rk4"})
    on_strip = s.replace(**{"initial.position": [2.0, 0.5]})  # the strip: 1.5 <= x < 3
    r = engine.simulate_batch([s, on_strip])
    assert np.nanmax(r.friction_utilization) <= 1.0 + 1e-6
    single = sb.simulate(on_strip, model="mujoco")
    assert single.extras["friction_utilization"][0] <= 1.0 + 1e-6


def test_a_filter_installed_by_other_code_mid_run_is_left_alone_and_the_friction_still_set():
    """Installed at a run's first stepping call, the filter stays for the run; if other code
    sets a contact filter of its own meanwhile, the next calls step on the Python path (the
    friction still set, before each step), and the run's end leaves that filter in place."""
    s = sb.load_scenario("patch-paper-a", **{"simulation.duration": 1.0})
    m = M.compile_model(s)
    f = patches.FloorFriction([m], [s])
    with f.stepping() as inside:
        assert inside and mujoco.get_mjcb_contactfilter() is ground_step.compiled_filter()

    def theirs(m, d, g1, g2):
        return 0

    mujoco.set_mjcb_contactfilter(theirs)
    try:
        with f.stepping() as inside:
            assert not inside  # the caller applies the friction itself
        del f  # the run's end: its session collected
        import gc

        gc.collect()
        assert mujoco.get_mjcb_contactfilter() is theirs
    finally:
        mujoco.set_mjcb_contactfilter(None)
