"""Why a sweep's runs fail, for its report: which claims the failed runs miss (and how often
the runs that converged miss the same), the closed-form reasons real ground gives, the runs
that met their claims but count as no result, and the convergence rate along each swept
parameter, the model mismatch and the start, with 95 % Wilson intervals."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control import registry
from ..sweeps.rows import EXCLUSIONS
from .page import esc, table
from .table import fmt, grid_index, law_failed, wilson


def excluded_html(cols: dict[str, np.ndarray]) -> list[str]:
    """How many runs met their claims but count as no result (the row's ``excluded``: a contact
    artefact, motors saturated; tables written before these verdicts: nothing)."""
    if "claims_hold" not in cols or "excluded" not in cols:
        return []
    held = cols["claims_hold"].astype(bool)
    out = held & ~cols["converged"].astype(bool)
    checked = [what for key, what in (("contact_physical", "its contact is no artefact"),
                                      ("saturation_holds", "no motor sits at its limit in more than half "
                                                           "of the last quarter"),
                                      ("wheels_within_limits", "no wheel passes 95 % of its no-load speed"))
               if key in cols]
    text = (f"<p>A run counts as converged when its claims hold and it is a result, as "
            f"<code>validate</code> requires: {esc('; '.join(checked))}. ")
    if not out.any():
        return [text + f"Every run whose claims held is one ({int(held.sum())} runs).</p>"]
    reasons: dict[str, int] = {}
    for r in cols["excluded"][out]:
        for why in str(r).split("; "):
            reasons[why] = reasons.get(why, 0) + 1
    text += (f"<b>{int(out.sum())} of the {int(held.sum())} runs whose claims held are excluded</b> "
             "(a run may have several reasons): "
             + esc("; ".join(f"{why}: {k}" for why, k in sorted(reasons.items(), key=lambda kv: -kv[1])))
             + ". Which runs: the <code>excluded</code> column of <code>results.csv</code>.</p>")
    return [text]


def _bins(x: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """Few distinct values: one bin each; else terciles. (label, mask) pairs."""
    ok = np.isfinite(x)
    values = np.unique(x[ok])
    if len(values) <= 6:
        return [(f"{v:.3g}", x == v) for v in values]
    edges = np.quantile(x[ok], [0, 1 / 3, 2 / 3, 1])
    return [(f"{a:.3g} – {b:.3g}", ok & (x >= a) & ((x < b) if i < 2 else (x <= b)))
            for i, (a, b) in enumerate(zip(edges[:-1], edges[1:]))]


def _mismatch(cols: dict[str, np.ndarray], spec: dict[str, Any]) -> np.ndarray | None:
    """Largest |believed / actual - 1| over the controller's mass and inertia, per run."""
    base = spec["base"]
    parts = []
    pairs = (("controller.mass", "robot.mass", 1), ("controller.inertia", "robot.inertia", 3))
    for belief, actual, n in pairs:
        for i in range(n):
            suffix = "" if n == 1 else f"[{i}]"
            if belief + suffix not in cols:
                continue
            ref = cols.get(actual + suffix)
            if ref is None:
                section, key = actual.split(".")
                v = base[section][key]
                ref = np.full(len(cols["run"]), v if n == 1 else v[i], dtype=float)
            parts.append(np.abs(cols[belief + suffix] / ref - 1.0))
    return np.max(parts, axis=0) if parts else None


