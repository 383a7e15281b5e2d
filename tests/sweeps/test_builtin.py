"""The built-in sweeps are what their comments say: each loads by its name (every run a valid
scenario), with the runs, grid points and laws its comment states."""

import pytest

from spherebot_mj import sweeps
from spherebot_mj.sweeps import builtin

RUNS = {"robustness": 18, "robustness-large": 1000, "los-robustness": 450, "terrain": 432,
        "wheel-sizing": 12 * 16, "sensing": 96}  # from the comments above each in builtin.py


def test_every_built_in_is_listed_here_and_in_the_docs():
    from pathlib import Path

    docs = (Path(__file__).resolve().parents[2] / "docs" / "sweeps.md").read_text(encoding="utf-8")
    assert set(builtin.BUILTIN) == set(RUNS)
    assert all(f"`{name}`" in docs.split("\n\n", 1)[1].split("\n\n", 1)[0] for name in builtin.BUILTIN)


@pytest.mark.parametrize("name", sorted(RUNS))
def test_a_built_in_loads_by_its_name_with_the_runs_its_comment_says(name):
    spec = sweeps.load(name)
    assert builtin.BUILTIN[name]["name"] == name == spec.name
    assert spec.n_runs == RUNS[name]


def test_los_robustness_keeps_its_los_runs_first():
    """Its comment: the los half is the first 225 runs (the draws from before los-slope came)."""
    spec = sweeps.load("los-robustness")
    laws = [spec.parameters(i)["controller.law"] for i in (0, 224, 225, 449)]
    assert laws == ["los", "los", "los-slope", "los-slope"]


def test_wheel_sizing_starts_in_its_four_attitudes_with_momentum():
    spec = sweeps.load("wheel-sizing")
    assert len(spec.grid_points) == 12 and spec.set["controller.law"] == "los-momentum"
    starts = [spec.scenario(i).initial for i in range(spec.n_runs)]
    assert len({tuple(map(tuple, s.rotation)) for s in starts}) == 4
    assert max(abs(s.angular_velocity[2]) for s in starts) <= 2.0
    assert max(max(abs(s.angular_velocity[0]), abs(s.angular_velocity[1])) for s in starts) <= 0.3
