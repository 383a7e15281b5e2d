"""``sweep``: many runs of varied scenarios, batched, resumable, locally or on Dask."""

from __future__ import annotations

import csv
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..sweeps.spec import SweepSpec


def load_sweep(spec: str | Path | dict[str, Any] | SweepSpec) -> SweepSpec:
    """A built-in sweep (``"robustness"``, ``"robustness-large"``, ``"los-robustness"``),
    a TOML spec file, or a spec as a dict (the TOML's tables as dicts: ``name``, ``base``,
    ``set``, ``grid``, ``random``, ...). Raises ``SpecError`` on
    a bad spec, naming the key."""
    from .. import sweeps as sw

    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, dict):
        return sw.spec.from_dict(spec, source="spec")
    return sw.load(str(spec))


def _check_for_mjx(spec: SweepSpec) -> None:
    """Refuse, before anything is written, what MJX cannot run: the law and options of the
    first run of every grid point (a law set by a ``choice`` draw is checked when it runs)."""
    from ..errors import SpherebotError
    from ..sim import mjx_engine

    seen: set[str] = set()
    for p in range(min(len(spec.grid_points), 1000)):
        try:
            s = spec.scenario(p * spec.n_random)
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
        ``diverged``, ``slip_free``, final errors in m, deg and rad/s, ...).
      out: the sweep's folder (chunks, spec, kept runs, ``report.html``).
      runs, converged, diverged, slip_free: counts.
      kept: the kept runs' scenario TOML files (their trajectories beside them), the
        worst first.
      report: ``report.html`` when one was written.
    """

    path: Path
    out: Path
    runs: int
    converged: int
    diverged: int
    slip_free: int
    kept: list[Path] = field(default_factory=list)
    report: Path | None = None
    summary: dict[str, Any] = field(default_factory=dict, repr=False)

    def rows(self) -> list[dict[str, str]]:
        """Every row as a dict of strings, in run order (the CSV, read with ``csv``)."""
        with open(self.path, newline="") as f:
            return list(csv.DictReader(f))

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame`` (``pip install 'spherebot-mj[analysis]'``)."""
        from ..sim.trajectory import require_pandas

        return require_pandas().read_csv(self.path)

    to_dataframe = to_pandas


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
      out: the sweep's folder; a second call resumes it. None: a new temporary folder
        (kept: its path is in the result).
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
        is always float64.
      progress: called with (runs done, runs in all).
      log: called with one line per kept run (default: silent).
    """
    from .. import sweeps as sw
    from ..errors import UsageError
    from ..paths import writable_dir
    from ..sweeps.runner import CHUNK_SIZE, MJX_CHUNK_SIZE, engine_info, prepare

    s = load_sweep(spec)
    eng = engine_info(engine, precision)  # before anything is written: a missing extra says so
    if engine == "mjx":
        _check_for_mjx(s)  # a law JAX cannot trace, an option MJX lacks: one line, now
    if chunk_size is not None and chunk_size < 1:
        raise UsageError(f"chunk_size = {chunk_size} (--chunk-size): must be >= 1")
    if threads < 0:
        raise UsageError(f"threads = {threads} (--threads): must be >= 0 (0: all CPUs)")
    folder = Path(tempfile.mkdtemp(prefix=f"spherebot-sweep-{s.name}-")) if out is None else writable_dir(out)
    say = log or (lambda line: None)
    default_size = MJX_CHUNK_SIZE if engine == "mjx" else CHUNK_SIZE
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
                      diverged=summary["diverged"], slip_free=summary["slip_free"], kept=kept,
                      report=page, summary=summary)
