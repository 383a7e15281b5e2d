"""Contact diagnostics at a state: resting, airborne and sliding balls."""

import mujoco
import numpy as np

from spherebot_mj import scenario
from spherebot_mj.sim import diagnostics, model


def ball(z_offset=0.0, qvel=(0, 0, 0, 0, 0, 0)):
    s = scenario.load("paper-a")
    m = model.compile_model(s)
    d = mujoco.MjData(m)
    q0, _ = model.initial_state(s, m)  # resting height: settled under gravity
    d.qpos[:] = q0
    d.qpos[2] += z_offset
    d.qvel[:] = qvel
    mujoco.mj_forward(m, d)
    return s, m, d


def test_a_resting_ball_carries_its_weight_without_friction():
    s, m, d = ball()
    fn, ft, util, slip, depth, count = diagnostics.contact_diagnostics(m, d, s.contact.friction)
    assert count == 1 and depth > 0
    weight = s.robot.mass * s.simulation.gravity
    assert abs(fn - weight) < 1e-3 * weight  # settled: the contact holds the weight
    assert ft < 1e-6 * weight and util < 1e-6 and slip < 1e-12


def test_a_ball_rolling_without_slip_has_no_slip_though_it_moves():
    """Not at rest (where slip 0 proves nothing): v = l w x e3 for a spin about x and y."""
    s, m, d = ball()
    lever = d.qpos[2] - d.contact[0].pos[2]
    w = np.array([0.7, -1.3, 0.4])  # world frame
    v = lever * np.cross(w, [0.0, 0.0, 1.0])
    R = d.xmat[m.body(model.BODY).id].reshape(3, 3)  # paper-a starts tilted: body != world
    d.qvel[:] = [*v, *(R.T @ w)]  # qvel holds the body-frame angular velocity
    mujoco.mj_forward(m, d)
    *_, slip, _, count = diagnostics.contact_diagnostics(m, d, s.contact.friction)
    assert count == 1 and np.linalg.norm(v) > 0.5 and slip < 1e-12
    d.qvel[0] += 0.01  # and 1 cm/s more than rolling is a 1 cm/s slip
    mujoco.mj_forward(m, d)
    assert abs(diagnostics.contact_diagnostics(m, d, s.contact.friction)[3] - 0.01) < 1e-9


def test_an_airborne_ball_has_no_contact_and_undefined_slip():
    s, m, d = ball(z_offset=0.1)
    fn, ft, util, slip, depth, count = diagnostics.contact_diagnostics(m, d, s.contact.friction)
    assert count == 0 and fn == 0.0 and np.isnan(util) and np.isnan(slip)


def test_a_sliding_ball_slips_at_its_speed_and_uses_all_its_friction():
    s, m, d = ball(qvel=(1.0, 0, 0, 0, 0, 0))  # translating, not spinning
    fn, ft, util, slip, depth, count = diagnostics.contact_diagnostics(m, d, s.contact.friction)
    assert count == 1 and abs(slip - 1.0) < 1e-9
    assert util > 0.95  # kinetic friction: on the cone's edge (soft contact: just inside it)
