"""``sweep``: many runs of varied scenarios, batched, resumable, locally or on Dask."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import UsageError
from ..sweeps.plan import SweepSpec


def load_sweep(spec: str | Path | dict[str, Any] | SweepSpec) -> SweepSpec:
    """A built-in sweep (``"robustness"``, ``"robustness-large"``, ``"los-robustness"``),
    a TOML spec file, or a spec as a dict (the TOML's tables as dicts: ``name``, ``base``,
    ``set``, ``grid``, ``random``, ...). Raises ``SpecError`` on
    a bad spec, naming the key. numpy numbers and arrays in a dict count as the numbers
    and lists they hold."""
    from .. import sweeps as sw

    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, dict):
        return sw.spec.from_dict(_plain_tree(spec), source="spec")
    return sw.load(str(spec))


def _plain_tree(value: Any) -> Any:
    """A spec dict with numpy scalars and arrays as the numbers and lists they hold (what a
    TOML file would give), at any depth."""
    import numpy as np

    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    if isinstance(value, dict):
        return {k: _plain_tree(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain_tree(v) for v in value]
    return value


def _check_for_mjx(spec: SweepSpec) -> None:
    """Refuse, before anything is written, what MJX cannot run, in any run: every distinct
    combination of the options MJX checks and of the law, as the grid and the draws make them
    (the parameters of every run are drawn, cheaply; one scenario per combination is built)."""
    from ..errors import SpherebotError
    from ..sim import mjx_engine

    keys = [k for k in mjx_engine.CHECKED_KEYS if k in spec.grid or k in spec.random] + (
        ["controller.law"] if "controller.law" in spec.grid or "controller.law" in spec.random else [])
    seen: set[str] = set()
    combos: dict[str, int] = {}
    for i in range(spec.n_runs if keys else min(spec.n_runs, 1)):
        p = spec.parameters(i)
        combos.setdefault(repr([p.get(k) for k in keys]), i)
    for i in combos.values():
        try:
            s = spec.scenario(i)
        except SpherebotError:
            continue  # an invalid draw is a row that says so
        mjx_engine.check_supported(s)
        if s.law.name not in seen:
            seen.add(s.law.name)
            mjx_engine.traced_law(s.law)


@dataclass(frozen=True)
class SweepTable:
    """The result of ``sweep``: one row per run, as ``results.csv`` holds it.

    Attributes:
      path: ``results.csv`` (columns: ``run``, the varied keys, ``converged``,
        ``diverged``, ``slip_free``, final errors in m, deg and rad/s, ...); None when the
        sweep ran in a temporary folder (``out=None``): the table is then held in memory.
      out: the sweep's folder (chunks, spec, kept runs, ``report.html``), or None.
      runs, converged, diverged, slip_free: counts (``diverged``: the physics blew up).
      law_failed: runs stopped because the law raised or returned other than three finite
        torques.
      excluded: runs whose claims held (``claims_hold``) that do not count as converged, since
        they are no result: a contact artefact, or motors saturated (the row's ``excluded``
        says which; ``validate`` fails such runs too).
      kept: the kept runs' scenario TOML files (their trajectories beside them), the
        worst first.
      report: ``report.html`` when one was written.
    """

    path: Path | None
    out: Path | None
    runs: int
    converged: int
    diverged: int
    slip_free: int
    law_failed: int = 0
    excluded: int = 0
    kept: list[Path] = field(default_factory=list)
    report: Path | None = None
    summary: dict[str, Any] = field(default_factory=dict, repr=False)
    csv_text: str | None = field(default=None, repr=False)  # the table, when no file holds it

    def _text(self) -> str:
        if self.csv_text is not None:
            return self.csv_text
        if self.path is None:
            raise UsageError("this SweepTable holds no rows (neither a results.csv nor a table in "
                             "memory): run sb.sweep again")
        return Path(self.path).read_text()

    def rows(self) -> list[dict[str, str]]:
        """Every row as a dict of strings, in run order (the CSV, read with ``csv``)."""
        return list(csv.DictReader(io.StringIO(self._text(), newline="")))

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (``pip install 'spherebot-mj[analysis]'``)."""
        from ..sim.trajectory import require_pandas

        pd = require_pandas()
        if self.csv_text is None and self.path is not None:
            return pd.read_csv(self.path)
        return pd.read_csv(io.StringIO(self._text()))

    to_dataframe = to_pandas


PRECISIONS = ("float32", "float64")


