"""How much faster this tree draws the validation report than a base revision, measured as a
ratio on the same machine at the same time (so it holds on a loaded machine).

    .venv/bin/python scripts/bench_report.py DIR [--base main] [--out /tmp/bench-report] [--whole] [--check]

DIR is a finished validate folder (``spherebot-mj validate --out DIR``); nothing in it is
written. This tree's report is laid out on a copy of DIR (its runs linked, not copied) to learn
the figures it draws; then each figure is drawn by the base revision's report/figures.py and by
this tree's, one after the other in one process, alternating which goes first, into OUT/base/
and OUT/new/ (to look at). ``--whole`` also times ``report.build(out, jobs=1)`` end to end, the
base revision's (its spherebot_mj from ``git archive``, in a process of its own) and this tree's,
alternately, ``--rounds`` times each. ``--check`` only draws this tree's figures (OUT/check/),
saying how far each reaches beyond its edges and whether labels reach over another axes.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def copy_of(folder: Path, dest: Path) -> Path:
    """A validate folder to build a report in: DIR's runs and manifest linked, its robustness
    sweep copied (the report rebuilds that sweep's page in it), no report, figures or metrics."""
    dest.mkdir(parents=True)
    for entry in folder.iterdir():
        if entry.name in ("report.html", "metrics.json", "figures"):
            continue
        if entry.name == "robustness":
            shutil.copytree(entry, dest / entry.name)
        else:
            (dest / entry.name).symlink_to(entry.resolve())
    return dest


def planned(out: Path) -> tuple[list[tuple[str, list[Any]]], dict[str, Any], float]:
    """This tree's report laid out in ``out`` without drawing: the figure groups (scenario, jobs),
    the runs they draw, and the time the page took (analysis included)."""
    build: Any = importlib.import_module("spherebot_mj.report.build")
    got: dict[str, Any] = {}

    def capture(_out: Path, plan: Any, shown: dict[str, Any], _jobs: int) -> None:
        got["plan"], got["shown"] = plan, shown

    draw_all, build.draw_all = build.draw_all, capture
    try:
        t0 = time.perf_counter()
        build.build(out, jobs=1)
        page = time.perf_counter() - t0
    finally:
        build.draw_all = draw_all
    return list(got["plan"].groups.items()), got["shown"], page


def base_figures(rev: str, tmp: Path) -> Any:
    """report/figures.py of revision ``rev``, loaded beside this tree's as
    ``spherebot_mj.report._base_figures`` (its relative imports resolve in this tree)."""
    src = subprocess.run(["git", "show", f"{rev}:spherebot_mj/report/figures.py"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    path = tmp / "base_figures.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("spherebot_mj.report._base_figures", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def figures_interleaved(groups: list[tuple[str, list[Any]]], shown: dict[str, Any], old: Any,
                        out: Path) -> dict[str, list[float]]:
    """Per figure kind: [base s, new s, base CPU s, new CPU s, count], each figure drawn by
    both, alternately first (wall and process time: the CPU time is what a loaded machine's
    other processes do not add to)."""
    from spherebot_mj.report import figures as new
    from spherebot_mj.report import schedule

    times: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0.0, 0.0, 0])
    i = 0
    for n, jobs in groups:
        runs = {m: shown[m] for m in jobs[0][2][0]} if n == schedule.LAWS else shown[n]
        for kind, path, args in jobs:
            sides = [(0, old, out / "base"), (1, new, out / "new")]
            for k, module, folder in sides if i % 2 == 0 else sides[::-1]:
                folder.mkdir(parents=True, exist_ok=True)
                schedule.fg = module
                t0, c0 = time.perf_counter(), time.process_time()
                schedule.draw(kind, str(folder / Path(path).name), args, n, runs)
                times[kind][k] += time.perf_counter() - t0
                times[kind][2 + k] += time.process_time() - c0
            times[kind][4] += 1
            i += 1
    schedule.fg = new
    return dict(times)


