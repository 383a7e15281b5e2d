"""Command line: ``spherebot-mj simulate | model | scenario | validate | report``.

Thin: parses, calls the library, prints. Exit status: 0 success, 1 a run failed
(diverged) or a required check failed, 2 a user error (one line on stderr, no
traceback).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from . import __version__
from .errors import SimulationError, SpherebotError, SpherebotWarning

MODEL_CHOICES = ("paper", "rolling", "mujoco")


class UsageError(SpherebotError):
    """Bad command-line use."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every user error
        raise UsageError(f"{self.prog}: {message} (see --help)")


@contextlib.contextmanager
def progress_bar(total: float, label: str, unit: str = "s") -> Iterator[Callable[[float], None]]:
    """A tqdm bar on stderr (terminals only) that appears when the work takes over a second."""
    from tqdm import tqdm

    with tqdm(
        total=round(total, 6), desc=label, unit=unit, delay=1.0, leave=False, file=sys.stderr,
        disable=None,  # bars on terminals only; logs get the per-run lines
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} {unit} [{elapsed}<{remaining}]",
    ) as bar:

        def update(done: float) -> None:
            bar.update(max(0.0, min(done, total) - bar.n))

        yield update


def _warn_line(message: Any, category: Any, *_args: Any, **_kw: Any) -> None:
    prefix = "warning" if issubclass(category, SpherebotWarning) else category.__name__
    print(f"{prefix}: {message}", file=sys.stderr)


def run_model(scenario: Any, model: str) -> Any:
    """Simulate one model with a progress bar; returns the Trajectory."""
    from . import ideal, physics

    label = f"{scenario.name}/{model}"
    with progress_bar(scenario.simulation.duration, label) as update:
        if model == "mujoco":
            return physics.simulate(scenario, progress=update)
        return ideal.simulate(scenario, model, progress=update)


def cmd_simulate(args: argparse.Namespace) -> int:
    from . import metrics
    from . import scenario as sc
    from .trajectory import write_json

    scenario = sc.load(args.scenario)
    out = Path(args.out or f"results/{scenario.name}-{args.model}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.toml").write_text(sc.to_toml(scenario))
    try:
        tr = run_model(scenario, args.model)
    except SimulationError as exc:
        if exc.partial is not None and len(exc.partial):
            path = exc.partial.save(out / "trajectory.partial.npz")
            exc.args = (f"{exc.args[0]} (the {len(exc.partial)} samples before it: {path})",)
        raise
    tr.save(out / "trajectory.npz")
    summary = metrics.summarize(tr)
    write_json(out / "metrics.json", summary)
    f = summary["final"]
    settle = summary["settling_time"]
    print(f"{scenario.name} / {args.model}: {scenario.simulation.duration:g} s simulated "
          f"in {tr.info.get('wall_time_s', float('nan')):.2f} s")
    print(f"  final position error {f['position_error']:.3g} m, spin error {f['spin_error']:.3g} "
          f"rad/s, line-of-sight tilt {f['los_tilt_deg']:.2f} deg")
    print(f"  settling time {'never' if settle is None else f'{settle:.2f} s'}; "
          f"V non-increasing: {summary['lyapunov']['non_increasing']}")
    if "contact" in summary:
        c = summary["contact"]
        slip, util = c["max_slip_speed_after_settle"], c["max_friction_utilization"]
        print(f"  max slip {'n/a' if slip is None else f'{slip:.3g} m/s'} after "
              f"{c['settle_time']:g} s, max friction utilization "
              f"{'n/a' if util is None else f'{util:.3f}'}, max penetration "
              f"{c['max_penetration'] * 1e3:.3f} mm"
              + (f", off the floor in {c['airborne_samples']} samples" if c["airborne_samples"] else ""))
    if "max_mu_required" in summary:
        print(f"  max friction coefficient needed to roll: {summary['max_mu_required']:.3f}")
    print(f"  wrote {out}/metrics.json and {out}/trajectory.npz")
    return 0


