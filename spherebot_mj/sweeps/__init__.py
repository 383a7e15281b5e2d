"""Robustness sweeps: specs, the resumable runner (local or Dask), kept runs and the report."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import scenario as sc
from ..control import registry
from ..errors import SpecError
from ..paths import under
from .builtin import BUILTIN
from .plan import SweepSpec
from .spec import load

if TYPE_CHECKING:  # at run time, on first use (__getattr__)
    from .runner import SweepError, run

__all__ = ["BUILTIN", "SpecError", "SweepError", "SweepSpec", "keep_runs", "load", "run", "worst"]


def __getattr__(name: str) -> Any:
    """The runner on first use (it imports MuJoCo): the command line's parser reads
    :data:`BUILTIN` before ``render`` and ``validate`` choose the OpenGL backend, which must
    precede importing MuJoCo (it reads ``MUJOCO_GL`` once)."""
    if name in ("SweepError", "run"):
        from . import runner

        return getattr(runner, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), "SweepError", "run"})


def worst(table: Path, k: int) -> list[dict[str, Any]]:
    """The ``k`` worst rows: stopped (diverged, or the law failed) first, then not converged, by
    final position error."""
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))

    def badness(r: dict[str, Any]) -> tuple:
        err = float(r["final_position_error"]) if r["final_position_error"] else float("inf")
        stopped = r["diverged"] == "True" or r.get("law_failed") == "True"
        return (stopped, r["converged"] != "True", err)

    return sorted(rows, key=badness, reverse=True)[:k]


def keep_runs(spec: SweepSpec, out: Path, indices: list[int], *, log: Any = print) -> list[Path]:
    """Write each run's scenario TOML and re-simulate it on the single-run path (its trajectory).

    The sweep engine and the single-run path agree bit for bit for integrators that
    call the controller once per step, so the kept trajectory is the sweep's run.
    """
    from ..errors import SimulationError
    from ..sim import closed_loop

    folder = out / "runs"
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    laws = registry.sources_of(spec.laws())
    for i in indices:
        with registry.pinned(laws):  # the code the sweep's rows were computed with
            s = spec.scenario(i)
        toml = under(folder, f"{s.name}.toml")
        toml.write_text(sc.to_toml(s))
        try:
            closed_loop.simulate(s).save(under(folder, f"{s.name}.npz"))
        except SimulationError as exc:
            if exc.partial is not None and len(exc.partial):
                exc.partial.save(under(folder, f"{s.name}.partial.npz"))
        written.append(toml)
        log(f"  run {i}: spherebot-mj simulate {toml}")
    return written
