"""The public face of spherebot-mj: what ``import spherebot_mj`` offers.

The command line is a thin layer over these functions; each takes keyword-only options,
raises the package's exceptions (``spherebot_mj.errors.SpherebotError`` and its
subclasses, never ``SystemExit``) on bad input, and returns plain objects.
"""

from .media import render_frames, write_video
from .runs import Metrics, load_scenario, metrics, simulate
from .sweeps import SweepTable, load_sweep, sweep
from .validation import ValidationResult, validate

__all__ = [
    "Metrics", "SweepTable", "ValidationResult", "load_scenario", "load_sweep", "metrics",
    "render_frames", "simulate", "sweep", "validate", "write_video",
]
