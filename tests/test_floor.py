"""Friction patches and obstacles ([ground] patches, obstacles): the scenario's rules, the tiled
floor, MuJoCo against the closed forms (sliding on a patch, tipping over a step), the artefact
of a patch's edges bounded, and the validate analysis' verdicts against the closed forms."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj import ground, heightfield
from spherebot_mj.errors import ScenarioError
from spherebot_mj.sim import model as M
from spherebot_mj.sim.patches import FloorFriction

# a near-uniform ball (Assumption 1 kept: J1 < J2 < J3) so that a torque about a horizontal axis
# rolls it along a straight line; I ~ 0.4 kg m^2, m r^2 = 0.64
BALL = {"robot.inertia": [0.399, 0.4, 0.401]}


def _scenario(**over):
    return sb.load_scenario("paper-a", **{**BALL, **over})


@pytest.mark.parametrize("over, words", [
    ({"ground.patches": [[1, 0, 0, 1, 0.1]]}, "x_min < x_max"),
    ({"ground.patches": [[0, 0, 1, 1, 0.0]]}, "must be > 0"),
    ({"ground.patches": [[0, 0, 2, 2, 0.1], [1, 1, 3, 3, 0.2]]}, "overlaps ground.patches[0]"),
    ({"ground.patches": [[0, 0, 1, 1]]}, "vectors of 5 numbers"),
    ({"ground.obstacles": [[0, 0, 1, 1, -0.1, 0]]}, "must be > 0"),
    ({"ground.patches": [[0, 0, 1, 1, 0.1]], "ground.slope_deg": 3.0}, "level floor"),
    ({"ground.obstacles": [[4.1, 3.0, 1, 1, 0.05, 0]]}, "inside ground.obstacles[0]"),
    ({"ground.pathes": []}, "did you mean 'patches'"),
    ({"ground.patches": [[0, 0, 1, "1", 0.1]]}, "must be a number"),
])
def test_bad_ground_is_one_line(over, words):
    with pytest.raises(ScenarioError) as err:
        sb.load_scenario("paper-a", **over)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_bad_ground_from_the_command_line_exits_2(tmp_path, capsys):
    from spherebot_mj.cli.main import main

    f = tmp_path / "bad.toml"
    f.write_text('[ground]\npatches = [[0, 0, 2, 2, 0.1], [1, 1, 3, 3, 0.2]]\n')
    assert main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "overlaps" in err and "Traceback" not in err


def test_the_friction_under_a_point():
    patches = ((-2.0, -1.0, 0.5, 1.0, 0.1), (0.5, -1.0, 2.0, 0.0, 0.3), (3.0, 2.0, 4.0, 5.0, 0.05))
    pts = [[0.0, 0.0], [1.0, -0.5], [3.5, 3.0], [9.0, 9.0], [0.5, -1.0], [2.0, -0.5]]
    got = ground.friction_at(pts, patches, 1.0)
    assert got.tolist() == [0.1, 0.3, 0.05, 1.0, 0.3, 1.0]  # a patch holds its lower edges
    assert [ground.friction_under(x, y, patches, 1.0) for x, y in pts] == got.tolist()


def _push(s, torque_world, seconds, *, v0=0.0, at=None):
    """Run MuJoCo's model of ``s`` with a constant world-frame torque on the shell (set as body
    torques each step); returns t, centre (x, y, z), centre velocity, spatial angular velocity.
    ``at``: move the resting ball there first (x, y; m), at rest."""
    m = M.compile_model(s)
    d = mujoco.MjData(m)
    q, v = M.initial_state(s, m)
    d.qpos[:], d.qvel[:] = q, v
    floor = FloorFriction([m], [s])
    if at is not None:
        d.qpos[:2] = at
    mujoco.mj_forward(m, d)
    if v0:
        lever = d.qpos[2] - d.contact[0].pos[2]
        d.qvel[0] = v0
        d.qvel[3:6] = d.xmat[1].reshape(3, 3).T @ [0.0, v0 / lever, 0.0]
    out = []
    for _ in range(int(round(seconds / m.opt.timestep))):
        R = d.xmat[1].reshape(3, 3)
        d.ctrl[:3] = R.T @ np.asarray(torque_world)
        floor.apply(d.qpos)
        mujoco.mj_step(m, d)
        out.append((d.time, *d.qpos[:3], *d.qvel[:3], *(R @ d.qvel[3:6])))
    a = np.array(out)
    return a[:, 0], a[:, 1:4], a[:, 4:7], a[:, 7:10]


def test_a_torque_rolls_the_ball_on_the_floor_and_slides_it_on_a_patch():
    """tau = 2 N m about +y: rolling needs a = r tau / (I + m r^2) = 0.769 m/s^2, friction
    a / g = 0.078. On a patch of 0.05 it slides: a = mu g, and r w' - a = r (tau - mu m g r) / I
    - mu g is the rate the slip grows (0.725 m/s^2)."""
    tau, mu_p = 2.0, 0.05
    start = {"initial.position": [0.0, 0.0]}
    s_floor = _scenario(**start)
    s_patch = _scenario(**start, **{"ground.patches": [[-5.0, -5.0, 5.0, 5.0, mu_p]]})
    r, m, inertia, g = 0.4, 4.0, 0.4, 9.81
    for s, slides in ((s_floor, False), (s_patch, True)):
        t, p, v, w = _push(s, [0.0, tau, 0.0], 1.0)
        late = t > 0.2  # after the contact's take-up (10 time constants)
        acc = np.polyfit(t[late], v[late, 0], 1)[0]
        slip = v[:, 0] - r * w[:, 1]
        slip_rate = np.polyfit(t[late], slip[late], 1)[0]
        if slides:
            assert acc == pytest.approx(mu_p * g, rel=0.02)
            assert -slip_rate == pytest.approx(r * (tau - mu_p * m * g * r) / inertia - mu_p * g, rel=0.02)
        else:
            assert acc == pytest.approx(r * tau / (inertia + m * r * r), rel=0.02)  # lever r less 0.2 mm
            assert abs(slip[late]).max() < 1e-3


def test_a_patch_has_no_seam_and_switches_the_friction_at_its_edge():
    """The floor stays one plane whose friction is set under the ball: a patch of the floor's own
    friction changes nothing, bit for bit; rolling across a slippery one with no torque (it needs
    no friction) keeps the speed, slow or fast (a tiled floor's seams bounced a ball at 0.03 m/s);
    pushed into one, the ball rolls up to its edge and slides from there on."""
    strip = [[0.0, -5.0, 0.5, 5.0]]
    for v0 in (0.03, 1.0):
        start = {"initial.position": [-0.3 * v0 / 0.03 if v0 < 1 else -1.0, 0.3]}
        seconds = 30.0 if v0 < 1 else 2.0
        plane = _push(_scenario(**start), [0, 0, 0], seconds, v0=v0)
        same = _push(_scenario(**start, **{"ground.patches": [[*strip[0], 1.0]]}), [0, 0, 0], seconds, v0=v0)
        np.testing.assert_array_equal(same[1], plane[1])
        wet = _push(_scenario(**start, **{"ground.patches": [[*strip[0], 0.05]]}), [0, 0, 0], seconds, v0=v0)
        assert wet[1][-1, 0] > 0.5  # it crossed the strip
        assert abs(wet[2][-1, 0] - plane[2][-1, 0]) < 1e-6 + 1e-4 * v0
    t, p, v, w = _push(_scenario(**{"initial.position": [-0.3, 0.0],
                                    "ground.patches": [[0.0, -5.0, 5.0, 5.0, 0.05]]}), [0.0, 2.0, 0.0], 1.5)
    slip = np.abs(v[:, 0] - 0.4 * w[:, 1])
    before, after = (p[:, 0] > -0.25) & (p[:, 0] < -0.002), p[:, 0] > 0.05
    assert before.any() and after.any()
    assert slip[before].max() < 1e-3 < 0.02 < slip[after].max()


def test_a_step_is_climbed_above_the_closed_form_torque_and_not_below():
    """A ball at rest against a 5 cm step (1 mm clear) under a constant torque: below
    m g r sin(theta) (cos theta = (r - h) / r) it stays, above it climbs onto the step. With
    friction 0.7 tan(theta), too little for the edge alone to carry the ball, it spins against
    the edge even at 1.5 times that torque (at 0.9 tan(theta) the floor's push and the ball's
    speed get it over: tan(theta) is the static bound, not a sharp one)."""
    r, h, mgr = 0.4, 0.05, 4.0 * 9.81 * 0.4
    need = ground.climb_torque(h, r, mgr)
    assert need == pytest.approx(mgr * math.sqrt(1 - (0.35 / 0.4) ** 2))
    reach = math.sqrt(r * r - (r - h) ** 2)
    step = [[1.0 + 2.5, 0.0, 5.0, 5.0, h, 0.0]]  # its face at x = 1
    s = _scenario(**{"initial.position": [1.0 - reach - 1e-3, 0.0], "ground.obstacles": step})
    grip = ground.climb_friction(h, r)
    assert grip == pytest.approx(math.tan(math.acos(0.875)))
    slippery = s.replace(**{"contact.friction": 0.7 * grip})
    for case, factor, climbs in ((s, 0.9, False), (s, 1.1, True), (slippery, 1.5, False)):
        t, p, v, w = _push(case, [0.0, factor * need, 0.0], 3.0)
        rose = p[:, 2].max() - p[0, 2]
        if climbs:
            assert rose > 0.9 * h and p[-1, 0] > 1.0
        elif case is s:  # pressed against the edge, it stays put
            assert rose < 0.002 and p[:, 0].max() < 1.0 - reach + 0.002
        else:  # the edge slips: it rises a little, spinning, and never gets onto the step
            assert rose < 0.5 * h and p[-1, 0] < 1.0 - 0.5 * reach
    assert ground.climb_torque(0.4, r, mgr) == math.inf


def test_mjx_refuses_real_ground():
    from spherebot_mj.sim import mjx_engine

    with pytest.raises(mjx_engine.EngineError, match="patches, obstacles and bumps"):
        mjx_engine.check_supported(sb.load_scenario("patch-paper-a"))


@pytest.mark.parametrize("name", ["sill-paper-a", "rough-los-a"])
def test_batched_runs_over_obstacles_and_bumps_are_the_single_runs(name):
    """Off the plane the batched engine reads each robot's contacts where the single run does,
    in the forward of the sample's first step (sim/contact_sensor.py): the same trajectory, slip,
    friction use and penetration, bit for bit."""
    from spherebot_mj.sim import engine

    s = sb.load_scenario(name, **{"simulation.duration": 12.0})
    single = sb.simulate(s, model="mujoco")
    batch = engine.simulate_batch([s], record=True)
    np.testing.assert_array_equal(batch.qpos[0, :, :3], single.position)
    np.testing.assert_array_equal(batch.slip_speed[0], single.extras["slip_speed"])
    assert np.nanmax(single.extras["slip_speed"]) > 0.01  # it met the sill or the bumps
    np.testing.assert_array_equal(batch.friction_utilization[0], single.extras["friction_utilization"])
    np.testing.assert_array_equal(batch.penetration[0], single.extras["penetration"])


def test_batched_runs_on_a_patch_are_the_single_runs():
    """The batched engine sets the friction under each robot before every step as the single run
    does: the same trajectory, bit for bit; its friction use (from the accelerations, the friction
    under the centre) is the single run's (contact forces, each contact's friction) within 1 %."""
    from spherebot_mj.sim import engine

    s = sb.load_scenario("patch-paper-a", **{"simulation.duration": 3.0})
    single = sb.simulate(s, model="mujoco")
    batch = engine.simulate_batch([s], record=True)
    np.testing.assert_array_equal(batch.qpos[0, :, :3], single.position)
    a, b = single.extras["friction_utilization"], batch.friction_utilization[0]
    xy = single.position[:, :2]
    assert np.nanmax(a[(xy[:, 0] > 1.5) & (xy[:, 0] < 3.0)]) > 0.99  # it slides there, to the full
    np.testing.assert_allclose(b, a, rtol=0.01, atol=2e-3)


def test_a_wet_patch_wets_what_stands_on_it():
    """The friction under the ball is set on the floor and on every bump, obstacle and height field
    too: on top of a bump in a patch of 0.05 every contact has 0.05 (the bump once kept the floor's
    1.0); off the patch the floor's; and the batched engine gives the single run's trajectory over
    bumps in a patch, bit for bit."""
    from spherebot_mj.sim import engine

    for over in ({"ground.roughness_amplitude": 0.02, "ground.roughness_seed": 1},
                 {"ground.obstacles": [[2.0, 0.0, 0.1, 8.0, 0.02, 0.0]]}):
        s = _scenario(**over, **{"ground.patches": [[-6.0, -6.0, 6.0, 6.0, 0.05]]})
        m = M.compile_model(s)
        d = mujoco.MjData(m)
        top = (*s.bumps[0][:2], s.bumps[0][2]) if s.bumps else (2.0, 0.0, 0.02)
        for where, mu in ((top, 0.05), ((8.0, 0.0, 0.0), 1.0)):  # on top of it; off the patch
            d.qpos[:7] = [where[0], where[1], where[2] + 0.3996, 1.0, 0.0, 0.0, 0.0]
            FloorFriction([m], [s]).apply(d.qpos)
            mujoco.mj_forward(m, d)
            met = {m.geom(g).name for i in range(d.ncon) for g in (d.contact[i].geom1, d.contact[i].geom2)}
            assert met - {"shell", "floor"} if mu < 1 else met == {"shell", "floor"}
            assert d.ncon and all(d.contact[i].friction[0] == mu for i in range(d.ncon))
    s = sb.load_scenario("rough-los-a", **{"simulation.duration": 12.0,
                                            "ground.patches": [[1.0, -5.0, 3.5, 5.0, 0.05]]})
    single = sb.simulate(s, model="mujoco")
    batch = engine.simulate_batch([s], record=True)
    np.testing.assert_array_equal(batch.qpos[0, :, :3], single.position)
    plain = sb.simulate(s.replace(**{"ground.patches": []}), model="mujoco")
    assert not np.array_equal(plain.position, single.position)  # the patch changed the run


def test_wheels_keep_their_momentum_on_a_patch():
    """Friction acts at the contact point, patch or not: the momentum about it stays the wheels'
    (the check holds on a floor with a strip as on the plain floor)."""
    from spherebot_mj.checks import wheels

    strip = [[2.5, -5, 3.6, 5, 0.05]]
    s = sb.load_scenario("wheels-los-a", **{"simulation.duration": 25.0, "ground.patches": strip})
    tr = sb.simulate(s, model="mujoco")
    assert (tr.position[:, 0] < 3.6).any()  # it went onto the strip
    c = wheels.assess(tr)["checks"]["momentum"]
    assert c["holds"], c["detail"]


@pytest.fixture(scope="module")
def floor_study(tmp_path_factory):
    """validate's analysis of three built-ins, shortened to where they cross the strip or sill."""
    from spherebot_mj.validation import floor

    out = {}
    for name, seconds in (("patch-paper-a", 4.0), ("patch-los-a", 14.0), ("sill-wheels-los-a", 60.0)):
        s = sb.load_scenario(name, **{"simulation.duration": seconds})
        main = {m: sb.simulate(s, model=m) for m in ("rolling", "mujoco")}
        out[name] = floor.floor(s, main)
    return out


