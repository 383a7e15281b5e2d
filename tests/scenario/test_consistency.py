"""The checks across sections, at their boundaries: the closed form of an obstacle's reach,
the controller's hold, the memory a run records, and the products-of-inertia warning."""

import math
import warnings

import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import ScenarioError, SpherebotWarning
from spherebot_mj.scenario import consistency


@pytest.mark.parametrize("height", [0.05, 0.2, 0.6])
def test_an_obstacle_may_stand_just_beyond_the_balls_reach_at_its_top_and_not_within(height):
    base = scenario.load("paper-a")
    r, (x0, y0) = base.robot.radius, base.initial.position
    reach = r if height >= r else math.sqrt(r * r - (r - height) ** 2)  # the sphere at the box's top
    for factor, ok in ((1.001, True), (0.999, False)):
        box = [x0 + 0.25 + factor * reach, y0, 0.5, 0.5, height, 0.0]  # its near face at x0 + factor * reach
        if ok:
            base.replace(**{"ground.obstacles": [box]})
        else:
            with pytest.raises(ScenarioError, match=r"initial.position .* inside ground.obstacles\[0\]"):
                base.replace(**{"ground.obstacles": [box]})


@pytest.mark.parametrize("rate, ok", [(1000.0, True), (500.0, True), (250.0, True), (333.0, False),
                                      (2000.0, False)])
def test_the_controller_holds_a_whole_number_of_steps(rate, ok):
    s = scenario.load("paper-a")  # 1 kHz physics
    if ok:
        assert s.replace(**{"controller.rate": rate}).controller.rate == rate
    else:
        with pytest.raises(ScenarioError, match="must divide the physics rate 1000 Hz"):
            s.replace(**{"controller.rate": rate})


def test_a_run_may_take_half_the_memory_and_no_more(monkeypatch):
    s = scenario.load("paper-a")
    need = s.n_samples * consistency.BYTES_PER_SAMPLE
    monkeypatch.setattr(consistency, "_memory_bytes", lambda: 2.0 * need)
    consistency.check_memory(s)
    monkeypatch.setattr(consistency, "_memory_bytes", lambda: 2.0 * need - 2.0)
    with pytest.raises(ScenarioError, match="shorten simulation.duration or lower simulation.sample_rate"):
        consistency.check_memory(s)
    with pytest.raises(ScenarioError, match="simulation.duration = 40 s"):
        s.replace(**{"robot.mass": 4.5})  # any scenario built now is checked the same way


@pytest.mark.parametrize("axes, tilted", [
    ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], False),
    ([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], False),  # sum a a^T = 4/3 E: no products
    ([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0]], True),
])
def test_products_of_inertia_warn_only_for_axes_that_make_them(axes, tilted):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = scenario.load("paper-a").replace(**{"actuators.kind": "wheels", "wheels.axes": axes})
    said = [str(w.message) for w in caught if issubclass(w.category, SpherebotWarning)]
    assert any("products of inertia" in m for m in said) == tilted
    assert said == [f"paper-a: {m}" for m in consistency.warnings(s)]
