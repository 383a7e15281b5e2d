"""From the stored runs of ``validate`` to every number of the report (``metrics.json``).

Reads only ``DIR/manifest.json`` and ``DIR/runs/**.npz``: never simulates.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .. import scenario as sc
from .. import so3
from ..checks import artefacts, claims, metrics
from ..control import registry
from ..sim.run import MODELS
from ..sim.trajectory import Trajectory, versions
from . import floor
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


def gaps(a: Trajectory, b: Trajectory) -> dict[str, np.ndarray]:
    """Differences over time between two runs on the same grid."""
    n = min(len(a), len(b))
    rel = np.swapaxes(a.rotation[:n], 1, 2) @ b.rotation[:n]
    return {
        "position": np.linalg.norm(a.position[:n, :2] - b.position[:n, :2], axis=1),
        "attitude_deg": np.degrees(np.linalg.norm(so3.logm(rel), axis=1)),
        "angular_velocity": np.linalg.norm(a.angular_velocity[:n] - b.angular_velocity[:n], axis=1),
    }


def _max_gaps(a: Trajectory, b: Trajectory) -> dict[str, float]:
    return {f"max_{k}": float(v.max()) for k, v in gaps(a, b).items()}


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
            f"{a}-{b}": _max_gaps(ta, tb)
            for a, b in (("mujoco", "rolling"), ("mujoco", "paper"), ("rolling", "paper"))
            if (ta := main[a]) is not None and (tb := main[b]) is not None
        }
        result["no_slip"][n] = _no_slip(s, main, T, manifest)
        if s.wheels is not None:
            result["wheels"][n] = {m: _wheel_books(tr) for m, tr in main.items() if tr is not None}
        if s.ground.tilted is not None:
            result["slope"][n] = _slope(s, main)
        if not s.ground.plain:
            result["floor"][n] = floor.floor(s, main)
        if any(r["group"] == "mass" and r["scenario"] == n for r in manifest["runs"]):
            result["mass_study"][n] = _mass_study(s, main, T, manifest)
        if any(r["group"] == "numerics" and r["scenario"] == n for r in manifest["runs"]):
            result["numerics"][n] = _numerics(s, main, T, manifest)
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


def _no_slip(s, main, T, manifest) -> dict[str, Any]:
    mj, ro = main["mujoco"], main["rolling"]
    out: dict[str, Any] = {"friction": s.contact.friction, "slip_tolerance": s.checks.slip_tolerance,
                           "settle_time": s.checks.settle_time}
    if ro is not None:
        out["mu_required_max"] = float(ro.extras["mu_required"].max())
    if mj is None:
        out["verdict"] = "not evaluated: the MuJoCo run failed"
        out["holds"] = False
        return out
    c = metrics.summarize(mj)["contact"]
    out.update({k: c[k] for k in ("max_slip_speed", "max_slip_speed_after_settle",
                                  "max_friction_utilization", "max_penetration",
                                  "min_contact_count")})
    slip = c["max_slip_speed_after_settle"]
    slip_free = slip is not None and slip <= s.checks.slip_tolerance and not c["airborne"]
    in_cone = (c["max_friction_utilization"] or 0.0) < 1.0
    out["holds"] = bool(slip_free and in_cone and c["min_contact_count"] >= 1)
    if ro is not None:
        util = mj.extras["friction_utilization"]
        pred = ro.extras["mu_required"][: len(util)] / s.contact.friction
        out["utilization_vs_prediction_max_abs_diff"] = float(np.nanmax(np.abs(util - pred)))
    bracket = []
    for r in manifest["runs"]:
        if r["group"] == "friction" and r["scenario"] == s.name:
            tr = T.get(r["key"])
            row = dict(r["params"], status=r["status"])
            if tr is not None:
                cc = metrics.summarize(tr)["contact"]
                slip_b = cc["max_slip_speed_after_settle"]
                row["max_slip_speed_after_settle"] = slip_b
                row["slip_free"] = slip_b is not None and slip_b <= s.checks.slip_tolerance
                row["final_position_error"] = float(metrics.position_error(tr)[-1])
            bracket.append(row)
    out["friction_bracket"] = bracket
    verdict = "holds" if out["holds"] else "fails"
    out["verdict"] = (
        f"no-slip {verdict} at mu = {s.contact.friction:g}: max slip "
        f"{(slip or 0.0) * 1e3:.3g} mm/s {slip_window(s.checks.settle_time)} "
        f"(tolerance {s.checks.slip_tolerance * 1e3:g} mm/s), peak friction utilization "
        f"{(c['max_friction_utilization'] or 0):.3f}" + contact_gaps(c)
    )
    return out


def _wheel_books(tr: Trajectory) -> dict[str, Any]:
    """What the momentum bookkeeping says the wheels must hold at the end the law claims: the
    momentum about the contact point is constant in space, so at rest spinning at s about the
    vertical (w = s R^T e3, whichever body axis the run ended with up) they must hold
    h = R^T M(0) - I_c s R^T e3; against what they hold. (It takes the end's attitude, not its
    angular velocity: a run that has not reached the claimed spin shows a gap.)"""
    from ..actuation import wheels
    from ..checks.wheels import _plant_mass, _velocity

    s = tr.scenario
    v, z = _velocity(tr)
    M = wheels.contact_momentum(tr.rotation, tr.angular_velocity, tr.wheel_speed, v, z, s, _plant_mass(tr))
    R, w = tr.rotation[-1], tr.angular_velocity[-1]
    claimed = s.spin_rate * (R.T @ np.array([0.0, 0.0, 1.0]))  # the spin the law claims, body axes
    predicted = R.T @ M[0] - wheels.free_inertia(s) @ claimed
    held = wheels.momentum_vector(w, tr.wheel_speed[-1], s)
    return {"final_wheel_speed": tr.wheel_speed[-1].tolist(), "final_momentum": held.tolist(),
            "predicted_momentum": predicted.tolist(),
            "bookkeeping_gap": float(np.linalg.norm(held - predicted)),
            "final_up_axis": (R.T @ np.array([0.0, 0.0, 1.0])).tolist()}


def _slope(s: sc.Scenario, main: dict[str, Trajectory | None]) -> dict[str, Any]:
    """Where each model's run ends on a slope, against the closed forms (:mod:`spherebot_mj.ground`):
    a law without integral action holds the ball where its position torque meets gravity's
    moment m g r sin(alpha) (the paper's law: m g sin(alpha) / kp downhill); at rest no-slip
    puts the spatial spin along the normal, so a spin about the vertical misses by at least
    |s| sin(alpha); holding still takes friction tan(alpha). The paper's model knows no slope."""
    from .. import ground, measures

    n = np.array(s.ground.normal)
    d = ground.downhill(n)
    across = np.cross(n, d)
    alpha = np.radians(s.ground.slope_deg)
    g, m = s.simulation.gravity, s.robot.mass
    out: dict[str, Any] = {
        "slope_deg": s.ground.slope_deg, "azimuth_deg": s.ground.slope_azimuth_deg,
        "normal": n.tolist(), "downhill": d.tolist(),
        "friction_to_hold": float(np.tan(alpha)), "friction": s.contact.friction,
        "least_spin_error_at_rest": float(abs(s.spin_rate) * np.sin(alpha)),
        "paper_offset_predicted": (float(m * g * np.sin(alpha) / s.controller.law_params["kp"])
                                   if s.controller.law == "paper" else None),
        "paper_rest": None,
        "models": {},
    }
    if s.controller.law == "paper":  # the exact rest point beside the linearisation above
        p = s.controller.law_params
        believed = s.controller.inertia or s.plant_inertia  # the J of the law's feedforward
        x, y, c = ground.paper_rest(n, weight_lever=m * g * s.robot.radius, radius=s.controller_radius,
                                    kp=p["kp"], kv=p["kv"], inertia=float(np.mean(believed)))
        at = ground.in_plane([x, y], n)
        equal = bool(np.ptp(believed) == 0.0 and np.ptp(s.plant_inertia) == 0.0)
        out["paper_rest"] = {"x": x, "y": y, "spin": c, "downhill": float(at @ d),
                             "across": float(at @ across), "distance": float(np.linalg.norm(at)),
                             "equal_moments": equal}
    for model, tr in main.items():
        if tr is None or len(tr) < 2:
            continue
        offset = ground.in_plane(tr.position[-1, :2], n)
        speed = float(np.linalg.norm(ground.in_plane(tr.position[-1, :2] - tr.position[-2, :2], n))
                      / (tr.t[-1] - tr.t[-2]))
        R = tr.rotation[-1]
        out["models"][model] = {
            "knows_the_slope": model != "paper",
            "downhill": float(offset @ d), "across": float(offset @ across),
            "final_speed": speed,
            "tilt_from_vertical_deg": float(measures.los_tilt_deg(R)),
            "tilt_from_normal_deg": float(measures.normal_tilt_deg(R, n)),
            "spin_error": float(measures.spin_error(R, tr.angular_velocity[-1], s.spin_rate)),
            "spin_error_about_normal": float(np.linalg.norm(R @ tr.angular_velocity[-1] - s.spin_rate * n)),
        }
    return out


def slip_window(settle_time: float) -> str:
    """Where slip was judged, in words."""
    return "over the whole run" if settle_time == 0 else f"after {settle_time:g} s"


def contact_gaps(c: dict[str, Any]) -> str:
    """The contact losses of a run's contact summary, in words ("" when there were none)."""
    if c["airborne"]:
        return (f"; off the floor for {c['longest_contact_loss_s']:.3g} s (longer than "
                f"{metrics.AIRBORNE_TIME_CONSTANTS:g} contact time constants)")
    if c["contact_gap_samples"]:
        return (f"; contact lost in {c['contact_gap_samples']} samples, at most "
                f"{c['longest_contact_loss_s']:.3g} s at a time (soft-contact let-go, not flight)")
    return ""


def _mass_study(s, main, T, manifest) -> list[dict[str, Any]]:
    rows = []
    masses = sorted({r["params"]["mass"] for r in manifest["runs"]
                     if r["group"] == "mass" and r["scenario"] == s.name} | {s.robot.mass})
    J = min(s.robot.inertia)
    for mass in masses:
        if mass == s.robot.mass:
            runs = main
        else:
            runs = {m: T.get(f"{s.name}/mass/{mass:g}/{m}") for m in MODELS}
        row: dict[str, Any] = {"mass": mass, "mr2_over_J1": mass * s.robot.radius**2 / J}
        for a, b in (("mujoco", "paper"), ("mujoco", "rolling"), ("rolling", "paper")):
            if runs[a] is not None and runs[b] is not None:
                g = gaps(runs[a], runs[b])
                row[f"{a}-{b}_max_position"] = float(g["position"].max())
                row[f"{a}-{b}_max_attitude_deg"] = float(g["attitude_deg"].max())
        if runs["mujoco"] is not None:
            row["mujoco_final_los_tilt_deg"] = float(metrics.los_tilt_deg(runs["mujoco"])[-1])
            row["mujoco_settling_time"] = metrics.settling_time(runs["mujoco"])
        rows.append(row)
    return rows


def _numerics(s, main, T, manifest) -> dict[str, Any]:
    settings = [(s.simulation.integrator, s.simulation.timestep, main["mujoco"])]
    for r in manifest["runs"]:
        if r["group"] == "numerics" and r["scenario"] == s.name:
            p = r["params"]
            settings.append((p["integrator"], p["timestep"], T.get(r["key"])))
    ok = [x for x in settings if x[2] is not None]
    ref_candidates = [x for x in ok if x[0] == "rk4"] or ok
    ref = min(ref_candidates, key=lambda x: x[1]) if ref_candidates else None
    rows = []
    ref_claims = {c.claim: c.holds for c in claims.check_all(ref[2])} if ref else {}
    for integ, dt, tr in sorted(settings, key=lambda x: (x[0], -x[1])):
        row: dict[str, Any] = {"integrator": integ, "timestep": dt, "status": "ok" if tr else "failed"}
        if tr is not None:
            f = metrics.final_state(tr)
            row.update(final_position_error=f["position_error"], final_los_tilt_deg=f["los_tilt_deg"],
                       final_spin_error=f["spin_error"], wall_time_s=tr.info.get("wall_time_s"))
            verdicts = {c.claim: c.holds for c in claims.check_all(tr)}
            row["claims"] = verdicts
            row["verdicts_match_reference"] = verdicts == ref_claims
            if ref is not None:
                g = gaps(tr, ref[2])
                row["final_position_diff"] = float(g["position"][-1])
                row["final_attitude_diff_deg"] = float(g["attitude_deg"][-1])
                row["max_position_diff"] = float(g["position"].max())
            rows.append(row)
        else:
            rows.append(row)
    return {
        "reference": {"integrator": ref[0], "timestep": ref[1]} if ref else None,
        "rows": rows,
        "verdicts_independent": all(r.get("verdicts_match_reference", False) for r in rows),
    }
