"""spherebot-mj: does the paper's geometric controller for a rolling spherical robot
still work under real contact physics? MuJoCo against two idealized models.

The public API (see :mod:`spherebot_mj.api`)::

    import spherebot_mj as sb

    s = sb.load_scenario("paper-a")
    for model in ("paper", "rolling", "mujoco"):
        print(model, sb.metrics(sb.simulate(s, model)).los_tilt_deg)

Names are imported on first use, so ``import spherebot_mj`` stays light and does not
import MuJoCo (whose OpenGL backend is chosen by ``MUJOCO_GL`` before that import).

Layers, each importing only from those before it (``tests/test_layers.py``):
base (``errors``, ``so3``, ``paths``, ``measures``) -> ``actuation`` -> ``control`` -> ``scenario`` ->
``sim`` -> ``checks`` -> ``validation``, ``sweeps`` -> ``report``, ``video`` -> ``api`` -> ``cli``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from ._version import __version__

_WHERE = {
    "load_scenario": "api.runs", "simulate": "api.runs", "metrics": "api.runs", "Metrics": "api.runs",
    "validate": "api.validation", "ValidationResult": "api.validation", "Verdict": "api.validation",
    "DEFAULT_SCENARIOS": "scenario.builtin",
    "render_frames": "api.media", "write_video": "api.media", "view": "video.viewer",
    "sweep": "api.sweeps", "load_sweep": "api.sweeps", "SweepTable": "api.sweeps",
    "Scenario": "scenario", "Trajectory": "sim.trajectory",
    "Law": "control.law", "law_state": "control.state", "laws": "control.registry",
    "resolve_law": "control.registry",
    "SpherebotError": "errors", "ScenarioError": "errors", "SimulationError": "errors",
    "UsageError": "errors", "SpecError": "errors", "ViewerError": "video.viewer",
    "EngineError": "errors",
}
_ALIASES = {"laws": "names", "resolve_law": "resolve"}

__all__ = [  # tests/test_api.py checks it lists exactly what _WHERE offers
    "DEFAULT_SCENARIOS", "EngineError", "Law", "Metrics", "Scenario", "ScenarioError",
    "SimulationError", "SpecError", "SpherebotError", "SweepTable", "Trajectory", "UsageError",
    "ValidationResult", "Verdict", "ViewerError",
    "__version__", "law_state", "laws", "load_scenario", "load_sweep", "metrics", "render_frames",
    "resolve_law", "simulate", "sweep", "validate", "view", "write_video",
]

if TYPE_CHECKING:
    from .api.media import render_frames, write_video
    from .api.runs import Metrics, load_scenario, metrics, simulate
    from .api.sweeps import SweepTable, load_sweep, sweep
    from .api.validation import ValidationResult, Verdict, validate
    from .control.law import Law
    from .control.registry import names as laws
    from .control.registry import resolve as resolve_law
    from .control.state import law_state
    from .errors import EngineError, ScenarioError, SimulationError, SpecError, SpherebotError, UsageError
    from .scenario import Scenario
    from .scenario.builtin import DEFAULT_SCENARIOS
    from .sim.trajectory import Trajectory
    from .video.viewer import ViewerError, view


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'spherebot_mj' has no attribute {name!r}; "
                             f"it offers {', '.join(__all__)}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), _ALIASES.get(name, name))
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
