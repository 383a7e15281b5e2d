"""The batch's contact diagnostics off the plane, computed inside mj_step by the compiled sensor
callback (sim/contact_sensor.py): the single run's, bit for bit, on every integrator and on both
controller paths; once a sample, when asked; and out of the way of other models and of another
sensor callback."""

from __future__ import annotations

import copy
import gc

import mujoco
import numba
import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj.sim import contact_sensor, engine, shaped_diagnostics
from spherebot_mj.sim import model as M

WET = [[1.0, -5.0, 3.5, 5.0, 0.05]]  # a slippery strip across the bumps: the friction set inside the steps


def _pair(name, **change):
    """The scenario and another robot beside it in one batch (the bumps keep clear of the start,
    so on bumps the other starts where the first does, turned)."""
    s = sb.load_scenario(name, **{"simulation.duration": 5.0, **change})  # (change may say otherwise)
    if s.bumps:
        a = 0.7
        turned = [[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]
        return s, [s, s.replace(**{"initial.rotation": turned})]
    return s, [s, s.replace(**{"initial.position": [0.5, -0.4]})]


@pytest.mark.parametrize(("name", "change", "compiled"), [
    ("rough-los-a", {}, None),  # RK4: a forward at each sample
    ("rough-los-a", {"simulation.integrator": "implicitfast", "ground.patches": WET}, None),  # captured
    ("rough-los-a", {"simulation.integrator": "euler"}, None),  # (the sill: tests/test_floor.py)
    ("rough-los-a", {"simulation.integrator": "implicitfast"}, False),  # the numpy controller: stepped
    # one step a sample
    ("rough-los-a", {"simulation.integrator": "implicitfast", "simulation.sample_rate": 1000.0}, None),
    ("imu-fix-los-a", {"simulation.integrator": "implicitfast", "ground.roughness_amplitude": 0.02}, None),
    ("imu-fix-los-a", {"ground.roughness_amplitude": 0.02}, False),  # the estimator in Python, RK4
])
def test_the_batch_reads_the_single_runs_contacts_bit_for_bit(name, change, compiled):
    """Two robots over the bumps: every contact metric of each is its single run's to the last
    bit (before the sensor the friction use and the normal force came from a second forward,
    whose solver started elsewhere: on rough-los-a over 12 s up to 3e-4 and 7e-4 N apart with the
    compiled controller, 0.49 and 0.06 N with the numpy one), on every integrator, with the
    compiled and the numpy controller, at one step a sample, and with the law on the estimate
    (compiled, and in Python); and the runs met what they test (several contacts, slip)."""
    _, scs = _pair(name, **change)
    batch = engine.simulate_batch(scs, record=True, use_compiled=compiled)
    met = many = False
    for j, s in enumerate(scs):
        single = sb.simulate(s, model="mujoco")
        x = single.extras
        np.testing.assert_array_equal(batch.qpos[j, :, :3], single.position)
        np.testing.assert_array_equal(batch.slip_speed[j], x["slip_speed"])
        np.testing.assert_array_equal(batch.friction_utilization[j], x["friction_utilization"])
        np.testing.assert_array_equal(batch.penetration[j], x["penetration"])
        np.testing.assert_array_equal(batch.normal_force_over_weight[j],
                                      x["normal_force"] / (s.robot.mass * s.simulation.gravity))
        met |= np.nanmax(x["slip_speed"]) > 0.01
        many |= bool((x["contact_count"] > 1).any())
    assert met and many


@numba.cfunc(numba.types.void(numba.types.voidptr, numba.types.voidptr, numba.types.int32))
def _theirs(m, d, stage):  # another library's sensor callback
    pass


def _forwarded(scs, monkeypatch):
    """The batch with the sensor refused: a forward of each robot at its samples."""
    with monkeypatch.context() as mp:
        mp.setattr(contact_sensor, "usable", lambda *_a: False)
        return engine.simulate_batch(scs, record=True)


def test_with_another_sensor_callback_the_batch_forwards_each_robot_and_leaves_it_installed(monkeypatch):
    """Where other code holds mjcb_sensor the batch does not install its own: it forwards each
    robot at its samples, as before the sensor (the same numbers as with the sensor refused), the
    trajectories are unchanged, and the other callback is still there afterwards."""
    _, scs = _pair("rough-los-a", **{"simulation.integrator": "implicitfast"})
    ours = engine.simulate_batch(scs, record=True)
    mujoco.set_mjcb_sensor(_theirs.ctypes)
    try:
        with contact_sensor.installed() as installed:
            assert not installed
        other = engine.simulate_batch(scs, record=True)
        assert mujoco.get_mjcb_sensor() is not None
    finally:
        mujoco.set_mjcb_sensor(None)
    refused = _forwarded(scs, monkeypatch)
    for k in ("qpos", "friction_utilization", "slip_speed", "penetration", "normal_force_over_weight"):
        np.testing.assert_array_equal(getattr(other, k), getattr(refused, k), err_msg=k)
    np.testing.assert_array_equal(other.qpos, ours.qpos)
    np.testing.assert_array_equal(other.slip_speed, ours.slip_speed)
    np.testing.assert_allclose(other.friction_utilization, ours.friction_utilization, atol=1e-3)
    assert not np.array_equal(other.friction_utilization, ours.friction_utilization, equal_nan=True)


def test_a_sensor_callback_set_mid_run_hands_the_rest_of_the_samples_to_the_forward(monkeypatch):
    """Other code that takes the mjcb_sensor slot while the batch runs (here, at its first
    progress report) leaves its questions unanswered: from then on each robot is forwarded at
    its samples, so the batch's metrics are the sensor's before and the forward's after, never
    zeros or a sample's stale numbers, and the slot is left as the other code set it."""
    _, scs = _pair("rough-los-a", **{"simulation.integrator": "implicitfast"})
    ours = engine.simulate_batch(scs, record=True)
    forwarded = _forwarded(scs, monkeypatch)
    when = []

    def take(t):
        if not when:
            when.append(t)
            mujoco.set_mjcb_sensor(_theirs.ctypes)

    try:
        mixed = engine.simulate_batch(scs, record=True, progress=take)
        assert mujoco.get_mjcb_sensor() is not None
    finally:
        mujoco.set_mjcb_sensor(None)
    i = int(np.searchsorted(scs[0].sample_times, when[0] - 1e-9))  # the first sample after it
    np.testing.assert_array_equal(mixed.qpos, ours.qpos)
    for k in ("friction_utilization", "penetration", "normal_force_over_weight"):
        np.testing.assert_array_equal(getattr(mixed, k)[:, :i], getattr(ours, k)[:, :i], err_msg=k)
        np.testing.assert_array_equal(getattr(mixed, k)[:, i:], getattr(forwarded, k)[:, i:], err_msg=k)
    assert not np.array_equal(forwarded.friction_utilization[:, i:], ours.friction_utilization[:, i:])


def _rolling(s, *, sensor=True):
    m = contact_sensor.compile_model(s) if sensor else M.compile_model(s)
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = M.initial_state(s, m)
    d.qvel[0], d.qvel[4] = 0.4, 0.4 / s.robot.radius  # rolling along x, onto the sill
    return m, d


def test_it_answers_once_when_asked_and_only_while_its_table_is_alive():
    """Asked, the next step's forward writes the diagnostics of the state stepped from (the
    compiled probe's at the derived fields that step left) and clears the question; later steps
    leave them. Once the tables are gone the model points nowhere, and a copy of it made before,
    which still points at their array, does not write into it when it is handed to the next."""
    s = sb.load_scenario("sill-paper-a", **{"simulation.integrator": "implicitfast"})
    m, d = _rolling(s)
    tables = contact_sensor.Tables([m])
    probe_out = np.zeros((1, shaped_diagnostics.NOUT))
    probe = shaped_diagnostics.probe(m, d, probe_out, body=m.body(M.BODY).id)
    with contact_sensor.installed() as installed:
        assert installed
        mujoco.mj_step(m, d, nstep=200)
        assert not tables.answers().any()  # never asked: never computed
        for _ in range(3):
            v = d.qvel.copy()
            tables.ask()
            mujoco.mj_step(m, d)
            probe(v, 0)
            assert tables.words[0, 0] == 0.0
            np.testing.assert_array_equal(tables.answers()[0], probe_out[0])
            kept = tables.answers().copy()
            mujoco.mj_step(m, d, nstep=5)
            np.testing.assert_array_equal(tables.answers(), kept)
        assert kept[0, 5] >= 1 and kept[0, 0] > 0  # it stood on the floor: a contact, a normal force
        words, twin = contact_sensor.table(m), copy.copy(m)  # a copy keeps the old address and key
        del tables
        gc.collect()
        assert words.view(np.uint64)[contact_sensor.BUF] == 0
        mujoco.mj_step(m, d, nstep=5)
        other, do = _rolling(s)
        again = contact_sensor.Tables([other])  # the array given back, handed on
        assert again.words.ctypes.data == contact_sensor.table(twin).view(np.uint64)[contact_sensor.BUF]
        again.ask()
        mujoco.mj_step(twin, mujoco.MjData(twin), nstep=3)  # not its key: no answer
        assert again.unanswered().all() and not again.answers().any()
        mujoco.mj_step(other, do)
        assert not again.unanswered().any() and again.answers()[0, 5] >= 1
    assert mujoco.get_mjcb_sensor() is None


def test_other_models_and_their_user_sensors_are_left_alone():
    """The callback is process-wide while installed: a user's model with a user sensor and
    numeric fields of its own (one the table's size, another marker) steps as without it, its
    sensor and fields untouched; a spherebot model built without the sensor (MuJoCo does not call
    the callback for it) and a model whose table is another batch's (its key) are not answered;
    nested blocks share the hook, the last one out removes it."""
    size = contact_sensor.SIZE
    xml = f"""<mujoco><custom><numeric name="a" data="1 2"/><numeric name="b" size="{size}"/></custom>
      <worldbody><geom type="plane" size="5 5 .1"/><body pos="0 0 .3"><freejoint/>
      <geom type="sphere" size=".2"/></body></worldbody>
      <sensor><user name="theirs" dim="2" needstage="acc" datatype="real"/></sensor></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    m.numeric_data[2:] = np.arange(size)  # the table's size, not its marker
    fields = m.numeric_data.copy()
    d0, d1 = mujoco.MjData(m), mujoco.MjData(m)
    s = sb.load_scenario("sill-paper-a")
    plain, dp = _rolling(s, sensor=False)
    before = mujoco.MjData(plain)
    before.qpos[:], before.qvel[:] = dp.qpos, dp.qvel
    mine, dm = _rolling(s)
    stranger = contact_sensor.Tables([mine])
    stranger.words[:, contact_sensor.ROW_KEY] += 1.0  # the row now belongs to another batch
    mujoco.mj_step(m, d0, nstep=300)
    mujoco.mj_step(plain, before, nstep=300)
    with contact_sensor.installed(), contact_sensor.installed():
        mujoco.mj_step(m, d1, nstep=300)
        mujoco.mj_step(plain, dp, nstep=300)
        stranger.ask()
        mujoco.mj_step(mine, dm, nstep=3)
        assert mujoco.get_mjcb_sensor() is not None
    assert mujoco.get_mjcb_sensor() is None
    np.testing.assert_array_equal(d1.qpos, d0.qpos)
    np.testing.assert_array_equal(d1.sensordata, d0.sensordata)
    np.testing.assert_array_equal(m.numeric_data, fields)
    np.testing.assert_array_equal(dp.qpos, before.qpos)
    assert stranger.unanswered().all() and not stranger.answers().any()
    assert not contact_sensor.has(plain) and not contact_sensor.fill(plain)
    with pytest.raises(ValueError, match="contact_sensor.compile_model"):
        contact_sensor.Tables([plain])
