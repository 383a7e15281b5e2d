"""The gaps between two runs over time, and the two studies that compare runs of one scenario:
the mass study (each model's gap to the others as the ball's mass grows against its inertia)
and the numerics study (the same run under other integrators and timesteps, against the finest
RK4 run: do the verdicts depend on the numerics?)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import so3
from ..checks import claims, metrics
from ..sim.run import MODELS
from ..sim.trajectory import Trajectory


def gaps(a: Trajectory, b: Trajectory) -> dict[str, np.ndarray]:
    """Differences over time between two runs on the same grid."""
    n = min(len(a), len(b))
    rel = np.swapaxes(a.rotation[:n], 1, 2) @ b.rotation[:n]
    return {
        "position": np.linalg.norm(a.position[:n, :2] - b.position[:n, :2], axis=1),
        "attitude_deg": np.degrees(np.linalg.norm(so3.logm(rel), axis=1)),
        "angular_velocity": np.linalg.norm(a.angular_velocity[:n] - b.angular_velocity[:n], axis=1),
    }


def max_gaps(a: Trajectory, b: Trajectory) -> dict[str, float]:
    return {f"max_{k}": float(v.max()) for k, v in gaps(a, b).items()}


def mass_study(s, main, T, manifest) -> list[dict[str, Any]]:
    """A row per mass of scenario ``s``'s mass study (its own mass among them): the models'
    largest gaps, and MuJoCo's final tilt and settling time."""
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


def numerics(s, main, T, manifest) -> dict[str, Any]:
    """A row per integrator and timestep of scenario ``s``'s numerics study, against its
    reference (the finest RK4 run; the finest of any without one)."""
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


__all__ = ["gaps", "mass_study", "max_gaps", "numerics"]