def test_the_report_says_where_a_patch_must_slip(floor_study):
    """The closed form (the friction the rolling model needs there, against the patch's) agrees
    with MuJoCo: the paper's law needs 0.14 on a strip of 0.05 and slides (hundreds of mm/s);
    the line-of-sight law needs 0.024 and rolls inside it below the 1 mm/s slip tolerance."""
    paper = floor_study["patch-paper-a"]["patches"][0]
    los = floor_study["patch-los-a"]["patches"][0]
    assert paper["slip_predicted"] and paper["rolling_needs"] > 0.05
    assert paper["peak_slip_over"] > 0.1 and paper["peak_use_over"] > 0.99
    assert not los["slip_predicted"] and los["rolling_needs"] < 0.05
    assert los["peak_slip_over"] < 1e-3 and los["peak_slip_elsewhere"] < 1e-3
    assert los["peak_use_over"] == pytest.approx(los["rolling_needs"] / 0.05, rel=0.05)


def test_the_report_says_wheels_cannot_lift_the_ball_over_a_sill(floor_study):
    """0.5 N m motors on the body axes give the shell at most sqrt(3) 0.5 = 0.87 N m; a 2 cm sill
    takes 4.9 N m from rest: the ball does not climb it, the plain floor's models converge."""
    fl = floor_study["sill-wheels-los-a"]
    sill = fl["obstacles"][0]
    assert sill["most_torque"] == pytest.approx(math.sqrt(3) * 0.5)
    assert sill["climb_torque"] == pytest.approx(4.9, abs=0.05)
    assert sill["climb_friction"] == pytest.approx(0.329, abs=1e-3) and sill["edge_holds"]
    assert sill["can_push_over"] is False and sill["crossed"] is False
    assert fl["models"]["mujoco"]["position_error"] > 1.0 > 1e-3 > fl["models"]["rolling"]["position_error"]


