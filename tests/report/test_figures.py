"""The report's figures fit their fixed layout: drawn for the longest built-in scenario name,
nothing reaches beyond a figure's edges and no axes' labels reach into the axes beside."""

import dataclasses

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.report import figures, plotting
from spherebot_mj.sim import ideal

NAME = max(scenario.BUILTIN, key=len)  # the longest title a figure gets


@pytest.fixture(scope="module")
def runs():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 6.0})
    paper, rolling = ideal.simulate(s, "paper"), ideal.simulate(s, "rolling")
    n = len(rolling)
    mujoco = dataclasses.replace(rolling, model="mujoco", extras={
        **rolling.extras, "slip_speed": np.geomspace(1e-2, 1e-7, n),
        "friction_utilization": np.linspace(0.9, 0.1, n)})
    return {"paper": paper, "rolling": rolling, "mujoco": mujoco}


@pytest.fixture()
def fits(monkeypatch):
    """Every figure saved is measured first: how far it reaches beyond its edges, and which
    axes' labels reach into another's."""
    measured = {}
    real = figures.save

    def save(fig, path, **kw):
        measured[path.name] = (plotting.outside(fig), plotting.overlaps(fig))
        return real(fig, path, **kw)

    monkeypatch.setattr(figures, "save", save)
    return measured


def _assert_fit(measured, name):
    over, pairs = measured[name]
    assert max(over) < 0, f"{name} reaches {over} in beyond its (left, bottom, right, top) edges"
    assert not pairs, f"{name}: labels of axes over another {pairs}"


@pytest.mark.parametrize("kind,args", [
    ("attitude_response", ()), ("xy_path", ()), ("errors", ({"position": 0.01, "spin": 0.01},)),
    ("line_of_sight", ("up", 5.0)), ("lyapunov", ()), ("torques", ()), ("differences", ()),
    ("contact", (0.9, 1e-3))])
def test_each_figure_of_a_run_fits(runs, fits, tmp_path, kind, args):
    getattr(figures, kind)(runs, NAME, tmp_path / f"{kind}.png", *args)
    _assert_fit(fits, f"{kind}.png")


def test_the_figures_of_the_studies_and_the_laws_fit(runs, fits, tmp_path):
    rows = [{"mass": m, "mr2_over_J1": 0.5 * m, "mujoco-paper_max_position": 0.1 * m,
             "mujoco-rolling_max_position": 1e-3, "rolling-paper_max_position": 0.1 * m}
            for m in (0.01, 0.1, 1.0, 10.0)]
    figures.mass_study(rows, NAME, tmp_path / "mass.png")
    study = {"reference": {"integrator": "rk4", "timestep": 0.0005},
             "rows": [{"integrator": i, "timestep": dt, "status": "ok", "max_position_diff": dt * k}
                      for i, k in (("euler", 1.0), ("rk4", 1e-3)) for dt in (0.001, 0.002, 0.004)]}
    figures.numerics(study, NAME, tmp_path / "numerics.png")
    laws = {NAME: "paper", "los-a": "los"}
    figures.laws_tilt({NAME: runs, "los-a": runs}, laws, tmp_path / "laws.png")
    for name in ("mass.png", "numerics.png", "laws.png"):
        _assert_fit(fits, name)
