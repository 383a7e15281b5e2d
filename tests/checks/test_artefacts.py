"""Contact artefacts: a wall climbed in MuJoCo is called one, with its reasons; the built-in
ground is not."""

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj import ground
from spherebot_mj.checks import artefacts
from tests import laws

WALL = [[2.7, 0.0, 0.2, 4.0, 0.5, 0.0]]  # 0.5 m tall, taller than the 0.4 m radius


def wall(mu, seconds=2.0, start=1.4):
    return sb.load_scenario("paper-a", **{"controller.law": laws.spec("push"), "ground.obstacles": WALL,
                                          "initial.position": [start, 0.0], "contact.friction": mu,
                                          "simulation.duration": seconds})


@pytest.mark.parametrize("mu", [1.0, 0.5])
def test_a_ball_pushed_into_a_wall_is_an_artefact(mu):
    """20 N m against a wall taller than the radius: a rigid ball stays on the floor (no torque
    tips it over: the climb torque is infinite), MuJoCo's hops (by tens of cm) after sinking
    into the wall's face beyond 2.5 % of r, with forces of tens of m g; the verdict says so."""
    s = wall(mu)
    assert ground.climb_torque(0.5, s.robot.radius, 1.0) == np.inf
    tr = sb.simulate(s, model="mujoco")
    assert tr.position[:, 2].max() - tr.position[0, 2] > 0.05  # the artefact: it left the floor
    a = artefacts.assess(tr)
    assert a["artefact"]
    assert a["max_penetration_over_radius"] > artefacts.PENETRATION_LIMIT
    assert a["max_normal_force_over_weight"] > artefacts.FORCE_LIMIT
    assert "a contact artefact" in artefacts.detail(a) and "into what it met" in artefacts.detail(a)


def test_a_centre_over_a_wall_is_an_artefact():
    """The rule for a ball that ends on top of a wall (MuJoCo's did, in the issue's case): its centre
    over the footprint of an obstacle no lower than the radius is named among the reasons; over a
    step lower than the radius it is not (a ball climbs that)."""
    import dataclasses

    tr = sb.simulate(wall(0.5), model="mujoco")
    on_top = dataclasses.replace(tr, position=tr.position + [1.3, 0.0, 0.5])  # the same run, moved onto it
    assert any("got over ground.obstacles[0]" in r for r in artefacts.assess(on_top)["reasons"])
    assert not any("got over" in r for r in artefacts.assess(tr)["reasons"])
    step = tr.scenario.replace(**{"ground.obstacles": [[2.7, 0, 0.2, 4, 0.1, 0]]})
    low = dataclasses.replace(on_top, scenario=step)
    assert not any("got over" in r for r in artefacts.assess(low)["reasons"])


@pytest.mark.parametrize("name, seconds", [("sill-paper-a", 10.0), ("rough-paper-a", 10.0), ("paper-a", 3.0)])
def test_the_built_in_ground_is_no_artefact(name, seconds):
    """The worst built-in (the paper's law into the 2 cm sill at 2.3 m/s) sinks 8.6e-3 r and pushes
    3.5 m g: well within the limits, which lie three times above."""
    tr = sb.simulate(sb.load_scenario(name, **{"simulation.duration": seconds}), model="mujoco")
    a = artefacts.assess(tr)
    assert not a["artefact"], a["reasons"]
    assert a["max_penetration_over_radius"] < artefacts.PENETRATION_LIMIT / 2.5
    assert a["max_normal_force_over_weight"] < artefacts.FORCE_LIMIT / 2.5
    assert not artefacts.assess(sb.simulate(tr.scenario, model="rolling"))["artefact"]
