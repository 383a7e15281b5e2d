"""Reports built from stored results, never simulating: the validation report
(:mod:`.build`, :mod:`.page`, :mod:`.fragments`, :mod:`.schedule`, :mod:`.figures`: report.html,
figures, metrics.json) and the sweep report (:mod:`.sweep`)."""

from .build import build

__all__ = ["build"]
