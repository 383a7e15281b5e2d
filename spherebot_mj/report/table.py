"""A sweep's ``results.csv`` as its report reads it: the columns as arrays, a run's place in the
grid, a grid value as the page shows it, and the Wilson interval of a rate. Every section of the
sweep report (:mod:`spherebot_mj.report.sweep`, ``failures``, ``sizing``, ``belief_sweep``)
reads the table through these."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def load_table(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols: dict[str, np.ndarray] = {}
    for key in rows[0]:
        vals = [r[key] for r in rows]
        if all(v in ("True", "False", "") for v in vals) and any(vals):
            cols[key] = np.array([v == "True" for v in vals])  # a blank (a row without it): False
        else:
            try:
                cols[key] = np.array([float(v) if v != "" else np.nan for v in vals])
            except ValueError:
                cols[key] = np.array(vals, dtype=object)
    return cols


def law_failed(cols: dict[str, np.ndarray]) -> np.ndarray:
    """The ``law_failed`` column (tables written before it: none)."""
    return cols["law_failed"].astype(bool) if "law_failed" in cols else np.zeros(len(cols["run"]), bool)


def fmt(value: Any) -> str:
    """A grid value as the report shows it: numbers with :g, lists bracketed, text as is."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (int, float)):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    return str(value)


def grid_index(cols: dict[str, np.ndarray], spec: dict[str, Any], key: str) -> np.ndarray:
    """Per run, the index of its value of grid ``key`` in the spec's list (any value type:
    numbers, text, vectors), from the run number: run i is grid point i // n_random."""
    keys = list(spec["grid"])
    sizes = [len(spec["grid"][k]) for k in keys]
    point = cols["run"].astype(int) // int(spec["n_random"])
    k = keys.index(key)
    return (point // int(np.prod(sizes[k + 1:], dtype=int))) % sizes[k]


def grid_points(cols: dict[str, np.ndarray], spec: dict[str, Any]) -> list[tuple[list[Any], np.ndarray]]:
    """Each grid point the table holds, in the grid's order: its values (one a grid key, in the
    spec's order) and the mask (N,) of its runs."""
    grid = list(spec["grid"])
    point = cols["run"].astype(int) // int(spec["n_random"])
    index = {g: grid_index(cols, spec, g) for g in grid}
    out = []
    for p in sorted(set(point.tolist())):
        m = point == p
        first = int(np.flatnonzero(m)[0])
        out.append(([spec["grid"][g][int(index[g][first])] for g in grid], m))
    return out


__all__ = ["fmt", "grid_index", "grid_points", "law_failed", "load_table", "wilson"]