@pytest.mark.parametrize("over, words", [
    ({"ground.roughness_amplitude": -0.01}, "must be >= 0"),
    ({"ground.roughness_amplitude": 0.3}, "taller than a bump is wide"),
    ({"ground.roughness_amplitude": 0.005, "ground.roughness_wavelength": 0.05, "ground.roughness_extent": 1},
     "finer than the solver"),
    ({"ground.roughness_amplitude": 0.01, "ground.roughness_wavelength": 0.1, "ground.roughness_extent": 60},
     "at most 10000"),
    ({"ground.roughness_amplitude": 1e-6}, "lost in the contact's softness"),
    ({"ground.roughness_amplitude": 0.01, "ground.roughness_extent": 0.4}, "holds no bump"),
])
def test_bad_roughness_is_one_line(over, words):
    with pytest.raises(ScenarioError) as err:
        sb.load_scenario("paper-a", **over)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_bumps_are_smooth_caps_of_their_height_clear_of_the_start():
    """Each bump is a spherical cap standing h out of the floor (a ray from above meets it at h),
    its footprint radius a quarter of the wavelength, no two overlapping; the same seed gives
    the same bumps; none touches the ball at its start."""
    rough = {"ground.roughness_amplitude": 0.03, "ground.roughness_wavelength": 0.8,
             "ground.roughness_seed": 4, "ground.roughness_extent": 3.0}
    every = _scenario(**rough).ground.bumps()
    rough["initial.position"] = list(every[20][:2])  # the start on a bump: that one goes
    s = _scenario(**rough)
    other = _scenario(**{**rough, "ground.roughness_seed": 5}).ground.bumps()
    assert every == _scenario(**rough).ground.bumps() != other
    assert len(every) == 7 * 7  # floor(6 / 0.8) = 7 a side, centred on the origin, within the square
    b = np.array(every)
    assert (np.abs(b[:, :2]) + 0.2 <= 3.0).all() and abs(b[:, :2].mean()) < 0.2
    kept = np.array(s.bumps)
    assert every[20] not in s.bumps and len(kept) < len(every)
    for cx, cy in (every[20][:2], (0.0, 0.0)):  # nothing a ball resting at the start or the target touches
        gap = np.hypot(kept[:, 0] - cx, kept[:, 1] - cy)
        assert (gap >= [ground.bump_reach(h, R, 0.4) for h, R in kept[:, 2:]]).all()
    rho = 0.2
    assert (b[:, 2] <= 0.03).all() and (b[:, 2] >= 0.0075).all()
    np.testing.assert_allclose(rho ** 2 + (b[:, 3] - b[:, 2]) ** 2, b[:, 3] ** 2)  # the rim on the floor
    gaps = np.hypot(b[:, None, 0] - b[None, :, 0], b[:, None, 1] - b[None, :, 1]) + 1e9 * np.eye(len(b))
    assert gaps.min() >= 2 * rho - 1e-9
    m = M.compile_model(s)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geomid = np.zeros(1, np.int32)
    for x, y, h, _ in s.bumps[:5]:
        dist = mujoco.mj_ray(m, d, np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geomid)
        assert 1.0 - dist == pytest.approx(h, abs=1e-9) and m.geom(geomid[0]).name.startswith("bump")
    q, v = M.initial_state(s, m)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    c = d.contact[0]
    assert d.ncon == 1 and {m.geom(c.geom1).name, m.geom(c.geom2).name} == {"floor", "shell"}


