"""``sweep``: a robustness sweep, resumable, locally or on a Dask cluster."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import UsageError
from ..paths import writable_dir


def cmd_sweep(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .. import sweep
    from ..sweep.runner import CHUNK_SIZE, prepare

    spec = sweep.load(args.spec)
    if args.chunk_size is not None and args.chunk_size < 1:
        raise UsageError(f"--chunk-size {args.chunk_size}: must be >= 1")
    if args.threads < 0:
        raise UsageError(f"--threads {args.threads}: must be >= 0 (0: all CPUs)")
    out = writable_dir(args.out or f"results/sweep-{spec.name}")
    size = prepare(spec, out, overwrite=args.overwrite, chunk_size=args.chunk_size or CHUNK_SIZE)
    where = f"the Dask cluster at {args.scheduler}" if args.scheduler else "this machine"
    print(f"sweep {spec.name}: {spec.n_runs} runs on {where}, into {out}/", file=sys.stderr)
    with tqdm(total=spec.n_runs, desc=spec.name, unit="run", file=sys.stderr, smoothing=0.1,
              mininterval=0.5 if sys.stderr.isatty() else 10.0, disable=False) as bar:

        def step(done: int, total: int) -> None:
            bar.update(done - bar.n)

        summary = sweep.run(spec, out, nthread=args.threads, scheduler=args.scheduler,
                            progress=step, chunk_size=size)
    n = summary["runs"]
    print(f"{spec.name}: {n} runs ({summary['computed']} of {summary['chunks']} chunks computed "
          f"now, {summary['wall']:.1f} s); converged {summary['converged']}/{n}, diverged "
          f"{summary['diverged']}, slip-free {summary['slip_free']}/{n}")
    print(f"table: {summary['table']}")
    worst = [int(r["run"]) for r in sweep.worst(Path(summary["table"]), spec.keep_worst)]
    keep = worst + [i for i in spec.keep if i not in worst]  # the worst first, then those asked for
    if keep:
        print("kept runs (worst first, then those in keep; each reproduces as a single scenario):")
        sweep.keep_runs(spec, out, keep, log=print)
    from ..report import sweep as sweep_report

    page = sweep_report.build(out)
    print(f"report: {page}")
    return 0


def add(sub: Any) -> None:
    w = sub.add_parser("sweep", help="robustness sweep (resumable; local or Dask)")
    w.add_argument("spec", help="built-in sweep (robustness, robustness-large, los-robustness) "
                                "or a .toml path")
    w.add_argument("--out", help="output folder (default results/sweep-<name>)")
    w.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    w.add_argument("--threads", type=int, default=0, help="threads per batch (0: all CPUs)")
    w.add_argument("--overwrite", action="store_true",
                   help="discard results of a different spec in --out")
    w.add_argument("--chunk-size", type=int, default=None,
                   help="runs per chunk, the unit of resumption (default 32; a resumed sweep keeps its own)")
    w.set_defaults(func=cmd_sweep)