def check(groups: list[tuple[str, list[Any]]], shown: dict[str, Any], out: Path) -> int:
    """Draw this tree's figures into OUT/check/, printing each that reaches beyond its edges or
    whose axes' labels reach into another axes (report/plotting.outside, overlaps); how many."""
    from spherebot_mj.report import figures, plotting, schedule

    bad = 0
    real = figures.save

    def save(fig: Any, path: Path, **kw: Any) -> Path:
        nonlocal bad
        over = plotting.outside(fig)
        pairs = plotting.overlaps(fig)
        worst = max(over)
        print(f"  {path.name:40} reaches {worst:+.2f} in beyond its edges (left, bottom, right, top: "
              + ", ".join(f"{x:+.2f}" for x in over) + ")" + (f"; labels over axes {pairs}" if pairs else ""))
        bad += worst > 0 or bool(pairs)
        return real(fig, path, **kw)

    figures.save = save
    try:
        for n, jobs in groups:
            runs = {m: shown[m] for m in jobs[0][2][0]} if n == schedule.LAWS else shown[n]
            for kind, path, args in jobs:
                (out / "check").mkdir(parents=True, exist_ok=True)
                schedule.draw(kind, str(out / "check" / Path(path).name), args, n, runs)
    finally:
        figures.save = real
    return bad


WHOLE = ("import importlib, json, sys, time; from pathlib import Path; "
         "b = importlib.import_module('spherebot_mj.report.build'); "
         "t, c = time.perf_counter(), time.process_time(); "
         "b.build(Path(sys.argv[1]), jobs=1); "
         "print(json.dumps([time.perf_counter() - t, time.process_time() - c]))")


def whole(folder: Path, rev: str, rounds: int, tmp: Path) -> tuple[list[Any], list[Any]]:
    """[wall s, CPU s] of ``build(out, jobs=1)``: the base revision's, this tree's, alternately."""
    base_src = tmp / "base_src"
    base_src.mkdir()
    archive = subprocess.run(["git", "archive", rev, "spherebot_mj"], cwd=ROOT, check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(base_src)], input=archive, check=True)
    times: tuple[list[Any], list[Any]] = ([], [])
    for r in range(rounds):
        for k, src in ((0, base_src), (1, ROOT)) if r % 2 == 0 else ((1, ROOT), (0, base_src)):
            out = copy_of(folder, tmp / f"whole-{r}-{k}")
            done = subprocess.run([sys.executable, "-c", WHOLE, str(out)], cwd=tmp, check=True,
                                  capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(src)})
            times[k].append(json.loads(done.stdout.strip().splitlines()[-1]))
            wall, cpu = times[k][-1]
            side = "base" if k == 0 else "new "
            print(f"  whole build, {side}: {wall:.1f} s ({cpu:.1f} s CPU)", flush=True)
    return times


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folder", type=Path, help="a finished validate folder")
    p.add_argument("--base", default="main", help="the revision to compare with (default main)")
    p.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "bench-report",
                   help="where the figures of both go (base/, new/); emptied first")
    p.add_argument("--whole", action="store_true", help="also time build(out, jobs=1) end to end")
    p.add_argument("--check", action="store_true",
                   help="only draw this tree's figures and say which reach beyond their edges")
    p.add_argument("--rounds", type=int, default=1, help="whole builds of each (with --whole)")
    a = p.parse_args()
    if not (a.folder / "manifest.json").exists():
        sys.exit(f"error: {a.folder} is no validate folder (no manifest.json); make one with "
                 "spherebot-mj validate --out DIR")
    shutil.rmtree(a.out, ignore_errors=True)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        old = base_figures(a.base, tmp)
        groups, shown, page = planned(copy_of(a.folder, tmp / "page"))
        if a.check:
            bad = check(groups, shown, a.out)
            print(f"{bad} figures reach beyond their edges or over another axes")
            sys.exit(1 if bad else 0)
        times = figures_interleaved(groups, shown, old, a.out)
        print(f"{'figure':18} {'count':>5} {'base s':>8} {'new s':>8} {'ratio':>6} "
              f"{'base CPU s':>10} {'new CPU s':>10} {'ratio':>6}")
        rows = sorted(times.items(), key=lambda kv: -kv[1][0])
        total = [sum(v[j] for v in times.values()) for j in range(5)]
        for kind, (b, n, bc, nc, c) in [*rows, ("all figures", total)]:
            print(f"{kind:18} {int(c):5d} {b:8.2f} {n:8.2f} {b / n:6.2f} {bc:10.2f} {nc:10.2f} "
                  f"{bc / nc:6.2f}")
        print(f"the page and its analysis (this tree, no figures): {page:.1f} s")
        if a.whole:
            tb, tn = whole(a.folder, a.base, a.rounds, tmp)
            for j, what in ((0, "wall"), (1, "CPU")):
                b, n = sum(x[j] for x in tb), sum(x[j] for x in tn)
                print(f"whole build(jobs=1), {what}: base {b / len(tb):.1f} s, new {n / len(tn):.1f} s, "
                      f"ratio {b / n:.2f}")


if __name__ == "__main__":
    main()
