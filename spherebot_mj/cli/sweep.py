"""``sweep``: a robustness sweep, resumable, locally or on a Dask cluster."""

from __future__ import annotations

import argparse
import sys
from typing import Any


def cmd_sweep(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..api import load_sweep, sweep

    spec = load_sweep(args.spec)
    out = args.out or f"results/sweep-{spec.name}"
    where = f"the Dask cluster at {args.scheduler}" if args.scheduler else "this machine"
    if args.engine == "mjx":
        where += f" (MJX, {args.precision})"
    bars: list[Any] = []

    def step(done: int, total: int) -> None:  # first called once the inputs are checked
        if not bars:
            print(f"sweep {spec.name}: {total} runs on {where}, into {out}/", file=sys.stderr)
            bars.append(tqdm(total=total, desc=spec.name, unit="run", file=sys.stderr,
                             smoothing=0.1, mininterval=0.5 if sys.stderr.isatty() else 10.0))
        bars[0].update(done - bars[0].n)

    def say(line: str) -> None:  # the runs are done when the kept runs are listed
        for bar in bars:
            bar.close()
        print(line)

    try:
        table = sweep(spec, out, threads=args.threads, scheduler=args.scheduler,
                      overwrite=args.overwrite, chunk_size=args.chunk_size, progress=step,
                      engine=args.engine, precision=args.precision, log=say)
    finally:
        for bar in bars:
            bar.close()
    summary = table.summary
    print(f"{spec.name}: {table.runs} runs ({summary['computed']} of {summary['chunks']} chunks "
          f"computed now, {summary['wall']:.1f} s); converged {table.converged}/{table.runs}"
          + (f" ({table.excluded} more met the claims but are no result: see the report)" if table.excluded
             else "") + ", "
          f"diverged {table.diverged}, the law failed {table.law_failed}, "
          f"slip-free {table.slip_free}/{table.runs}")
    print(f"table: {table.path}")
    print(f"report: {table.report}")
    return 0


def add(sub: Any) -> None:
    from ..sweeps.builtin import BUILTIN  # the names from the registry, never a stale list

    w = sub.add_parser("sweep", help="robustness sweep (resumable; local or Dask)")
    w.add_argument("spec", help=f"built-in sweep ({', '.join(BUILTIN)}) or a .toml path")
    w.add_argument("--out", help="output folder (default results/sweep-<name>)")
    w.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    w.add_argument("--threads", type=int, default=0, help="threads per batch (0: all CPUs)")
    w.add_argument("--overwrite", action="store_true",
                   help="discard results of a different spec in --out")
    w.add_argument("--chunk-size", type=int, default=None,
                   help="runs per chunk, the unit of resumption (default 32, 1024 for mjx; a "
                        "resumed sweep keeps its own)")
    w.add_argument("--engine", choices=("mujoco", "mjx"), default="mujoco",
                   help="mujoco: C MuJoCo, batched (default); mjx: MuJoCo XLA on JAX's device "
                        "(GPU where present; pip install 'spherebot-mj[mjx]')")
    w.add_argument("--precision", choices=("float32", "float64"), default="float32",
                   help="MJX floats (default %(default)s; the mujoco engine is float64)")
    w.set_defaults(func=cmd_sweep)
