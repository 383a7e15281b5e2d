"""report/table.py: the sweep's table as the report reads it."""

from __future__ import annotations

import itertools

import numpy as np

from spherebot_mj.report.table import fmt, grid_index, grid_points, law_failed, load_table, wilson


def test_a_true_false_column_with_blanks_reads_as_booleans(tmp_path):
    """A verdict some rows lack (no wheels: no saturation verdict; a refused row: no contact
    verdict) is blank there: it reads False, and "False" is never read as True, as a string
    column's astype(bool) would; numbers, blanks among them, stay numbers (NaN)."""
    path = tmp_path / "results.csv"
    path.write_text("run,saturation_holds,converged,settling_time,law\n"
                    "0,True,True,12.5,paper\n1,False,False,,los\n2,,True,3,paper\n")
    cols = load_table(path)
    assert cols["saturation_holds"].dtype == bool
    assert cols["saturation_holds"].tolist() == [True, False, False]
    assert cols["converged"].tolist() == [True, False, True]
    np.testing.assert_array_equal(cols["settling_time"], [12.5, np.nan, 3.0])
    assert cols["law"].tolist() == ["paper", "los", "paper"]
    assert law_failed(cols).tolist() == [False, False, False]  # a table written before the column


def test_wilson_interval():
    lo, hi = wilson(8, 10)
    assert 0.49 < lo < 0.5 and 0.94 < hi < 0.95  # textbook values 0.490, 0.943
    assert wilson(0, 10)[0] == 0.0 and 0.27 < wilson(0, 10)[1] < 0.28  # 0.278: not [0, 0]
    assert wilson(10, 10)[1] == 1.0 and np.isnan(wilson(0, 0)[0])


def test_grid_index_is_the_runs_place_in_the_product_of_the_grid():
    """Run i is grid point i // n_random, the points in itertools.product's order (the first
    key slowest): the oracle is the product itself, over values of any type."""
    grid = {"a": [1.0, 2.0], "b": ["paper", "los", "x"], "c": [[0, 1], [1, 0]]}
    spec = {"grid": grid, "n_random": 3}
    points = list(itertools.product(*grid.values()))
    runs = np.arange(len(points) * 3)
    cols = {"run": runs.astype(float)}
    for key, k in zip(grid, range(3)):
        ix = grid_index(cols, spec, key)
        assert [grid[key][i] for i in ix] == [points[r // 3][k] for r in runs]


def test_grid_points_are_the_products_points_with_their_runs():
    """Only the points the table holds (a resumed sweep may lack some), in the grid's order, each
    with its values and exactly its runs."""
    grid = {"a": [1.0, 2.0], "b": ["paper", "los", "x"]}
    spec = {"grid": grid, "n_random": 2}
    points = list(itertools.product(*grid.values()))
    runs = np.array([0, 1, 4, 5, 6, 11])  # points 0, 2, 3 and 5
    got = grid_points({"run": runs.astype(float)}, spec)
    assert [values for values, _ in got] == [list(points[p]) for p in (0, 2, 3, 5)]
    assert [runs[m].tolist() for _, m in got] == [[0, 1], [4, 5], [6], [11]]


def test_fmt_shows_values_as_the_page_does():
    assert [fmt(True), fmt(0.5), fmt(1e-4), fmt([0.003, 0.0015]), fmt("los")] == [
        "true", "0.5", "0.0001", "[0.003, 0.0015]", "los"]