def cmd_model(args: argparse.Namespace) -> int:
    from . import model
    from . import scenario as sc

    scenario = sc.load(args.scenario)
    xml = model.to_xml(scenario)
    if args.out in (None, "-"):
        sys.stdout.write(xml)
    else:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(xml)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    from . import scenario as sc

    if args.scenario is None:
        print("built-in scenarios: " + ", ".join(sc.BUILTIN))
        print("print one as a TOML template: spherebot-mj scenario paper-a > my.toml")
        return 0
    sys.stdout.write(sc.to_toml(sc.load(args.scenario)))
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    from . import video  # imports no mujoco: the backend must be chosen first

    video.choose_backend(lambda line: print(line, file=sys.stderr))
    from . import ideal, physics
    from . import scenario as sc
    from .render import OVERLAYS, VideoOptions
    from .trajectory import Trajectory

    overlays = set(OVERLAYS) if args.overlays == "all" else {
        x.strip() for x in args.overlays.split(",") if x.strip() and x.strip() != "none"}
    opts = VideoOptions(width=args.width, height=args.height, fps=args.fps, speed=args.speed,
                        camera=args.camera, start=args.start, end=args.end,
                        overlays=frozenset(overlays))
    spec = args.scenario
    if spec.endswith(".npz"):
        if not Path(spec).exists():
            raise UsageError(f"stored run {spec} does not exist")
        tr = Trajectory.load(spec)
        print(f"rendering the stored {tr.model} run {spec} (no simulation)", file=sys.stderr)
    else:
        tr = run_model(sc.load(spec), args.model)
    ghost = None
    if args.ghost != "none" and args.ghost != tr.model:
        sibling = Path(spec).with_name(f"{args.ghost}.npz") if spec.endswith(".npz") else None
        if sibling is not None and sibling.exists():
            ghost = Trajectory.load(sibling)
        elif args.ghost == "mujoco":
            ghost = physics.simulate(tr.scenario)
        else:
            ghost = ideal.simulate(tr.scenario, args.ghost)
    out = Path(args.out)
    poster = out.with_suffix(".png") if args.poster else None
    from tqdm import tqdm

    with tqdm(desc=f"render {out.name}", unit="frame", delay=1.0, disable=None, leave=False,
              file=sys.stderr) as bar:

        def step(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        video.write_video(tr, out, opts, ghost=ghost, side_by_side=args.side_by_side,
                          poster=poster, progress=step)
    print(f"wrote {out}" + (f" and {poster}" if poster else ""))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from . import sweep
    from .sweep.runner import CHUNK_SIZE, prepare

    spec = sweep.load(args.spec)
    out = Path(args.out or f"results/sweep-{spec.name}")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise UsageError(f"--chunk-size {args.chunk_size}: must be >= 1")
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
    keep = sorted({*spec.keep, *[int(r["run"]) for r in sweep.worst(Path(summary["table"]),
                                                                    spec.keep_worst)]})
    if keep:
        print("kept runs (worst first; each reproduces as a single scenario):")
        sweep.keep_runs(spec, out, keep, log=print)
    from .sweep import report as sweep_report

    page = sweep_report.build(out)
    print(f"report: {page}")
    return 0


def _verdict_table(a: dict[str, Any]) -> str:
    models = ("paper", "rolling", "mujoco")
    lines = [f"{'scenario':10s} {'check':16s} " + " ".join(f"{m:>22s}" for m in models)]
    for n in a["scenarios"]:
        for claim in ("position", "spin", "line_of_sight"):
            cells = []
            req = False
            for m in models:
                c = next(c for c in a["claims"]
                         if c["scenario"] == n and c["model"] == m and c["claim"] == claim)
                req = req or c["required"]
                if c["value"] is None:
                    cells.append("FAIL (no run)")
                else:
                    cells.append(f"{'ok  ' if c['holds'] else 'FAIL'} {c['value']:9.3g} {c['unit']}")
            lines.append(f"{n:10s} {claim + (' *' if req else ''):16s} "
                         + " ".join(f"{x:>22s}" for x in cells))
        cells = []
        for m in models:
            ch = next(c for c in a["checks"] if c["scenario"] == n and c["model"] == m)
            cells.append("ok" if ch["holds"] else "FAIL")
        lines.append(f"{n:10s} {'no warnings *':16s} " + " ".join(f"{x:>22s}" for x in cells))
        ns = a["no_slip"].get(n, {})
        lines.append(f"{n:10s} {'no-slip':16s} {ns.get('verdict', '')}")
    lines.append("(* required: decides the exit status)")
    lines.append("PASSED: every required check holds" if a["passed"] else
                 "FAILED: a required check does not hold")
    return "\n".join(lines)


def cmd_validate(args: argparse.Namespace) -> int:
    log = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    videos = not args.no_videos
    if videos:
        from . import video  # before anything imports mujoco: it reads MUJOCO_GL at import

        try:
            video.choose_backend(log)
        except SpherebotError as exc:
            log(f"warning: no videos in the report: {exc}")
            videos = False
    from . import (
        report,  # imports mujoco: only after the GL backend is chosen
        validate,
    )
    from . import scenario as sc

    names = args.scenario or ["paper-a", "paper-b"]
    scenarios = [sc.load(n) for n in names]
    if len({s.name for s in scenarios}) < len(scenarios):
        raise UsageError("two scenarios share a name: give each scenario file a distinct 'name'")
    require = _parse_require(args.require)
    opts = validate.Options.full(require=require) if args.full else validate.Options(require=require)
    out = Path(args.out)
    log(f"validating {', '.join(names)} into {out}/ ({'full' if args.full else 'default'} studies)")
    validate.execute(scenarios, out, opts, log=log)
    if not args.no_robustness:
        from . import sweep

        spec = sweep.load("robustness")
        log(f"robustness sweep '{spec.name}': {spec.n_runs} runs (batched) ...")
        sweep.run(spec, out / "robustness", overwrite=True)
    if videos:
        from . import video

        try:
            video.report_videos(out, [s.name for s in scenarios], log=log)
        except SpherebotError as exc:
            log(f"warning: no videos in the report: {exc}")
    log("building the report ...")
    a = report.build(out)
    print(_verdict_table(a))
    print(f"report: {out / 'report.html'}  data: {out / 'metrics.json'}")
    return 0 if a["passed"] else 1


def cmd_report(args: argparse.Namespace) -> int:
    from . import report

    out = Path(args.dir)
    if (out / "spec.json").exists() and not (out / "manifest.json").exists():
        from .sweep import report as sweep_report

        print(f"report: {sweep_report.build(out)}")
        return 0
    a = report.build(out)
    print(_verdict_table(a))
    print(f"report: {out / 'report.html'}  data: {out / 'metrics.json'}")
    return 0 if a["passed"] else 1


def _parse_require(text: str | None) -> tuple[str, ...] | None:
    from .scenario import REQUIRED_CHOICES

    if text is None:
        return None
    names = tuple(x.strip() for x in text.split(",") if x.strip())
    for x in names:
        if x not in REQUIRED_CHOICES:
            raise UsageError(f"--require {x!r}: valid checks are {', '.join(REQUIRED_CHOICES)}")
    return names


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="spherebot-mj", description=__doc__.split("\n")[0])
    p.add_argument("--version", action="version", version=f"spherebot-mj {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    s = sub.add_parser("simulate", help="run one scenario on one model")
    s.add_argument("scenario", help="built-in name (paper-a, paper-b) or a .toml path")
    s.add_argument("--model", choices=MODEL_CHOICES, default="mujoco")
    s.add_argument("--out", help="output folder (default results/<scenario>-<model>)")
    s.set_defaults(func=cmd_simulate)

    m = sub.add_parser("model", help="write the compiled MJCF of a scenario")
    m.add_argument("scenario")
    m.add_argument("--out", help="file to write (default: standard output)")
    m.set_defaults(func=cmd_model)

    t = sub.add_parser("scenario", help="list built-ins, or print one as TOML")
    t.add_argument("scenario", nargs="?")
    t.set_defaults(func=cmd_scenario)

    v = sub.add_parser("validate", help="compare the three models on scenarios; write a report")
    v.add_argument("scenario", nargs="*", help="scenarios (default: paper-a paper-b)")
    v.add_argument("--out", default="results/validate", help="output folder (default %(default)s)")
    v.add_argument("--full", action="store_true",
                   help="enlarged mass and timestep studies on every scenario (several minutes)")
    v.add_argument("--no-videos", action="store_true", help="skip the report's videos")
    v.add_argument("--no-robustness", action="store_true",
                   help="skip the built-in robustness sweep section")
    v.add_argument("--require", metavar="CHECKS",
                   help="comma-separated checks that decide the exit status, overriding the "
                        "scenarios' checks.required (position, spin, line_of_sight, no_warnings)")
    v.set_defaults(func=cmd_validate)

    from .render import CAMERAS

    v = sub.add_parser("render", help="offscreen video of a run (MP4 or GIF)")
    v.add_argument("scenario", help="built-in name, .toml path, or a stored run's .npz")
    v.add_argument("--model", choices=MODEL_CHOICES, default="mujoco")
    v.add_argument("--out", required=True, help="video file, .mp4 (H.264) or .gif")
    v.add_argument("--ghost", choices=(*MODEL_CHOICES, "none"), default="paper",
                   help="model replayed as a translucent ghost ball (default %(default)s)")
    v.add_argument("--width", type=int, default=640)
    v.add_argument("--height", type=int, default=480)
    v.add_argument("--fps", type=float, default=30.0)
    v.add_argument("--speed", type=float, default=2.0, help="simulated s per video s")
    v.add_argument("--camera", choices=CAMERAS, default="track")
    v.add_argument("--start", type=float, default=0.0, help="s")
    v.add_argument("--end", type=float, default=None, help="s (default: end of run)")
    v.add_argument("--overlays", default="all",
                   help="comma-separated: axes, ghost, target, text, trail; 'all' or 'none'")
    v.add_argument("--side-by-side", action="store_true", help="ideal (ghost) model in its own pane")
    v.add_argument("--poster", action="store_true", help="also write the first frame as PNG")
    v.set_defaults(func=cmd_render)

    w = sub.add_parser("sweep", help="robustness sweep (resumable; local or Dask)")
    w.add_argument("spec", help="built-in sweep (robustness, robustness-large) or a .toml path")
    w.add_argument("--out", help="output folder (default results/sweep-<name>)")
    w.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    w.add_argument("--threads", type=int, default=0, help="threads per batch (0: all CPUs)")
    w.add_argument("--overwrite", action="store_true",
                   help="discard results of a different spec in --out")
    w.add_argument("--chunk-size", type=int, default=None,
                   help="runs per chunk, the unit of resumption (default 32; a resumed sweep keeps its own)")
    w.set_defaults(func=cmd_sweep)

    r = sub.add_parser("report", help="rebuild a validate or sweep report from stored results")
    r.add_argument("dir", help="output folder of a previous 'validate'")
    r.set_defaults(func=cmd_report)
    return p


def main(argv: list[str] | None = None) -> int:
    warnings.showwarning = _warn_line
    try:
        from .video import check_gl_env

        check_gl_env()  # an invalid MUJOCO_GL makes importing mujoco itself fail
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except SimulationError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except SpherebotError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
