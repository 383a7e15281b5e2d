"""What a row of a sweep's table holds (sweeps/rows.py): a run's parameters flattened, verdicts
that follow from one another, and, for a draw that made no robot, a row of the same columns that
says so."""

from __future__ import annotations

import math

import numpy as np

from spherebot_mj.sim import engine
from spherebot_mj.sweeps import rows, spec


def _spec():
    return spec.from_dict({
        "name": "rows", "base": "paper-a", "keep_worst": 0,
        "set": {"simulation.duration": 12.0, "simulation.integrator": "implicitfast"},
        "grid": {"robot.mass": [4.0, 10.0]},
        "random": {"n": 1, "initial.position": {"dist": "uniform", "low": [-1.0, -1.0], "high": [1.0, 1.0]}},
    }, source="test")


def test_a_rows_verdicts_follow_from_its_numbers_and_its_parameters_are_flat():
    """Each row carries its run's drawn start as flat columns (a list a column an entry) and the
    engine's numbers; a run that converged holds every claim its law guarantees and is excluded
    for nothing, and a run whose law never held on does not converge."""
    sp = _spec()
    scen = [sp.scenario(i) for i in range(sp.n_runs)]
    got = rows.rows_for(sp, engine.simulate_batch(scen), list(range(sp.n_runs)), scen)
    assert [r["run"] for r in got] == list(range(sp.n_runs))
    for r, s in zip(got, scen):
        assert (r["initial.position[0]"], r["initial.position[1]"]) == tuple(s.initial.position)
        assert math.isclose(r["initial_distance"], float(np.hypot(*s.initial.position)))
        assert r["claims_hold"] == (r["position_holds"] and r["spin_holds"])  # the paper law's two
        assert r["converged"] == (r["claims_hold"] and not r["excluded"])
        assert not r["diverged"] and r["diverged_reason"] == ""
    assert any(r["converged"] for r in got)
    short = [s.replace(**{"simulation.duration": 2.0}) for s in scen]  # too short to come home
    for r in rows.rows_for(sp, engine.simulate_batch(short), list(range(sp.n_runs)), short):
        assert not r["converged"] and r["final_position_error"] > short[0].checks.position_tolerance


def test_a_draw_that_made_no_robot_is_a_row_of_the_same_columns_that_says_why():
    sp = _spec()
    s = sp.scenario(0)
    valid = rows.rows_for(sp, engine.simulate_batch([s]), [0], [s])[0]
    bad = rows.invalid_row(sp, 0, "robot.mass must be > 0")
    assert set(bad) <= set(valid)
    assert bad["diverged"] and not bad["converged"] and not bad["claims_hold"]
    assert bad["diverged_reason"] == "not a valid scenario: robot.mass must be > 0"
    assert bad["initial.position[0]"] == valid["initial.position[0]"]  # its parameters, as drawn
