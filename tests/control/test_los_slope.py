"""The line-of-sight law on a slope it believes: on a level floor it is the line-of-sight law,
bit for bit; on a slope, in any direction, it holds the target with Z_b and the spin along the
normal (gravity's moment fed forward, no integral action), and misses the vertical claims by
exactly the closed forms' least (|s| sin(alpha) and alpha)."""

import math
import warnings

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj import ground, measures
from spherebot_mj.control.los import los_law
from spherebot_mj.control.los_slope import los_slope
from spherebot_mj.errors import SpherebotWarning

SLOPE = {"ground.slope_deg": 5.0, "ground.slope_azimuth_deg": 30.0, "controller.law": "los-slope"}


def test_on_a_level_floor_it_is_the_line_of_sight_law():
    rng = np.random.default_rng(0)
    for _ in range(50):
        x, y = rng.normal(size=2) * 3
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        from scipy.spatial.transform import Rotation

        R = tuple(Rotation.from_quat(q).as_matrix().ravel())
        w = tuple(rng.normal(size=3))
        a = los_law(x, y, R, w, 0.4, 4.0, 0.3, 0.4, 0.5)
        b = los_slope(x, y, R, w, 0.4, 4.0, 0.3, 0.4, 0.5, 0.0, 0.0, 9.81)
        assert [float(v) for v in b] == [float(v) for v in a]  # bit for bit (up to signed zeros)
    tr_a = sb.simulate(sb.load_scenario("los-a", **{"simulation.duration": 5.0}), model="mujoco")
    s_b = sb.load_scenario("los-a", **{"simulation.duration": 5.0, "controller.law": "los-slope"})
    tr_b = sb.simulate(s_b, model="mujoco")
    np.testing.assert_array_equal(tr_b.position, tr_a.position)


@pytest.fixture(scope="module")
def on_a_slope():
    s = sb.load_scenario("slope-los-a", **SLOPE)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpherebotWarning)  # compiled: no fallback to Python
        runs = {m: sb.simulate(s, model=m) for m in ("rolling", "mujoco")}
    return s, runs


def _ends(s, tr):
    n = np.array(s.ground.normal)
    R, w = tr.rotation[-1], tr.angular_velocity[-1]
    return {"position": float(measures.position_error(tr.position[-1:, :2], n)[0]),
            "tilt_from_normal": float(measures.normal_tilt_deg(R, n)),
            "tilt_from_vertical": float(measures.los_tilt_deg(R)),
            "spin_about_normal": float(np.linalg.norm(R @ w - n)),
            "spin_about_vertical": float(measures.spin_error(R, w, 1.0)),
            "speed": float(np.linalg.norm(tr.position[-1, :2] - tr.position[-2, :2]) / (tr.t[-1] - tr.t[-2]))}


def test_on_a_slope_it_holds_the_target_along_the_normal(on_a_slope):
    """5 degrees falling towards 30 degrees, 60 s: the rolling model to 1e-6 (the law's
    arithmetic is exact there); MuJoCo within 1 mm and 0.01 degrees, creeping at under 1e-5 m/s
    (its soft friction under a static load). The plain line-of-sight law ends 0.15 m off."""
    s, runs = on_a_slope
    alpha = math.radians(5.0)
    for model, (pos, tilt, spin, creep) in {"rolling": (1e-6, 1e-4, 1e-6, 1e-6),
                                            "mujoco": (1e-3, 1e-2, 1e-4, 1e-5)}.items():
        e = _ends(s, runs[model])
        assert e["position"] < pos and e["tilt_from_normal"] < tilt and e["spin_about_normal"] < spin
        assert e["speed"] < creep
        # the vertical claims miss by |s n - s e3| = 2 |s| sin(alpha / 2) (the least at rest is
        # |s| sin(alpha), spinning at s cos(alpha)) and by alpha
        assert e["spin_about_vertical"] == pytest.approx(2 * math.sin(alpha / 2), rel=1e-3)
        assert e["tilt_from_vertical"] == pytest.approx(5.0, abs=0.01)
    level_law = {k: v for k, v in SLOPE.items() if k != "controller.law"}
    plain = sb.simulate(sb.load_scenario("slope-los-a", **level_law), model="rolling")
    assert _ends(s, plain)["position"] > 0.1