def sweep(
    spec: str | Path | dict[str, Any] | SweepSpec, out: str | Path | None = None, *, threads: int = 0,
    scheduler: str | None = None, overwrite: bool = False, chunk_size: int | None = None,
    report: bool = True, keep: bool = True, engine: str = "mujoco", precision: str = "float32",
    progress: Callable[[int, int], None] | None = None, log: Callable[[str], None] | None = None,
) -> SweepTable:
    """Run every run of ``spec`` that ``out`` does not hold yet, then merge the table.

    Args:
      spec: what ``load_sweep`` takes: a built-in name, a TOML path, a dict or a
        ``SweepSpec``.
      out: the sweep's folder; a second call resumes it. None: a temporary folder, removed
        afterwards: the table's rows stay in memory (``rows()``, ``to_pandas()``), its
        ``path`` and ``out`` are None, and nothing needs the folder: no report and no
        kept runs (``report`` and ``keep`` need ``out``).
      threads: threads per batch (0: all CPUs).
      scheduler: a Dask scheduler address (``tcp://host:8786``); None: this machine.
      overwrite: discard results of a different spec found in ``out``.
      chunk_size: runs per chunk, the unit of resumption (default 32, 1024 with
        ``engine="mjx"``; a resumed sweep keeps its own).
      report: write ``out/report.html``.
      keep: re-simulate the spec's worst and ``keep`` runs as single scenarios (always
        with C MuJoCo, the reference: with ``engine="mjx"`` they reproduce the rows within
        the engines' agreement, not bit for bit).
      engine: ``"mujoco"`` (C MuJoCo through ``mujoco.batch``, the compiled controller) or
        ``"mjx"`` (MuJoCo XLA on JAX's device: ``pip install 'spherebot-mj[mjx]'``; the
        device follows ``JAX_PLATFORMS``).
      precision: MJX's floats, ``"float32"`` (fast on GPUs) or ``"float64"``; the C engine
        is always float64 (either value is accepted with it, and changes nothing).
      progress: called with (runs done, runs in all).
      log: called with one line per kept run (default: silent).
    """
    from ..sweeps.runner import ENGINES, engine_info
    from .runs import short_repr, whole, writable

    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise UsageError(f"out = {short_repr(out)} (--out): give a folder's path, or None for a "
                         "temporary one")
    if not isinstance(engine, str) or engine not in ENGINES:
        raise UsageError(f"engine = {short_repr(engine)} (--engine): engines are {', '.join(ENGINES)}")
    if not isinstance(precision, str) or precision not in PRECISIONS:
        raise UsageError(f"precision = {short_repr(precision)} (--precision): choose "
                         f"{' or '.join(PRECISIONS)}")
    chunk_size = whole("chunk_size", chunk_size, "--chunk-size", least=1)
    n_threads = whole("threads", threads, "--threads", least=0, hint=" (0: all CPUs)")
    if n_threads is None:
        raise UsageError("threads = None (--threads): must be a whole number >= 0 (0: all CPUs)")
    threads = n_threads
    s = load_sweep(spec)
    eng = engine_info(engine, precision)  # before anything is written: a missing extra says so
    if engine == "mjx":
        _check_for_mjx(s)  # a law JAX cannot trace, an option MJX lacks: one line, now
    if out is None:
        with tempfile.TemporaryDirectory(prefix=f"spherebot-sweep-{s.name}-") as tmp:
            table = _sweep(s, Path(tmp), eng, threads=threads, scheduler=scheduler, overwrite=False,
                           chunk_size=chunk_size, report=False, keep=False, progress=progress,
                           log=log)
            text = Path(table.path).read_text()  # type: ignore[arg-type]
        summary = {k: v for k, v in table.summary.items() if k != "table"}
        return SweepTable(path=None, out=None, runs=table.runs, converged=table.converged,
                          diverged=table.diverged, slip_free=table.slip_free,
                          law_failed=table.law_failed, excluded=table.excluded, summary=summary,
                          csv_text=text)
    from ..paths import locked

    folder = writable(out, "out", "--out")
    with locked(folder, what=f"sweep {s.name}", label=f"out = {out} (--out)"):  # one writer at a time
        return _sweep(s, folder, eng, threads=threads, scheduler=scheduler, overwrite=overwrite,
                      chunk_size=chunk_size, report=report, keep=keep, progress=progress, log=log)


def _sweep(s: SweepSpec, folder: Path, eng: dict[str, str], *, threads: int, scheduler: str | None,
           overwrite: bool, chunk_size: int | None, report: bool, keep: bool,
           progress: Callable[[int, int], None] | None,
           log: Callable[[str], None] | None) -> SweepTable:
    from .. import sweeps as sw
    from ..sweeps.runner import CHUNK_SIZE, MJX_CHUNK_SIZE, prepare

    say = log or (lambda line: None)
    default_size = MJX_CHUNK_SIZE if eng["name"] == "mjx" else CHUNK_SIZE
    size = prepare(s, folder, overwrite=overwrite, chunk_size=chunk_size or default_size, engine=eng)
    summary = sw.run(s, folder, nthread=threads, scheduler=scheduler, progress=progress,
                     chunk_size=size, engine=eng)
    table = Path(summary["table"])
    kept: list[Path] = []
    if keep:
        worst = [int(r["run"]) for r in sw.worst(table, s.keep_worst)]
        indices = worst + [i for i in s.keep if i not in worst]  # the worst first, then those asked for
        if indices:
            say("kept runs (worst first, then those in keep; each reproduces as a single scenario):")
            kept = sw.keep_runs(s, folder, indices, log=say)
    page = None
    if report:
        from ..report import sweep as sweep_report

        page = sweep_report.build(folder)
    return SweepTable(path=table, out=folder, runs=summary["runs"], converged=summary["converged"],
                      diverged=summary["diverged"], slip_free=summary["slip_free"],
                      law_failed=summary.get("law_failed", 0), excluded=summary.get("excluded", 0),
                      kept=kept,
                      report=page, summary=summary)
