"""validation/studies.py: the gaps between two runs, and the numerics study's reference."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spherebot_mj import scenario
from spherebot_mj.sim import ideal
from spherebot_mj.validation import studies


class _Run(SimpleNamespace):
    def __len__(self):
        return len(self.position)


def test_gaps_are_the_distance_the_rotation_angle_and_the_rate_difference():
    """b is a turned by 10 degrees about a random axis, moved by (0.3, 0.4) (and 1 m up, which a
    gap on the floor ignores) and spun 0.2 rad/s faster, and one sample longer: the gaps are 0.5 m,
    10 degrees and 0.2 rad/s at every sample of the shorter."""
    rng = np.random.default_rng(0)
    n = 7
    R = Rotation.random(n, random_state=1).as_matrix()
    axis = rng.normal(size=3)
    turn = Rotation.from_rotvec(np.radians(10) * axis / np.linalg.norm(axis)).as_matrix()
    w = rng.normal(size=(n, 3))
    a = _Run(position=rng.normal(size=(n, 3)), rotation=R, angular_velocity=w)
    b = _Run(position=np.vstack([a.position + [0.3, 0.4, 1.0], np.zeros(3)]),
             rotation=np.vstack([R @ turn, R[:1]]), angular_velocity=np.vstack([w + [0, 0.2, 0], w[:1]]))
    g = studies.gaps(a, b)
    names = ("position", "attitude_deg", "angular_velocity")
    assert {k: v.shape for k, v in g.items()} == dict.fromkeys(names, (n,))
    np.testing.assert_allclose(g["position"], 0.5, rtol=1e-12)
    np.testing.assert_allclose(g["attitude_deg"], 10.0, rtol=1e-9)
    np.testing.assert_allclose(g["angular_velocity"], 0.2, rtol=1e-12)
    assert studies.max_gaps(a, a) == {f"max_{k}": 0.0 for k in names}


@pytest.fixture(scope="module")
def runs():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 2.0})
    slower = s.replace(**{"controller.kp": 2.0})
    return s, ideal.simulate(s, "rolling"), ideal.simulate(slower, "rolling")


def test_the_numerics_reference_is_the_finest_rk4_run_and_a_failed_run_breaks_independence(runs):
    s, tr, other = runs
    def rec(key, integrator, timestep):
        return {"group": "numerics", "scenario": s.name, "key": key,
                "params": {"integrator": integrator, "timestep": timestep}}
    manifest = {"runs": [rec("a", "rk4", 0.002), rec("b", "rk4", 0.0005), rec("c", "euler", 0.0001),
                         {"group": "mass", "scenario": s.name, "key": "d", "params": {"mass": 8.0}}]}
    main = {"mujoco": tr}
    out = studies.numerics(s, main, {"a": tr, "b": other, "c": tr}, manifest)
    assert out["reference"] == {"integrator": "rk4", "timestep": 0.0005}  # not euler's finer step
    rows = {(r["integrator"], r["timestep"]): r for r in out["rows"]}
    order = [(r["integrator"], r["timestep"]) for r in out["rows"]]
    assert order == sorted(rows, key=lambda k: (k[0], -k[1]))
    assert rows[("rk4", 0.0005)]["max_position_diff"] == 0.0
    assert rows[("rk4", 0.002)]["max_position_diff"] > 0.01  # the other gains' run, 2 s in
    assert len(out["rows"]) == 4  # the scenario's own setting, and three; not the mass run
    failed = studies.numerics(s, main, {"a": tr, "b": other}, manifest)
    assert [r["status"] for r in failed["rows"]].count("failed") == 1 and not failed["verdicts_independent"]


def test_the_mass_study_has_a_row_per_mass_with_the_scenarios_own_mass(runs):
    s, tr, _ = runs
    manifest = {"runs": [{"group": "mass", "scenario": s.name, "params": {"mass": 8.0}}]}
    rows = studies.mass_study(s, {"mujoco": tr, "rolling": tr, "paper": tr}, {}, manifest)
    assert [r["mass"] for r in rows] == [s.robot.mass, 8.0]
    assert rows[0]["mujoco-paper_max_position"] == 0.0 and "mujoco-paper_max_position" not in rows[1]
    assert rows[1]["mr2_over_J1"] == pytest.approx(8.0 * s.robot.radius ** 2 / min(s.robot.inertia))
