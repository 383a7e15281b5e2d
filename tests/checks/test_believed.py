"""The claims as the robot believes them: the truth's formulas and verdicts on the belief, so a
belief equal to the truth gives the truth's verdicts, and a belief off by more than a tolerance
flips the verdict it should."""

import dataclasses

import numpy as np

from spherebot_mj.checks import believed, claims
from spherebot_mj.sim import closed_loop

from ..conftest import quiet


def with_belief(tr, position, rotation, w):
    return dataclasses.replace(tr, extras={**tr.extras, "belief_position": position,
                                           "belief_rotation": rotation, "belief_angular_velocity": w})


def test_a_belief_equal_to_the_truth_gives_the_truths_verdicts():
    tr = closed_loop.simulate(quiet("los-a", **{"simulation.duration": 2.0,
                                                "checks.position_tolerance": 4.8}))
    same = with_belief(tr, tr.position[:, :2].copy(), tr.rotation.copy(), tr.angular_velocity.copy())
    got = believed.claims(same)
    for c in ("position", "spin", "line_of_sight"):
        truth = claims.check(tr, c)
        assert got[c] == (truth.holds, truth.value)
        assert np.array_equal(believed.errors(same)[c], claims.error_series(tr, c)[0])
    assert got["position"][0]  # the wide tolerance: it holds, so the next test can flip it


def test_a_robot_that_believes_it_is_home_believes_the_position_claim():
    tr = closed_loop.simulate(quiet("los-a", **{"simulation.duration": 2.0}))
    home = with_belief(tr, np.zeros((len(tr), 2)), tr.rotation, tr.angular_velocity)
    assert believed.claims(home)["position"] == (True, 0.0)
    assert not claims.check(tr, "position").holds  # the truth: 5 m away
    away = with_belief(tr, np.full((len(tr), 2), 0.01), tr.rotation, tr.angular_velocity)
    assert not believed.claims(away)["position"][0]  # sqrt(2) cm > the 1 cm tolerance
