"""The claim checker on constructed trajectories whose verdicts are known."""

import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.checks import claims
from spherebot_mj.sim.trajectory import Trajectory


def make(xy_end, tilt_deg, spin_err, name="paper-a", n=1001):
    """A 10 s trajectory that ends at a chosen position, tilt and spin error (constant tail)."""
    s = scenario.load(name).replace(**{"simulation.duration": 10.0})
    t = np.linspace(0, 10, n)
    decay = np.exp(-t)[:, None]
    xy = np.array(xy_end) + (np.array([4.0, 3.0]) - np.array(xy_end)) * decay
    R = np.repeat(so3.expm([np.radians(tilt_deg), 0, 0])[None], n, axis=0)
    spatial = np.array([spin_err, 0.0, 1.0])
    w = np.einsum("nji,j->ni", R, spatial)  # R^T (spin_err, 0, 1)
    return Trajectory(t=t, position=np.column_stack([xy, np.full(n, 0.4)]), rotation=R,
                      angular_velocity=w, torque=np.zeros((n, 3)), model="mujoco", scenario=s)


def test_claims_that_hold():
    tr = make([0.0, 0.0], tilt_deg=0.2, spin_err=1e-4)
    out = {c.claim: c for c in claims.check_all(tr, required=("position",))}
    assert out["position"].holds and out["position"].required and out["position"].unit == "m"
    assert out["spin"].holds and out["spin"].value == pytest.approx(1e-4)
    assert out["line_of_sight"].holds and out["line_of_sight"].value == pytest.approx(0.2)
    assert not out["spin"].required


def test_claims_that_fail_with_their_values():
    tr = make([0.05, 0.0], tilt_deg=30.0, spin_err=0.5)
    out = {c.claim: c for c in claims.check_all(tr)}
    assert not out["position"].holds and out["position"].final == pytest.approx(0.05, abs=1e-3)
    assert not out["spin"].holds and out["spin"].value == pytest.approx(0.5)
    assert not out["line_of_sight"].holds and out["line_of_sight"].value == pytest.approx(30.0)


def test_a_claim_exactly_at_the_tolerance_holds():
    s = scenario.load("paper-a")
    tr = make([s.checks.position_tolerance, 0.0], tilt_deg=s.checks.los_tolerance_deg, spin_err=0.0,
              n=101)
    tr.position[-11:, :2] = [s.checks.position_tolerance, 0.0]  # exactly on the tolerance
    c = claims.check(tr, "position")
    assert c.value == s.checks.position_tolerance and c.holds
    c = claims.check(tr, "line_of_sight")
    assert c.value == pytest.approx(s.checks.los_tolerance_deg, abs=1e-12)


def test_the_tail_decides_not_only_the_final_sample():
    tr = make([0.0, 0.0], tilt_deg=0.0, spin_err=0.0)
    tr.position[-50, :2] = [0.5, 0.0]  # a late excursion inside the tail
    c = claims.check(tr, "position")
    assert not c.holds and c.final < 1e-3 and c.value == pytest.approx(0.5)


def test_line_of_sight_down_is_judged_against_minus_z():
    tr = make([0.0, 0.0], tilt_deg=179.5, spin_err=0.0, name="paper-b")
    c = claims.check(tr, "line_of_sight")
    assert c.holds and c.value == pytest.approx(0.5) and "r3 = -e3" in c.statement
    tr_up = make([0.0, 0.0], tilt_deg=179.5, spin_err=0.0, name="paper-a")
    assert not claims.check(tr_up, "line_of_sight").holds