def section(cols: dict[str, np.ndarray], spec: dict[str, Any], guarantees: tuple[str, ...]) -> list[str]:
    """Which claims the failed runs miss, and the convergence rate along each parameter."""
    failed = ~cols["converged"].astype(bool)
    n_failed = int(failed.sum())
    out = ["<h2>Why runs fail</h2>"]
    if not n_failed:
        out.append("<p>No run failed.</p>")
    else:
        stopped = cols["diverged"].astype(bool) | law_failed(cols)
        reasons = {"diverged (the physics)": cols["diverged"].astype(bool),
                   "the law failed (raised, or not three finite torques)": law_failed(cols)}
        laws = cols.get("controller.law")
        for c in _claims(spec, guarantees):
            claimed = (np.ones(len(failed), bool) if laws is None else
                       np.array([c in registry.resolve(str(v)).guarantees for v in laws]))
            reasons[f"{c} not within tolerance"] = ~cols[f"{c}_holds"].astype(bool) & ~stopped & claimed
        reasons["slipped (not slip-free)"] = ~cols["slip_free"].astype(bool)
        reasons.update(_ground_reasons(cols, spec))
        if "wheels_within_limits" in cols:
            reasons[EXCLUSIONS["speed"]] = ~cols["wheels_within_limits"].astype(bool)
        if "saturation_holds" in cols:
            reasons[EXCLUSIONS["saturation"]] = ~cols["saturation_holds"].astype(bool) & ~stopped
        if "contact_physical" in cols:
            reasons[f"{EXCLUSIONS['contact']} (checks/artefacts.py: deep penetration, a force spike, contact "
                    "lost on a plane)"] = ~cols["contact_physical"].astype(bool) & ~stopped
        rows = [[esc(k), f"{int((m & failed).sum())} of {n_failed}",
                 f"{int((m & ~failed).sum())} of {len(failed) - n_failed}"] for k, m in reasons.items()]
        out += [f"<p>{n_failed} runs did not meet every claim the law guarantees. What they miss "
                "(a run can miss several), and how often the same happens among runs that converged:</p>",
                table(["what", "among failed runs", "among converged runs"], rows)]
    factors: dict[str, list[tuple[str, np.ndarray]]] = {}
    for key in [*spec["grid"], *spec["random"]]:
        if key in cols and key != "controller.noise_seed" and cols[key].dtype.kind in "fib":
            factors[key] = _bins(cols[key].astype(float))
        elif key in spec["grid"]:  # text or vector values: by their place in the grid
            ix = grid_index(cols, spec, key)
            factors[key] = [(fmt(v), ix == i) for i, v in enumerate(spec["grid"][key])]
    mm = _mismatch(cols, spec)
    if mm is not None:
        factors["model mismatch: max |believed / actual − 1|"] = _bins(mm)
    factors["initial distance (m)"] = _bins(cols["initial_distance"].astype(float))
    factors["initial line-of-sight tilt (deg)"] = _bins(cols["initial_los_tilt_deg"].astype(float))
    rows = []
    for name, bins in factors.items():
        for label, m in bins:
            k, nn = int(cols["converged"][m].sum()), int(m.sum())
            if nn:
                a, b = wilson(k, nn)
                rows.append([esc(name), esc(label), f"{k}/{nn}", f"{a:.0%} – {b:.0%}",
                             str(int((~cols["slip_free"].astype(bool))[m].sum()))])
    out += ["<p>Convergence along each swept parameter, the model mismatch and the start "
            "(aggregated over everything else; 95 % Wilson intervals):</p>",
            table(["parameter", "values", "converged", "95 % interval", "slipped"], rows)]
    return out


def _claims(spec: dict[str, Any], guarantees: tuple[str, ...]) -> list[str]:
    """The claims of the base's law, and of every law the spec sweeps over."""
    out = list(guarantees)
    for law in spec["grid"].get("controller.law", []):
        out += [c for c in registry.resolve(str(law)).guarantees if c not in out]
    return out


def _param(cols: dict[str, np.ndarray], spec: dict[str, Any], key: str, default: float) -> np.ndarray:
    """Per run, a scalar scenario key: its column (swept), else the spec's [set], else the base's."""
    if key in cols:
        return cols[key].astype(float)
    section, name = key.split(".", 1)
    value = spec["set"].get(key, spec["base"].get(section, {}).get(name, default))
    return np.full(len(cols["run"]), float(value))


def _ground_reasons(cols: dict[str, np.ndarray], spec: dict[str, Any]) -> dict[str, np.ndarray]:
    """Why runs on real ground fail, from the closed forms: below tan(alpha) the ball cannot hold
    still on its slope; on any slope it cannot rest spinning about the vertical (no-slip puts the
    spin along the normal: the spin claim misses by at least |s| sin(alpha)); and a ball that
    lost contact for long on a plane, where nothing can lift it, met a soft-contact artefact of
    MuJoCo's (at the slip speeds of a ball spinning on a slippery floor), not physics."""
    slope = np.radians(_param(cols, spec, "ground.slope_deg", 0.0))
    if not (slope > 0).any() and "airborne" not in cols:
        return {}
    mu = _param(cols, spec, "contact.friction", 1.0)
    tol = _param(cols, spec, "checks.spin_tolerance", 0.01)
    spin = np.abs(_param(cols, spec, "controller.s", 1.0))  # the los laws' spin; the paper's: 1 rad/s
    out = {}
    if (slope > 0).any():
        out["friction below tan α (it cannot hold still on the slope)"] = (slope > 0) & (mu < np.tan(slope))
        out["a slope where the spin claim cannot be met at rest (|s| sin α > its tolerance)"] = (
            spin * np.sin(slope) > tol)
    if "airborne" in cols:
        out["lost contact for longer than 5 contact time constants (on a plane: MuJoCo's soft "
            "contact at high slip, since nothing can lift the ball)"] = cols["airborne"].astype(bool)
    return out


__all__ = ["excluded_html", "section"]
