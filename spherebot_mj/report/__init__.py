"""The validation report: figures, HTML page and metrics.json, built from stored runs."""

from .build import build

__all__ = ["build"]