def test_a_bump_is_climbed_above_the_closed_form_torque_and_not_below():
    """A bump (up to 2 cm high, 0.5 m across): from rest in the crease at its foot, tipping
    over it takes m g r sin(theta), cos(theta) = (r + R - h) / (r + R); 0.9 of it stays, 1.1 climbs
    over the top (measured: the threshold lies between 0.9 and 0.95 of it, the ball's sinking
    into both contacts flattening the crease a little)."""
    r, mgr = 0.4, 4.0 * 9.81 * 0.4
    one = {"ground.roughness_amplitude": 0.02, "ground.roughness_wavelength": 1.0,
           "ground.roughness_extent": 1.0, "ground.roughness_seed": 2}  # four, one a quadrant
    x, y, h, R = _scenario(**one).ground.bumps()[0]
    need = ground.climb_torque(h, r, mgr, R)
    assert need == pytest.approx(mgr * math.sin(math.acos((r + R - h) / (r + R))))
    foot = math.sqrt((R + r) ** 2 - (R + r - h) ** 2)  # the crease, where the ball would touch both
    s = _scenario(**one, **{"initial.position": [x - 2 * foot, y]})  # clear of it, then moved there
    assert (x, y, h, R) in s.bumps
    for factor, climbs in ((0.9, False), (1.1, True)):
        t, p, v, w = _push(s, [0.0, factor * need, 0.0], 4.0, at=(x - foot - 1.5e-3, y))  # 1.5 mm off
        if climbs:
            assert p[:, 0].max() > x + 0.1 and p[:, 2].max() - p[0, 2] > 0.9 * h
        else:  # it rocks into the crease (soft contact) by millimetres, no more (0.95: climbs)
            assert p[:, 0].max() < x - foot + 0.02 and p[:, 2].max() - p[0, 2] < 0.1 * h


