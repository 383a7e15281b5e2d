"""Trajectory files: NPZ without pickles, JSON sidecar, exact round trip."""

import json

import numpy as np

from spherebot_mj import scenario
from spherebot_mj.sim import ideal
from spherebot_mj.sim.trajectory import Trajectory


def test_round_trip_without_pickles(tmp_path):
    s = scenario.load("paper-b").replace(**{"simulation.duration": 2.0})
    tr = ideal.simulate(s, "rolling")
    path = tr.save(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as z:
        assert {"t", "position", "rotation", "angular_velocity", "torque", "mu_required"} <= set(z.files)
        assert z["rotation"].shape == (201, 3, 3)
    back = Trajectory.load(path)
    assert back.model == "rolling" and back.scenario == s
    for key in Trajectory.CORE:
        assert np.array_equal(getattr(back, key), getattr(tr, key))
    assert np.array_equal(back.extras["mu_required"], tr.extras["mu_required"])
    meta = json.loads((tmp_path / "run.json").read_text())
    assert meta["model"] == "rolling" and meta["units"]["t"] == "s"
    assert "mujoco" in meta["versions"] and meta["scenario"]["name"] == "paper-b"


def test_truncated():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 1.0})
    tr = ideal.simulate(s, "paper")
    part = tr.truncated(10)
    assert len(part) == 10 and part.extras["angular_acceleration"].shape == (10, 3)
