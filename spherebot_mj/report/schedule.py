"""When and where the validation report's figures are drawn: planned while the page is laid
out, then drawn all at once, here or in worker processes, a scenario each."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..validation import analysis
from . import figures as fg

LAWS = "*"  # the group of the laws' figure (its runs: by scenario, not by model)
MASS_OR_NUMERICS = ("mass_study", "numerics")  # figures drawn from the analysis, not from runs
Job = tuple[str, str, tuple[Any, ...]]  # (figure function of .figures, PNG path, its arguments)


class Plan:
    """The figures the page references, by scenario (the laws' figure under :data:`LAWS`),
    in the order the page asks for them."""

    def __init__(self) -> None:
        self.groups: dict[str, list[Job]] = {}

    def add(self, n: str, kind: str, path: Path, *args: Any) -> Path:
        """Plan figure ``kind`` of scenario ``n`` at ``path`` (drawn with ``args``); returns ``path``.
        A figure two sections show (the same ``path``) is drawn once."""
        group = self.groups.setdefault(n, [])
        if all(p != str(path) for _, p, _ in group):
            group.append((kind, str(path), args))
        return path


def draw(kind: str, path: str, args: tuple[Any, ...], n: str, runs: dict[str, Any]) -> None:
    """One figure of scenario ``n`` (``runs``: its runs by model; for the laws' figure, by
    scenario) at ``path``."""
    fn = getattr(fg, kind)
    if kind == "laws_tilt":
        fn(runs, args[1], Path(path))
    elif kind in MASS_OR_NUMERICS:
        fn(args[0], n, Path(path))
    else:
        fn(runs, n, Path(path), *args)


def draw_all(out: Path, plan: Plan, shown: dict[str, dict[str, Any]], jobs: int) -> None:
    """Every figure of ``plan``: here, from the runs already read (``shown``, by scenario and
    model; ``jobs`` 1), or in ``jobs`` worker processes, a scenario each (matplotlib draws on
    one core), each reading its runs from ``out`` itself."""
    if jobs <= 1 or len(plan.groups) <= 1:
        for n, group in plan.groups.items():
            runs = {m: shown[m] for m in group[0][2][0]} if n == LAWS else shown[n]
            for kind, path, args in group:
                draw(kind, path, args, n, runs)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..validation.workers import capped

    with ProcessPoolExecutor(max_workers=capped(jobs, len(plan.groups)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        for f in [pool.submit(_draw_group, out, n, group) for n, group in plan.groups.items()]:
            f.result()


def _draw_group(out: Path, n: str, jobs_: list[Job]) -> None:
    """A worker's share: the figures of one scenario (or the laws' figure, ``n`` = LAWS), from
    the runs it reads itself."""
    if n == LAWS:
        runs = {m: _shown(out, m) for m in jobs_[0][2][0]}
    else:
        runs = _shown(out, n)
    for kind, path, args in jobs_:
        draw(kind, path, args, n, runs)


def _shown(out: Path, n: str) -> dict[str, Any]:
    """The main runs of scenario ``n`` as the report draws them: those that ran, and those that
    stopped (their partial trajectories)."""
    import json

    from ..sim.trajectory import Trajectory

    manifest = json.loads((out / analysis.MANIFEST).read_text())
    stopped = analysis.partials(out, manifest)
    runs = {}
    for r in manifest["runs"]:
        if r["key"].startswith(f"{n}/main/"):
            if r["status"] == "ok":
                runs[r["model"]] = Trajectory.load(out / r["file"])
            elif r["key"] in stopped:
                runs[r["model"]] = stopped[r["key"]]
    return runs