def test_it_pays_gravity_s_moment():
    """At rest at the target with Z_b along the normal and w = s n, the line-of-sight part asks
    for no torque, and the law's torque is m g r R^T (n x e3): gravity's moment, reversed."""
    n = np.array(ground.normal(5.0, 30.0))
    # R with its third column n (Z_b along the normal), spinning at s = 1 about it
    R = np.array(ground.quat(n))
    from spherebot_mj import so3

    Rm = so3.quat_to_matrix(R)
    w = Rm.T @ n
    tau = np.array(los_slope(0.0, 0.0, tuple(Rm.ravel()), tuple(w), 0.4, 4.0, 0.3, 0.4, 0.5, n[0], n[1],
                             9.81))
    expected = -ground.gravity_moment(Rm, n, 4.0 * 9.81 * 0.4)
    np.testing.assert_allclose(tau, expected + np.cross(w, np.array([0.3, 0.4, 0.5]) * w), atol=1e-9)


def test_a_wrong_belief_of_the_slope_is_given_by_its_keys():
    """controller.slope_deg and controller.slope_azimuth_deg are the law's belief, by default the
    floor's: believing 4 deg on a 5 deg slope (falling towards 120 deg) is the wrapper law that
    believes it, bit for bit, and costs the target 2.9 cm (the feedforward's error left as an
    offset); 100 deg instead of 120 costs 5.0 cm, level ground 14.7 cm; the right belief nothing."""
    from tests import laws

    s = sb.load_scenario("slope-los-a", **{**SLOPE, "ground.slope_azimuth_deg": 120.0})
    n = np.array(s.ground.normal)

    def miss(**over):
        tr = sb.simulate(s.replace(**over), model="rolling")
        return tr, float(measures.position_error(tr.position[-1:, :2], n)[0])

    assert s.replace(**{"controller.slope_deg": 5.0}).law_values == s.law_values  # the default: the floor's
    four, cost = miss(**{"controller.slope_deg": 4.0})
    wrapper, _ = miss(**{"controller.law": laws.spec("los_slope_believing")})
    np.testing.assert_array_equal(four.position, wrapper.position)
    assert cost == pytest.approx(0.029, abs=1e-3)
    assert miss(**{"controller.slope_azimuth_deg": 100.0})[1] == pytest.approx(0.050, abs=1e-3)
    assert miss(**{"controller.slope_deg": 0.0})[1] == pytest.approx(0.147, abs=1e-3)
    assert miss()[1] < 1e-6
    with pytest.raises(sb.ScenarioError, match="controller.slope_deg = 90"):
        s.replace(**{"controller.slope_deg": 90.0})


def test_the_belief_of_the_slope_reaches_every_path():
    """The batched engine (sweeps) and MuJoCo's single run take the believed slope alike: bit for
    bit with implicitfast, and a believed 4 deg is not the floor's 5 deg."""
    from spherebot_mj.sim import engine

    s = sb.load_scenario("slope-los-a", **{**SLOPE, "simulation.duration": 5.0,
                                           "simulation.integrator": "implicitfast"})
    wrong = s.replace(**{"controller.slope_deg": 4.0, "controller.slope_azimuth_deg": 20.0})
    batch = engine.simulate_batch([s, wrong], record=True)
    single = sb.simulate(wrong, model="mujoco")
    np.testing.assert_array_equal(batch.qpos[1, :, :3], single.position)
    assert np.abs(batch.qpos[1, -1, :2] - batch.qpos[0, -1, :2]).max() > 1e-3