def test_the_report_says_what_bumps_cost(tmp_path):
    """On 2 cm bumps the line-of-sight law with body torques converges as on the plain floor; through
    the default wheels (at most 0.87 N m on the shell, against the 2.2 N m the tallest bump takes
    from rest) it does not, while the plain floor's models do."""
    from spherebot_mj.validation import floor

    out = {}
    for name in ("rough-los-a", "rough-wheels-los-a"):
        s = sb.load_scenario(name)
        out[name] = floor.floor(s, {m: sb.simulate(s, model=m) for m in ("rolling", "mujoco")})
    body, wheeled = out["rough-los-a"], out["rough-wheels-los-a"]
    assert body["bumps"]["crossed"] > 0 and body["models"]["mujoco"]["position_error"] < 1e-3
    assert wheeled["bumps"]["can_push_over"] is False and wheeled["bumps"]["climb_torque"] > 2.0
    ends = {m: r["position_error"] for m, r in wheeled["models"].items()}
    assert ends["mujoco"] > 1.0 and ends["rolling"] < 1e-3


def test_bumps_on_a_slope_stand_on_the_plane_along_its_normal():
    """On 5 degrees falling towards 30 degrees each bump is the level one tilted onto the plane:
    a ray along -n from above its foot meets it h above the plane."""
    s = sb.load_scenario("rough-los-a", **{"ground.slope_deg": 5.0, "ground.slope_azimuth_deg": 30.0})
    m = M.compile_model(s)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    n = np.array(s.ground.normal)
    geomid = np.zeros(1, np.int32)
    for x, y, h, _ in s.bumps[::20]:
        foot = np.array([x, y, float(ground.height(x, y, n))])
        dist = mujoco.mj_ray(m, d, foot + n, -n, None, 1, -1, geomid)
        assert 1.0 - dist == pytest.approx(h, abs=1e-7) and m.geom(geomid[0]).name.startswith("bump")


