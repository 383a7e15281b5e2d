"""From the stored runs of ``validate`` to every number of the report (``metrics.json``).

Reads only ``DIR/manifest.json`` and ``DIR/runs/**.npz``: never simulates.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .. import scenario as sc
from ..checks import artefacts, claims, metrics
from ..control import registry
from ..sim.run import MODELS
from ..sim.trajectory import Trajectory, versions
from . import ends, floor, studies
from .no_slip import no_slip
from .study import MANIFEST


def load(out: Path) -> tuple[dict[str, Any], dict[str, Trajectory]]:
    """The manifest and every successfully stored trajectory, by run key."""
    path = out / MANIFEST
    if not path.exists():
        from ..errors import SpherebotError

        raise SpherebotError(
            f"{out} has no {MANIFEST}: it is not the output folder of 'spherebot-mj validate' (nor of "
            "'spherebot-mj sweep', whose folder holds spec.json): give the folder --out named"
        )
    manifest = json.loads(path.read_text())
    if manifest.get("complete") is False:
        from ..errors import SpherebotError

        raise SpherebotError(
            f"{out}: the validate that wrote it was interrupted ({len(manifest['runs'])} runs stored); "
            "run the same validate command again to finish it (it reuses the stored runs)")
    trajs = {}
    for rec in manifest["runs"]:
        if rec["status"] == "ok":
            trajs[rec["key"]] = Trajectory.load(out / rec["file"])
    return manifest, trajs


# the wheels' checks (checks/wheels.py) by the names validate's verdicts give them
WHEEL_CHECKS = {"within_limits": "wheels", "momentum": "momentum", "energy": "energy",
                "saturation": "saturation"}


def partials(out: Path, manifest: dict[str, Any]) -> dict[str, Trajectory]:
    """The partial trajectories of the runs that failed (up to where they stopped), by run key,
    each with ``info["partial"] = True`` and ``info["error"]``: for the report's figures."""
    found = {}
    for rec in manifest["runs"]:
        if rec["status"] != "ok" and rec.get("partial"):
            try:
                tr = Trajectory.load(out / rec["file"])
            except Exception:  # noqa: BLE001 - an unreadable partial is only a figure less
                continue
            tr.info.update(partial=True, error=rec.get("error", ""))
            found[rec["key"]] = tr
    return found


def required_for(s: sc.Scenario, manifest: dict[str, Any]) -> tuple[str, ...]:
    override = manifest["options"].get("require")
    return tuple(override) if override else s.checks.required


