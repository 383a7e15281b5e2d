"""The bounds on what any law can reach through the wheels: the momentum about the contact point
a start holds, the closed form for the largest horizontal part three body-axis wheels hold while
spinning, and predictions that the simulation then bears out."""

import math

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.checks import feasibility as fz
from spherebot_mj.checks import metrics
from spherebot_mj.checks import wheels as wheel_checks
from spherebot_mj.sim import ideal

S = math.sqrt(0.5)
R45 = [[1, 0, 0], [0, S, -S], [0, S, S]]  # the paper's first start: 45 degrees about x


def start(rotation=None, w=(0.0, 0.0, 0.0), **more):
    s = scenario.load("wheels-los-a")
    return s.replace(**{"initial.rotation": rotation or [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                        "initial.angular_velocity": list(w), **more})


def test_the_horizontal_limit_is_the_closed_form_and_the_sampled_turn_agrees():
    """1 / sqrt((s / T)^2 + (1 / (I_a W0))^2): 0.4932 N m s for the default wheels at 1 rad/s
    (the cruder s H <= T (1 - H / (I_a W0)) says 0.4286, below it); the sampled end state flips
    from feasible to infeasible across it, within the sampling of the phase."""
    H = fz.horizontal_limit(1.0, 0.5, 0.005, 600.0)
    assert H == pytest.approx(1.0 / math.sqrt(4.0 + 1.0 / 9.0), rel=1e-12)
    assert H > 0.5 / (1.0 + 0.5 / 3.0)
    assert fz.horizontal_limit(1.0, 0.5, 0.005, math.inf) == pytest.approx(0.5)  # no back-EMF: s H <= T
    assert fz.horizontal_limit(0.0, 0.5, 0.005, 600.0) == pytest.approx(0.95 * 3.0)  # no spin: the speed
    s = start()
    for frac, ok in ((0.999, True), (1.001, False)):
        M = np.array([frac * H * 0.6, frac * H * 0.8, 0.495])  # M_z: the vertical wheel holds nothing
        d = fz.demand(M, 1.0, np.array([[0.0, 0.0, 1.0]]), s)
        assert bool(d["ratio"][0] <= 1.0) is ok


def test_a_start_with_momentum_about_the_contact_point_is_predicted_from_the_closed_form():
    """The 45 degree start with a body spin of 2 rad/s rolls at r (R w) x e3 from the start:
    M(0) = R J w + m r^2 (R w)_h = (0, -1.61, 0.71) N m s; holding 1.61 N m s while spinning
    at 1 rad/s needs 1.61 N m of a 0.5 N m motor. At rest M = 0, and a pure spin about the
    vertical has M_h = 0: both feasible."""
    f = fz.assess(start(R45, (0.0, 0.0, 2.0)))
    J = np.diag([0.3, 0.4, 0.5])  # the shell and the wheels, which start locked (W = 0)
    w = np.array([0.0, 0.0, 2.0])
    Om = np.array(R45) @ w
    want = np.array(R45) @ J @ w + 4.0 * 0.16 * np.array([Om[0], Om[1], 0.0])
    np.testing.assert_allclose(f.momentum, want, atol=1e-12)
    assert f.horizontal == pytest.approx(1.612, abs=1e-3)
    assert not f.feasible
    assert f.torque_needed == pytest.approx(f.horizontal, rel=1e-4) and f.torque_available == 0.5
    assert f.sentence().startswith("no law can meet the claims from this start with these wheels: "
                                   "it needs 1.61 N m, the wheels give 0.5")
    for w in ((0, 0, 0), (0, 0, 1), (0, 0, 2)):
        assert fz.assess(start(w=w)).feasible
    # in the paper's model (no rolling mass) the same start holds less, still too much
    assert fz.assess(start(R45, (0.0, 0.0, 2.0)), "paper").horizontal == pytest.approx(2 * 0.5 * S, rel=1e-12)


def test_the_wheels_speed_limit_bounds_the_vertical_momentum():
    """Spinning at 14 rad/s about the vertical (M_z = 14 J_3 = 7.0 N m s: the shell and the locked
    wheel) asks the vertical wheel to hold 7.0 - 0.495 N m s, past 95 % of what it holds at its
    no-load speed (2.85 N m s)."""
    f = fz.assess(start(w=(0.0, 0.0, 14.0)))
    assert not f.feasible and f.speed_needed > f.speed_limit
    # the wheel spins relative to the shell, which ends at 1 rad/s
    assert f.speed_needed == pytest.approx((14 * 0.5 - 0.495) / 0.005 - 1.0, rel=1e-9)
    assert "rad/s, the wheels allow 570" in f.sentence()


def test_the_bounds_apply_only_where_the_momentum_is_conserved():
    assert fz.assess(scenario.load("los-a")) is None  # body torques
    assert fz.assess(start(**{"ground.slope_deg": 5.0})) is None
    assert fz.assess(scenario.load("sill-wheels-los-a")) is None


def test_a_free_line_of_sight_asks_less_of_the_wheels():
    """The paper's law claims position and spin only: the end attitude that asks least of the
    three motors turns the load across all three, s |M_h| sqrt(2/3) at best."""
    s = start(R45, (0.0, 0.0, 1.0), **{"controller.law": "paper",
                                        "checks.required": ["position", "spin"]})
    f = fz.assess(s)
    fixed = fz.assess(start(R45, (0.0, 0.0, 1.0)))
    assert f.line_of_sight == "free" and fixed.line_of_sight == "up"
    assert f.torque_needed < fixed.torque_needed


def test_an_infeasible_start_fails_and_a_feasible_spinning_one_converges():
    """Predicted infeasible (the 45 degree start with a body spin of 2 rad/s), the rolling model
    ends far off with a motor at its limit most of the time; predicted feasible (upright, already
    spinning at the target rate), los-momentum settles within 75 s (measured: 59 s) with no motor
    at its limit in more than 5 % of the samples."""
    bad = start(R45, (0.0, 0.0, 2.0), **{"controller.law": "los-momentum", "simulation.duration": 30.0})
    assert not fz.assess(bad).feasible
    tr = ideal.simulate(bad, "rolling")
    assert metrics.position_error(tr)[-1] > 1.0
    assert wheel_checks.assess(tr)["saturated_fraction"] > 0.5
    good = start(w=(0.0, 0.0, 1.0), **{"controller.law": "los-momentum", "simulation.duration": 75.0})
    assert fz.assess(good).feasible
    tr = ideal.simulate(good, "rolling")
    assert metrics.position_error(tr)[-1] < good.checks.position_tolerance
    assert metrics.los_tilt_deg(tr)[-1] < good.checks.los_tolerance_deg
    assert metrics.spin_error(tr)[-1] < good.checks.spin_tolerance
    assert wheel_checks.assess(tr)["saturated_fraction"] < 0.05


def test_the_paper_start_spinning_about_the_vertical_is_feasible_and_los_momentum_brings_it_home():
    """The paper's 45 degree start spinning at 1.5 rad/s about the vertical: M = (0, -0.075,
    0.675) N m s, feasible; los-budget ends 5.24 m off after 60 s (a motor at its limit in every
    sample), los-momentum settles within 95 s (measured: 61 s) in the rolling model."""
    s = start(R45, (0.0, 1.5 * S, 1.5 * S), **{"controller.law": "los-momentum", "simulation.duration": 95.0})
    f = fz.assess(s)
    assert f.feasible and f.horizontal == pytest.approx(0.075, abs=1e-3)
    tr = ideal.simulate(s, "rolling")
    assert metrics.position_error(tr)[-1] < s.checks.position_tolerance
    assert metrics.los_tilt_deg(tr)[-1] < s.checks.los_tolerance_deg
    assert wheel_checks.assess(tr)["saturated_fraction"] < 0.05
