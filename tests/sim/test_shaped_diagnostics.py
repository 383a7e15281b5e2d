"""The contact diagnostics of robots on shaped ground, compiled (sim/shaped_diagnostics.py):
those of diagnostics.contact_diagnostics after a Python mj_forward, bit for bit, and the
batch over bumps gives today's numbers."""

from __future__ import annotations

import mujoco
import numpy as np

import spherebot_mj as sb
from spherebot_mj.control import compiled
from spherebot_mj.sim import contact_sensor, diagnostics, engine, patches, shaped_diagnostics
from spherebot_mj.sim import model as M
from spherebot_mj.sim.hook import control_hook


def test_the_compiled_diagnostics_are_pythons_at_every_state_of_a_run():
    """Over bumps in a patch (the friction under the ball set before each forward), at every
    sample of a 12 s run that climbs them: the six diagnostics (forces, friction use, slip,
    depth, contacts) of the compiled block equal those of mj_forward and contact_diagnostics in
    Python, NaN where off the floor included; and the run met the bumps (several contacts, slip)."""
    s = sb.load_scenario("rough-los-a", **{"simulation.duration": 12.0,
                                            "ground.patches": [[1.0, -5.0, 3.5, 5.0, 0.05]]})
    tr = sb.simulate(s, model="mujoco")
    q, v = tr.extras["qpos"], tr.extras["qvel"]
    m, m2 = M.compile_model(s), M.compile_model(s)
    f, f2 = patches.FloorFriction([m], [s]), patches.FloorFriction([m2], [s])
    d, d2 = mujoco.MjData(m), mujoco.MjData(m2)
    with control_hook(compiled.callback(s.law)):
        want = []
        for b in range(len(q)):
            d.qpos[:], d.qvel[:] = q[b], v[b]
            f.apply(d.qpos)
            mujoco.mj_forward(m, d)
            want.append(diagnostics.contact_diagnostics(m, d, s.contact.friction, d.qvel))
        got = shaped_diagnostics.diagnose(m2, d2, q, v, body=m2.body(M.BODY).id)
        fallback = shaped_diagnostics.block(m2, d2, f2, q[:50], v[:50])
    np.testing.assert_array_equal(got, np.array(want))
    np.testing.assert_array_equal(fallback, got[:50])
    assert (tr.extras["contact_count"] > 1).any() and np.nanmax(got[:, 3]) > 0.01


def test_a_batch_over_bumps_is_todays_bit_for_bit(monkeypatch):
    """Where the contact sensor cannot run (sim/contact_sensor.py), the batch of two robots over
    the sill and the bumps forwards each at its samples: every metric equal with the compiled
    diagnostics and with a Python forward per robot and sample."""
    monkeypatch.setattr(contact_sensor, "usable", lambda *_a: False)
    for name in ("sill-paper-a", "rough-los-a"):
        s = sb.load_scenario(name, **{"simulation.duration": 6.0, "simulation.integrator": "implicitfast"})
        scs = [s, s.replace(**{"initial.position": [1.0, -0.5]})]
        new = engine.simulate_batch(scs, record=True)

        def python(*_a, **_k):
            raise RuntimeError("the Python path")

        with monkeypatch.context() as mp:
            mp.setattr(shaped_diagnostics, "diagnose", python)
            old = engine.simulate_batch(scs, record=True)
        for k in ("qpos", "friction_utilization", "slip_speed", "penetration", "normal_force_over_weight"):
            np.testing.assert_array_equal(getattr(new, k), getattr(old, k))
        assert np.nanmax(new.slip_speed) > 0.01


def test_the_single_runs_compiled_probe_is_the_python_probe_bit_for_bit(monkeypatch):
    """The single run records its contact diagnostics through the compiled probe; with it
    refused (the Python ContactProbe, as before) every recorded array is the same to the last
    bit: on the plane, a patch (RK4), an obstacle, bumps, and through the wheels; and the runs
    touched what they test (slip on the strip, several contacts on the bumps)."""
    cases = {"paper-a": {}, "patch-paper-a": {"simulation.integrator": "rk4"}, "sill-paper-a": {},
             "rough-los-a": {}, "wheels-los-a": {}}
    for name, change in cases.items():
        s = sb.load_scenario(name, **{"simulation.duration": 4.0, **change})
        new = sb.simulate(s, model="mujoco")
        with monkeypatch.context() as mp:
            mp.setattr(shaped_diagnostics, "probe", lambda *a, **k: None)
            old = sb.simulate(s, model="mujoco")
        assert set(new.extras) == set(old.extras), name
        for key in new.extras:
            np.testing.assert_array_equal(new.extras[key], old.extras[key], err_msg=f"{name}: {key}")
        np.testing.assert_array_equal(new.torque, old.torque)
        if name == "patch-paper-a":
            assert np.nanmax(new.extras["slip_speed"]) > 0.01
        if name == "rough-los-a":
            assert (new.extras["contact_count"] > 1).any()
