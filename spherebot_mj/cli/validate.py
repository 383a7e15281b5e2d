"""``validate`` and ``report``: the comparison report, with exit status for CI."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import SpherebotError
from ..scenario import REQUIRED_CHOICES
from ..scenario.builtin import DEFAULT_SCENARIOS
from ..sim.run import MODELS


def _verdict_table(a: dict[str, Any]) -> str:
    models = MODELS
    lines = [f"{'scenario':10s} {'check':16s} " + " ".join(f"{m:>22s}" for m in models)]
    for n in a["scenarios"]:
        lines.append(f"{n:10s} {'law':16s} {a['laws'][n]}")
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
        for check in ("no_warnings", "wheels", "saturation", "momentum", "energy", "contact_physical"):
            found = [next((c for c in a["checks"] if c["scenario"] == n and c["model"] == m
                           and c["check"] == check), None) for m in models]
            if not any(found):
                continue
            cells = ["-" if ch is None else "ok" if ch["holds"] else "FAIL" for ch in found]
            req = any(ch is not None and ch["required"] for ch in found)
            label = check.replace("_", " ")
            lines.append(f"{n:10s} {label + (' *' if req else ''):16s} "
                         + " ".join(f"{x:>22s}" for x in cells))
        bad = {m: f for m, f in a.get("feasibility", {}).get(n, {}).items() if not f["feasible"]}
        if bad:  # predicted before the runs, from the start's momentum (checks/feasibility.py)
            held = all(not f["claims_met"] for f in bad.values())
            first = next(iter(bad.values()))["sentence"]
            lines.append(f"{n:10s} {'feasible':16s} NO in {', '.join(bad)}: {first}; "
                         f"{'the runs failed, as predicted' if held else 'yet a run met its claims'}")
        ns = a["no_slip"].get(n, {})
        lines.append(f"{n:10s} {'no-slip':16s} {ns.get('verdict', '')}")
        artefact = next((c for c in a["checks"] if c["scenario"] == n and c["check"] == "contact_physical"
                         and not c["holds"]), None)
        if artefact is not None:
            lines.append(f"{n:10s} {'ARTEFACT *':16s} MuJoCo's run is {artefact['detail']}")
        law = next((c for c in a["checks"] if c["scenario"] == n and c["check"] == "law_answered"), None)
        if law is not None:
            lines.append(f"{n:10s} {'law answered *':16s} " + ("ok in every run" if law["holds"] else
                                                              "FAIL: " + law["detail"]))
    lines.append("(* required: decides the exit status)")
    lines.append("PASSED: every required check holds" if a["passed"] else
                 "FAILED: a required check does not hold")
    return "\n".join(lines)


def cmd_validate(args: argparse.Namespace) -> int:
    log = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
    videos = not args.no_videos
    if videos:
        from ..video import encode as video  # before anything imports mujoco: it reads MUJOCO_GL

        try:
            video.choose_backend(log)
        except SpherebotError as exc:
            log(f"warning: no videos in the report: {exc}")
            videos = False
    from ..api import validate

    result = validate(args.scenario or DEFAULT_SCENARIOS, out=args.out, full=args.full,
                      require=args.require, videos=videos,
                      robustness=not args.no_robustness, log=log, jobs=args.jobs)
    assert result.out is not None
    print(_verdict_table(result.analysis))
    print(f"report: {result.report}  data: {result.out / 'metrics.json'}")
    return 0 if result.passed else 1


def cmd_report(args: argparse.Namespace) -> int:
    from .. import report

    out = Path(args.dir)
    if (out / "spec.json").exists() and not (out / "manifest.json").exists():
        from ..report import sweep as sweep_report

        print(f"report: {sweep_report.build(out)}")
        return 0
    a = report.build(out)
    print(_verdict_table(a))
    print(f"report: {out / 'report.html'}  data: {out / 'metrics.json'}")
    return 0 if a["passed"] else 1


def add(sub: Any) -> None:
    v = sub.add_parser("validate", help="compare the three models on scenarios; write a report")
    v.add_argument("scenario", nargs="*", help=f"scenarios (default: {' '.join(DEFAULT_SCENARIOS)})")
    v.add_argument("--out", default="results/validate", help="output folder (default %(default)s)")
    v.add_argument("--full", action="store_true",
                   help="enlarged mass and timestep studies on every scenario (about 4 minutes "
                        f"for the {len(DEFAULT_SCENARIOS)} defaults on 2 cores)")
    v.add_argument("--no-videos", action="store_true", help="skip the report's videos")
    v.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="runs, videos and figures made at once, each in a process of its own "
                        "(default: every CPU; 1: one after another; never more processes than "
                        "runs or CPUs); the results do not depend on it")
    v.add_argument("--no-robustness", action="store_true",
                   help="skip the built-in robustness sweep section")
    v.add_argument("--require", metavar="CHECKS",
                   help="comma-separated checks that decide the exit status, overriding the "
                        f"scenarios' checks.required ({', '.join(REQUIRED_CHOICES)})")
    v.set_defaults(func=cmd_validate)

    r = sub.add_parser("report", help="rebuild a validate or sweep report from stored results")
    r.add_argument("dir", help="output folder of a previous 'validate' or 'sweep'")
    r.set_defaults(func=cmd_report)
