"""The batch's health (sim/batch_health.py): who stops, when, and with which reason, on a
stand-in for ``mujoco.batch`` (its errors and warning counters are set by hand)."""

from types import SimpleNamespace

import numpy as np

from spherebot_mj.sim.batch_health import BatchHealth


class _Batch:
    """What the health reads of a ``mujoco.batch.Batch``: a robot's error, its warning counters."""

    def __init__(self, robots):
        self.warnings = np.zeros((robots, 8), int)
        self.messages = {}

    def error(self, j):
        return self.messages.get(j, "")

    def get_data(self, j, scratch):
        return SimpleNamespace(warning=SimpleNamespace(number=self.warnings[j]))


def _health(robots=4):
    batch = _Batch(robots)
    simtime, qpos = np.full(robots, 0.5), np.zeros((robots, 7))
    return BatchHealth(batch, simtime=simtime, qpos=qpos, scratch=None), batch, simtime, qpos


def test_a_reset_clock_and_a_state_not_finite_stop_their_robots_only():
    health, _, simtime, qpos = _health()
    simtime[1] = 0.0  # MuJoCo reset it: its clock restarted
    qpos[2, 0] = np.nan
    health.check(0.5, 0.5, warnings=False)
    assert health.active.tolist() == [True, False, False, True]
    assert health.diverged[1].startswith("diverged by t = 0.5000 s (MuJoCo reset the simulation")
    assert health.diverged[2] == "diverged at t = 0.5000 s (the state is not finite)"
    assert health.diverged[0] is None and health.diverged[3] is None
    assert health.ids.tolist() == [0, 3]  # the next step's robots
    assert not health.law_failed.any()


def test_warnings_are_read_only_when_asked():
    health, batch, _, _ = _health()
    batch.warnings[3, 0] = 2
    health.check(0.5, 0.5, warnings=False)
    assert health.active.all() and health.ids is None
    health.check(0.5, 1.0, warnings=True)
    assert health.active.tolist() == [True, True, True, False]
    assert "MuJoCo warning mjWARN_INERTIA" in health.diverged[3]


def test_the_first_reason_stays():
    """A robot whose law failed is not then reported as diverged: it stopped already."""
    health, _, simtime, _ = _health()
    health.fail(np.array([0]), "the law raised", law=True)
    simtime[0] = 0.0
    health.check(0.5, 0.5, warnings=False)
    assert health.diverged[0] == "the law raised"
    assert health.law_failed.tolist() == [True, False, False, False]


def test_errors_take_each_robots_own_message():
    health, batch, _, _ = _health()
    batch.messages[2] = "mj_step: bad qacc"

    class _Error(Exception):  # as mujoco.batch.SimulationError: the robots' ids, one message
        ids = [1, 2]

    health.errors(_Error("batch: robot 1: Nan in qvel"), 0.25, by=True)
    assert health.diverged[1] == "diverged by t = 0.2500 s (robot 1: Nan in qvel)"
    assert health.diverged[2] == "diverged by t = 0.2500 s (mj_step: bad qacc)"
    assert health.ids.tolist() == [0, 3]