def _ridge(tmp_path, name="ridge.npy", cells=25):
    """A 12 x 12 m field of 0.5 m cells, flat but for a ridge along y at x = 2 m."""
    x = np.linspace(-6, 6, cells)
    X, _ = np.meshgrid(x, x)
    path = tmp_path / name
    np.save(path, np.exp(-((X - 2.0) / 0.6) ** 2))
    return path


@pytest.mark.parametrize("make, over, words", [
    (lambda p: None, {"ground.heightfield": "nope.npy", "ground.heightfield_size": [6, 6, 0.03]},
     "cannot be read"),
    (lambda p: np.save(p / "a.npy", np.zeros(5)), {"ground.heightfield_size": [6, 6, 0.03]}, "2-D array"),
    (lambda p: np.save(p / "a.npy", np.full((5, 5), np.nan)), {"ground.heightfield_size": [6, 6, 0.03]},
     "not finite"),
    (lambda p: np.save(p / "a.npy", np.zeros((101, 101))), {"ground.heightfield_size": [6, 6, 0.03]},
     "finer than MuJoCo's"),
    (lambda p: np.save(p / "a.npy", np.zeros((5, 5))), {}, "needs ground.heightfield_size"),
    (lambda p: np.save(p / "a.npy", np.zeros((5, 5))), {"ground.heightfield_size": [6, 6, 0.03],
                                                         "ground.slope_deg": 2.0}, "not supported"),
    (lambda p: (p / "a.txt").write_text("1 2"),
     {"ground.heightfield": "a.txt", "ground.heightfield_size": [6, 6, 1]}, "give a .npy or a .png"),
])
def test_bad_heightfields_are_one_line(tmp_path, make, over, words):
    make(tmp_path)
    over = {"ground.heightfield": "a.npy", **over}
    over["ground.heightfield"] = str(tmp_path / over["ground.heightfield"])
    with pytest.raises(ScenarioError) as err:
        sb.load_scenario("paper-a", **over)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_heightfield_from_a_file_relative_to_the_scenario(tmp_path):
    """NPY heights and the same as PNG grey levels give one field (to the PNG's 1/255); a relative
    path is the scenario file's folder's; its surface is where the file says; the ball may not
    start on a rise; its flat part, 1 mm below the floor, is never touched (a roll across it is
    the plain floor's, bit for bit); the line-of-sight law crosses a 3 cm ridge and converges."""
    import matplotlib.image

    path = _ridge(tmp_path)
    matplotlib.image.imsave(tmp_path / "ridge.png", np.load(path), cmap="gray", vmin=0, vmax=1)
    np.testing.assert_allclose(heightfield.read(str(tmp_path / "ridge.png")),
                               heightfield.read(str(path)), atol=1 / 255 + 1e-9)
    (tmp_path / "s.toml").write_text('[ground]\nheightfield = "ridge.npy"\nheightfield_size = [6, 6, 0.03]\n'
                                     '[controller]\nlaw = "los"\n[simulation]\nduration = 60.0\n')
    s = sb.load_scenario(str(tmp_path / "s.toml"))
    assert s.ground.heightfield == str(path)
    m = M.compile_model(s)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geomid = np.zeros(1, np.int32)
    for px, py in ((2.0, 0.0), (2.5, -3.0)):
        top = 1.0 - mujoco.mj_ray(m, d, np.array([px, py, 1.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1,
                                  geomid)
        # the field's highest at 3 cm above the floor, its lowest 1 mm below it
        assert top == pytest.approx(0.031 * math.exp(-((px - 2.0) / 0.6) ** 2) - 1e-3, abs=2e-4)
    with pytest.raises(ScenarioError, match="where the field is flat"):
        s.replace(**{"initial.position": [2.0, 1.0]})
    flat = {"ground.heightfield": str(path), "ground.heightfield_size": [6, 6, 0.03],
            "initial.position": [-3.0, 0.3]}
    on_field = _push(_scenario(**flat), [0, 0, 0], 2.0, v0=1.0)
    plane = _push(_scenario(**{"initial.position": [-3.0, 0.3]}), [0, 0, 0], 2.0, v0=1.0)
    np.testing.assert_array_equal(on_field[1], plane[1])
    tr = sb.simulate(s, model="mujoco")
    assert tr.position[:, 2].max() - tr.position[0, 2] > 0.02  # it went over the ridge
    assert np.hypot(*tr.position[-1, :2]) < 1e-3


def _header_only(path, shape, dtype="<f8"):
    """A .npy of ``shape`` whose data is a hole (a sparse file): its header says what it holds."""
    with open(path, "wb") as f:
        np.lib.format.write_array_header_1_0(f, {"descr": dtype, "fortran_order": False, "shape": shape})
        f.truncate(f.tell() + int(np.prod(shape)) * np.dtype(dtype).itemsize)


@pytest.mark.parametrize("shape, size, words", [
    ((4000, 4000), [6, 6, 0.03], "finer than MuJoCo's"),  # 128 MB: once loaded whole, then refused
    ((4000, 4000), [1000, 1000, 0.03], "more than"),  # 128 MB of 0.5 m cells: once accepted
])
def test_a_heightfield_is_judged_by_its_header_before_it_is_loaded(tmp_path, monkeypatch, shape, size, words):
    path = tmp_path / "big.npy"
    _header_only(path, shape)

    def loaded(*_a, **_k):
        raise AssertionError("the height field was loaded before it was checked")

    monkeypatch.setattr(np, "load", loaded)
    with pytest.raises(ScenarioError, match=words) as err:
        sb.load_scenario("paper-a", **{"ground.heightfield": str(path), "ground.heightfield_size": size})
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("content", [b"\x00garbage" * 10, b"\x93NUMPY\x01\x00garbage", b""])
def test_a_file_that_is_not_a_heightfield_is_called_so(tmp_path, content):
    """Not numpy's advice to load it with allow_pickle: the file is not a height field."""
    (tmp_path / "a.npy").write_bytes(content)
    (tmp_path / "b.png").write_bytes(content)
    for name in ("a.npy", "b.png"):
        with pytest.raises(ScenarioError, match="is not a height field") as err:
            sb.load_scenario("paper-a", **{"ground.heightfield": str(tmp_path / name),
                                           "ground.heightfield_size": [6, 6, 0.03]})
        assert "allow_pickle" not in str(err.value) and "\n" not in str(err.value)
    np.save(tmp_path / "o.npy", np.array([[object(), 1], [2, 3]], dtype=object), allow_pickle=True)
    with pytest.raises(ScenarioError, match="is not a height field"):
        sb.load_scenario("paper-a", **{"ground.heightfield": str(tmp_path / "o.npy"),
                                       "ground.heightfield_size": [6, 6, 0.03]})


def test_nothing_may_stand_on_the_target(tmp_path):
    """The ball comes to rest at the origin: an obstacle there, or a height field rising there, would
    make the target unreachable at rest; both are refused, as at the start."""
    with pytest.raises(ScenarioError, match="the target .* inside ground.obstacles\\[0\\]"):
        sb.load_scenario("paper-a", **{"ground.obstacles": [[0.0, 0.0, 0.5, 0.5, 0.1, 0.0]]})
    with pytest.raises(ScenarioError, match="the target .* on ground.heightfield"):
        x = np.linspace(-6, 6, 25)
        X, Y = np.meshgrid(x, x)
        np.save(tmp_path / "hill.npy", np.exp(-(X ** 2 + Y ** 2) / 0.5))
        sb.load_scenario("paper-a", **{"ground.heightfield": str(tmp_path / "hill.npy"),
                                       "ground.heightfield_size": [6, 6, 0.03]})
    sb.load_scenario("paper-a", **{"ground.obstacles": [[1.0, 0.0, 0.1, 0.5, 0.1, 0.0]]})  # beside it: fine
