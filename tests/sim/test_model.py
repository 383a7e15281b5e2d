"""The MJCF model: lint (no MuJoCo warning), names, and the scenario reaching the model."""

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.actuation.body_torque import ACTUATORS
from spherebot_mj.sim import model

S = scenario.load("paper-a")


def test_scene_steps_one_second_with_random_torques_without_warnings():
    m = mujoco.MjModel.from_xml_path(str(model.models_dir() / "scene.xml"))
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    rng = np.random.default_rng(0)
    while d.time < 1.0:
        d.ctrl[:] = rng.uniform(-2.0, 2.0, size=m.nu)
        mujoco.mj_step(m, d)
    assert not d.warning.number.any(), dict(zip([w.name for w in mujoco.mjtWarning], d.warning.number))
    assert np.all(np.isfinite(d.qpos)) and d.qpos[2] > 0.3  # still on the floor, not through it


def test_named_elements_exist():
    m = model.compile_model(S)
    assert m.body("spherebot").id > 0
    for name in ("center", "target"):
        m.site(name)
    for name in ACTUATORS:
        assert m.actuator(name).trntype == mujoco.mjtTrn.mjTRN_SITE
    for name in ("track", "top", "overview"):
        m.camera(name)
    assert m.ncam >= 1


def test_scenario_parameters_reach_the_model():
    s = S.replace(**{
        "robot.radius": 0.3, "robot.mass": 7.0, "robot.inertia": [0.3, 0.35, 0.4],
        "contact.friction": 0.6, "contact.condim": 4, "contact.torsional_friction": 0.01,
        "contact.impratio": 20.0, "contact.cone": "pyramidal",
        "simulation.timestep": 0.002, "simulation.integrator": "implicitfast",
        "actuators.torque_limit": [1.0, 2.0, 3.0], "simulation.sample_rate": 50.0,
        "simulation.solver": "cg", "simulation.iterations": 30, "simulation.noslip_iterations": 5,
    })
    m = model.compile_model(s)
    b, g = m.body("spherebot").id, m.geom("shell").id
    assert m.body_mass[b] == 7.0
    np.testing.assert_array_equal(m.body_inertia[b], [0.3, 0.35, 0.4])
    np.testing.assert_array_equal(m.body_ipos[b], 0.0)
    assert m.geom_size[g, 0] == 0.3
    for geom in ("shell", "floor"):
        np.testing.assert_array_equal(m.geom_friction[m.geom(geom).id], [0.6, 0.01, 0.0])
        assert m.geom_condim[m.geom(geom).id] == 4
    assert m.opt.timestep == 0.002 and m.opt.impratio == 20.0
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert m.opt.solver == mujoco.mjtSolver.mjSOL_CG and m.opt.iterations == 30
    assert m.opt.noslip_iterations == 5
    np.testing.assert_array_equal(m.actuator_ctrlrange, [[-1, 1], [-2, 2], [-3, 3]])
    assert m.actuator_ctrllimited.all()


def test_motors_apply_torque_about_body_axes():
    """Zero gravity, rotated ball at rest: ctrl_i gives w_i' = tau_i / J_i in the body frame."""
    s = S.replace(**{"simulation.gravity": 1e-12})
    m = model.compile_model(s)
    d = mujoco.MjData(m)
    d.qpos[:] = [0, 0, 5.0, *so3.quat_from_matrix(so3.expm([0.3, -0.8, 1.1]))]  # in the air
    for i, J in enumerate(S.robot.inertia):
        d.ctrl[:] = 0.0
        d.ctrl[i] = 1.5
        mujoco.mj_forward(m, d)
        expect = np.zeros(3)
        expect[i] = 1.5 / J
        np.testing.assert_allclose(d.qacc[3:6], expect, atol=1e-9)


def test_written_xml_compiles_to_the_same_model():
    xml = model.to_xml(S)
    m1, m2 = model.compile_model(S), mujoco.MjModel.from_xml_string(xml)
    for f in ("body_mass", "body_inertia", "geom_size", "geom_friction", "actuator_gear"):
        np.testing.assert_array_equal(getattr(m1, f), getattr(m2, f))
    assert m1.opt.integrator == m2.opt.integrator and m1.opt.impratio == m2.opt.impratio


def test_rest_height_slightly_below_radius_and_initial_rolling_velocity():
    s = S.replace(**{"initial.angular_velocity": [0.5, -1.0, 2.0]})
    m = model.compile_model(s)
    qpos, qvel = model.initial_state(s, m)
    pen = s.robot.radius - qpos[2]
    assert 1e-5 < pen < 2e-3  # soft contact: mm-scale, set by solref/solimp and the weight
    R0 = np.array(s.initial.rotation)
    v = np.cross(R0 @ np.array([0.5, -1.0, 2.0]), [0, 0, s.robot.radius])
    np.testing.assert_allclose(qvel[:3], v, rtol=2e-3)  # lever r - penetration/2, not r
    np.testing.assert_allclose(so3.quat_to_matrix(qpos[3:7]), R0, atol=1e-12)


def test_compile_refused_while_a_python_callback_is_installed():
    from spherebot_mj.errors import CallbackError

    mujoco.set_mjcb_control(lambda m, d: None)
    try:
        with pytest.raises(CallbackError, match="compile"):
            model.compile_model(S)
    finally:
        mujoco.set_mjcb_control(None)


def test_written_xml_starts_where_the_scenario_starts_and_says_the_controller_is_not_in_it():
    s = scenario.load("paper-b").replace(**{"initial.position": [-5.0, 2.0],
                                            "initial.angular_velocity": [0.3, -0.2, 1.0]})
    xml = model.to_xml(s)
    assert "The controller (law 'paper') is not in this file" in xml
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(model.START_KEY).id)
    q, v = model.initial_state(s, model.compile_model(s))
    # as MjSpec.to_xml prints numbers: 6 significant digits (5e-7 on a quaternion entry)
    np.testing.assert_allclose(d.qpos, q, atol=1e-6)
    np.testing.assert_allclose(d.qvel, v, atol=1e-6)
    assert d.qpos[0] == -5.0 and d.qvel[3:6].tolist() == [0.3, -0.2, 1.0]


def test_a_small_mass_on_real_ground_settles_without_repeating_its_warning():
    """validate's mass study on a floor with patches (or bumps, or a height field) printed the
    small-mass warning again, raw, with a source line of the package, for every run: settling
    the ball on the plain floor rebuilt the scenario."""
    import warnings

    from spherebot_mj.errors import SpherebotWarning

    with pytest.warns(SpherebotWarning, match="robot.mass = 0.0123 kg is below"):  # said once, here
        s = scenario.load("patch-paper-a").replace(**{"robot.mass": 0.0123})
    m = model.compile_model(s)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpherebotWarning)
        qpos, _ = model.initial_state(s, m)
    assert 0.9 * s.robot.radius < qpos[2] <= s.robot.radius  # it rests on the floor
