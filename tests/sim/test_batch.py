"""The batch contract (sim/batch.py): which scenarios share a batch, and the result's defaults."""

import numpy as np

from spherebot_mj.sim.batch import METRICS, BatchResult, structure_key

from ..conftest import quiet


def test_robots_that_differ_in_their_physics_share_a_batch():
    s = quiet("paper-a")
    assert structure_key(s) == structure_key(s.replace(**{"contact.friction": 0.3, "robot.mass": 5.0,
                                                           "initial.angular_velocity": [0.5, 0.0, -1.0]}))


def test_robots_that_step_differently_do_not():
    s = quiet("paper-a")
    other = "euler" if s.simulation.integrator != "euler" else "rk4"
    for change in ({"simulation.timestep": 0.002}, {"simulation.integrator": other},
                   {"simulation.duration": s.simulation.duration + 1.0}, {"controller.rate": 50.0},
                   {"actuators.kind": "wheels"}):
        assert structure_key(s.replace(**change)) != structure_key(s), change


def test_a_result_without_law_failures_says_none_failed():
    nan = np.full((2, 3), np.nan)
    res = BatchResult(t=np.arange(3.0), qpos=None, qvel=None, final_angular_velocity=np.zeros((2, 3)),
                      diverged=[None, "diverged at t = 1 s"], **{m: nan for m in METRICS})
    assert res.law_failed == [False, False]
