"""The wheel-sizing answer: the smallest wheels that pass, as every larger wheel does, with the
interval of their rate; a small cell that passed by luck beside a larger failing one is not it."""

import numpy as np

from spherebot_mj.report import sizing

GRID = {"wheels.inertia": [[0.002, 0.001], [0.005, 0.0025]], "wheels.max_speed": [300.0, 600.0],
        "wheels.max_torque": [0.5]}


def answer(successes, tmp_path, n=20):
    """The section for a synthetic sweep whose four cells (I_a x W0, grid order) met the claims
    in ``successes`` of ``n`` runs each, every wheel within its limits."""
    spec = {"grid": GRID, "n_random": n, "set": {}, "base": {"wheels": {}}}
    converged = np.concatenate([np.arange(n) < k for k in successes])
    cols = {"run": np.arange(4 * n), "converged": converged, "wheels_within_limits": np.ones(4 * n, bool)}
    html = "".join(sizing.section(cols, spec, tmp_path, tmp_path))
    assert (tmp_path / "wheel-sizing.png").stat().st_size > 1000
    return html


def test_the_smallest_passing_cell_is_named_with_its_interval(tmp_path):
    html = answer([10, 19, 20, 20], tmp_path)  # (0.002, 300), (0.002, 600), (0.005, 300), (0.005, 600)
    assert "axial inertia 0.002 kg m², no-load speed 600 rad/s" in html and "19 of 20 runs" in html
    assert "not a guarantee" in html and "76% – 99%" in html


def test_a_cell_that_passed_beside_a_larger_failing_one_is_not_the_answer(tmp_path):
    # (0.002, 600) passes, but (0.005, 600), larger on every axis, does not: the answer moves up
    html = answer([10, 20, 20, 17], tmp_path)
    assert "0.002 kg m², no-load speed 600" not in html
    assert "as every larger wheel does" in html and "a larger cell fails" in html


def test_no_wheel_passes(tmp_path):
    assert "No wheels of this sweep meet the claims" in answer([1, 2, 3, 18], tmp_path)


def test_the_rate_is_over_the_feasible_starts_and_the_settling_time_is_its_own_column(tmp_path):
    """Rows that carry the closed-form prediction: an infeasible start that failed does not count
    against its wheels; the settling time of the converged runs is a column; the feasible region
    is drawn. (0.002, 600): 18 of 18 feasible starts met the claims, 2 infeasible ones failed."""
    n = 20
    spec = {"grid": GRID, "n_random": n, "set": {}, "base": {"wheels": {}}}
    feasible = np.ones(4 * n, bool)
    feasible[n:n + 2] = False  # the second cell, (0.002, 600)
    converged = np.concatenate([np.arange(n) < k for k in (10, 20, 20, 20)])
    converged[n:n + 2] = False
    cols = {"run": np.arange(4 * n), "converged": converged, "wheels_within_limits": np.ones(4 * n, bool),
            "feasible": feasible, "settling_time": np.where(converged, 40.0 + np.arange(4 * n) % 7, np.nan),
            "momentum_horizontal": np.linspace(0.0, 0.6, 4 * n), "horizontal_limit": np.full(4 * n, 0.49)}
    html = "".join(sizing.section(cols, spec, tmp_path, tmp_path))
    assert "axial inertia 0.002 kg m², no-load speed 600 rad/s" in html and "18 of 18 runs" in html
    assert "of their feasible starts" in html and "18/20" in html
    assert "43 s (40–46)" in html  # median (range) of the settling times
    assert (tmp_path / "wheel-sizing-feasible.png").stat().st_size > 1000
    # without the prediction the same runs are 18 of 20, below the target: the answer moves up
    del cols["feasible"]
    plain = "".join(sizing.section(cols, spec, tmp_path, tmp_path))
    assert "axial inertia 0.005 kg m², no-load speed 300 rad/s" in plain and "20 of 20 runs" in plain


def test_an_infeasible_start_that_met_the_claims_is_named_but_not_timed_with_the_feasible(tmp_path):
    """The settling-time column is of the runs its cell counts, the feasible ones that met the
    claims: an infeasible start that met them too (at the bound's edge) is flagged, not timed."""
    n = 20
    spec = {"grid": GRID, "n_random": n, "set": {}, "base": {"wheels": {}}}
    feasible = np.ones(4 * n, bool)
    feasible[n] = False  # the second cell's first start: beyond the bound, yet it met the claims
    converged = np.ones(4 * n, bool)
    settle = np.full(4 * n, 40.0)
    settle[n] = 140.0
    cols = {"run": np.arange(4 * n), "converged": converged, "wheels_within_limits": np.ones(4 * n, bool),
            "feasible": feasible, "settling_time": settle,
            "momentum_horizontal": np.linspace(0.0, 0.6, 4 * n), "horizontal_limit": np.full(4 * n, 0.49)}
    html = "".join(sizing.section(cols, spec, tmp_path, tmp_path))
    assert "19/20 (1 infeasible met them!)" in html
    assert "40 s (40–140)" not in html and html.count("40 s (40–40)") == 4