def analyze(
    out: Path, loaded: tuple[dict[str, Any], dict[str, Trajectory]] | None = None
) -> dict[str, Any]:
    """Everything in the report as data; ``passed`` says whether every required check held.

    ``loaded``: the result of :func:`load`, when the caller has it already.
    """
    manifest, T = loaded if loaded is not None else load(out)
    with registry.pinned(manifest.get("laws")):  # the laws that ran, whatever their files hold now
        scenarios = [sc.from_dict(d, source=d["name"]) for d in manifest["scenarios"]]
    recs = {r["key"]: r for r in manifest["runs"]}
    result: dict[str, Any] = {
        "scenarios": [s.name for s in scenarios], "claims": [], "checks": [], "runs": {},
        "laws": {s.name: s.controller.law for s in scenarios},
        "feasibility": {},
        "differences": {}, "no_slip": {}, "mass_study": {}, "numerics": {}, "wheels": {}, "slope": {},
        "floor": {},
        "contact_checks": manifest["contact_checks"], "failures": [],
        "options": manifest["options"], "versions": versions(),
        "simulation_wall_time_s": manifest["wall_time_s"],
    }
    result["failures"] = [
        {"key": r["key"], "error": r["error"]} for r in manifest["runs"] if r["status"] != "ok"
    ]
    for s in scenarios:
        n = s.name
        req = required_for(s, manifest)
        result["runs"][n] = {}
        for m in MODELS:
            key = f"{n}/main/{m}"
            tr = T.get(key)
            ok = tr is not None
            result["checks"].append({
                "scenario": n, "model": m, "check": "no_warnings", "holds": ok,
                "required": "no_warnings" in req,
                "detail": "ran to the end without divergence or MuJoCo warnings" if ok
                else recs[key].get("error", "missing"),
            })
            if not ok:
                for name in claims.STATEMENTS:
                    if name.startswith("line_of_sight_"):
                        continue
                    result["claims"].append({
                        "scenario": n, "model": m, "claim": name, "holds": False, "value": None,
                        "final": None, "tolerance": None, "unit": "", "required": name in req,
                        "statement": "not evaluated: the run failed",
                    })
                if s.wheels is not None:
                    result["checks"].append({"scenario": n, "model": m, "check": "wheels", "holds": False,
                                             "required": True, "detail": "not evaluated: the run failed"})
                continue
            assert tr is not None
            result["runs"][n][m] = summary = metrics.summarize(tr)
            result["claims"] += [c.as_dict() for c in claims.check_all(tr, req)]
            if (f := summary.get("feasibility")) is not None:
                _feasibility(result, n, m, f, req)
            if m == "mujoco":  # a contact artefact is no result: required, whatever checks.required says
                verdict = artefacts.assess(tr)
                summary["artefact"] = verdict
                result["checks"].append({"scenario": n, "model": m, "check": "contact_physical",
                                         "holds": not verdict["artefact"], "required": True,
                                         "detail": artefacts.detail(verdict)})
            for name, c in summary.get("wheels", {}).get("checks", {}).items():
                # the wheels within their limits, and motors that have left theirs by the last
                # quarter, decide the exit status of a wheeled scenario
                result["checks"].append({"scenario": n, "model": m, "check": WHEEL_CHECKS[name],
                                         "holds": c["holds"],
                                         "required": name in ("within_limits", "saturation"),
                                         "detail": c["detail"]})
        main = {m: T.get(f"{n}/main/{m}") for m in MODELS}
        result["differences"][n] = {
            f"{a}-{b}": studies.max_gaps(ta, tb)
            for a, b in (("mujoco", "rolling"), ("mujoco", "paper"), ("rolling", "paper"))
            if (ta := main[a]) is not None and (tb := main[b]) is not None
        }
        result["no_slip"][n] = no_slip(s, main, T, manifest)
        if s.wheels is not None:
            result["wheels"][n] = {m: ends.wheel_books(tr) for m, tr in main.items() if tr is not None}
        if s.ground.tilted is not None:
            result["slope"][n] = ends.slope(s, main)
        if not s.ground.plain:
            result["floor"][n] = floor.floor(s, main)
        if any(r["group"] == "mass" and r["scenario"] == n for r in manifest["runs"]):
            result["mass_study"][n] = studies.mass_study(s, main, T, manifest)
        if any(r["group"] == "numerics" and r["scenario"] == n for r in manifest["runs"]):
            result["numerics"][n] = studies.numerics(s, main, T, manifest)
    for s in scenarios:  # a law that failed in any run of the study (its mass or numerics runs
        # too) never passes: required whatever checks.required says
        bad = [r for r in manifest["runs"] if r["scenario"] == s.name and r.get("kind") == "LawError"]
        result["checks"].append({
            "scenario": s.name, "model": "every run", "check": "law_answered", "holds": not bad,
            "required": True,
            "detail": "the law answered with three finite torques in every run of the study" if not bad
            else f"the law failed in {len(bad)} of the study's runs, first {bad[0]['key']}: "
                 f"{bad[0]['error']}",
        })
    result["passed"] = all(c["holds"] for c in result["claims"] + result["checks"] if c["required"])
    return result


def _feasibility(result: dict[str, Any], n: str, m: str, f: dict[str, Any], req: tuple[str, ...]) -> None:
    """The closed-form prediction (:mod:`spherebot_mj.checks.feasibility`) against what the run
    did: an infeasible start's claims are marked so, and the verdict says whether it failed as
    predicted. A finding, never required."""
    mine = [c for c in result["claims"] if c["scenario"] == n and c["model"] == m]
    met = all(c["holds"] for c in mine if c["required"])
    if not f["feasible"]:
        for c in mine:
            c["infeasible"] = True
            c["statement"] += " (infeasible, predicted before the run)"
    agrees = met == f["feasible"] or f["feasible"]  # a feasible start may still fail: necessary only
    outcome = "met" if met else "missed"
    result["feasibility"].setdefault(n, {})[m] = {**f, "claims_met": met, "agrees": agrees}
    result["checks"].append({
        "scenario": n, "model": m, "check": "feasible", "holds": bool(f["feasible"]), "required": False,
        "detail": f"{f['sentence']}; the run then {outcome} its required claims"
                  + ("" if f["feasible"] else " (as predicted)" if agrees else
                     " (against the prediction: check the bounds)")})


__all__ = ["analyze", "load", "partials", "required_for"]
