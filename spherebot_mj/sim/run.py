"""The three models by name, and one way to simulate any of them."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..scenario import Scenario
    from .trajectory import Trajectory

MODELS = ("paper", "rolling", "mujoco")  # the paper's, exact rolling, MuJoCo's contact


def simulate(scenario: Scenario, model: str, *, progress: Callable[[float], None] | None = None
             ) -> Trajectory:
    """Simulate ``scenario`` on ``model`` (one of :data:`MODELS`); see
    :func:`.closed_loop.simulate` and :func:`.ideal.simulate`."""
    if model == "mujoco":
        from . import closed_loop  # imports MuJoCo: only when asked

        return closed_loop.simulate(scenario, progress=progress)
    from . import ideal

    return ideal.simulate(scenario, model, progress=progress)
