"""The sweep report: ``DIR/report.html`` and ``DIR/figures/``, from ``results.csv`` only.

Heatmaps of convergence rate, median settling time and peak slip over the first two
grid parameters; convergence rates with 95 % Wilson intervals per grid point (the
Monte Carlo draws of each); a region-of-attraction picture over the initial
conditions; and the worst runs, each with the command that reproduces it.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..control import registry  # noqa: E402
from ..sweeps import worst  # noqa: E402
from ..sweeps.rows import EXCLUSIONS  # noqa: E402
from ..sweeps.runner import C_ENGINE  # noqa: E402
from ..sweeps.spec import spec_toml  # noqa: E402
from . import belief_sweep, sizing, slope_belief  # noqa: E402
from .page import CSS, esc, img, num, table  # noqa: E402


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k / n."""
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def load_table(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols: dict[str, np.ndarray] = {}
    for key in rows[0]:
        vals = [r[key] for r in rows]
        if all(v in ("True", "False", "") for v in vals) and any(vals):
            cols[key] = np.array([v == "True" for v in vals])  # a blank (a row without it): False
        else:
            try:
                cols[key] = np.array([float(v) if v != "" else np.nan for v in vals])
            except ValueError:
                cols[key] = np.array(vals, dtype=object)
    return cols


def _law_failed(cols: dict[str, np.ndarray]) -> np.ndarray:
    """The ``law_failed`` column (tables written before it: none)."""
    return cols["law_failed"].astype(bool) if "law_failed" in cols else np.zeros(len(cols["run"]), bool)


def _excluded_html(cols: dict[str, np.ndarray]) -> list[str]:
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


def fmt(value: Any) -> str:
    """A grid value as the report shows it: numbers with :g, lists bracketed, text as is."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (int, float)):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v) for v in value) + "]"
    return str(value)


def grid_index(cols: dict[str, np.ndarray], spec: dict[str, Any], key: str) -> np.ndarray:
    """Per run, the index of its value of grid ``key`` in the spec's list (any value type:
    numbers, text, vectors), from the run number: run i is grid point i // n_random."""
    keys = list(spec["grid"])
    sizes = [len(spec["grid"][k]) for k in keys]
    point = cols["run"].astype(int) // int(spec["n_random"])
    k = keys.index(key)
    return (point // int(np.prod(sizes[k + 1:], dtype=int))) % sizes[k]


def _heatmaps(cols, spec: dict[str, Any], kx: str, ky: str, figdir: Path) -> Path:
    xs, ys = spec["grid"][kx], spec["grid"][ky]
    ix, iy = grid_index(cols, spec, kx), grid_index(cols, spec, ky)
    maps = {"convergence rate": np.full((len(ys), len(xs)), np.nan),
            "median settling time (s)": np.full((len(ys), len(xs)), np.nan),
            "max slip speed (m/s)": np.full((len(ys), len(xs)), np.nan)}
    for i in range(len(ys)):
        for j in range(len(xs)):
            m = (ix == j) & (iy == i)
            if not m.any():
                continue
            maps["convergence rate"][i, j] = cols["converged"][m].mean()
            st = cols["settling_time"][m]
            maps["median settling time (s)"][i, j] = np.nanmedian(st) if np.isfinite(st).any() else np.nan
            maps["max slip speed (m/s)"][i, j] = np.nanmax(cols["max_slip_speed"][m]) if np.isfinite(
                cols["max_slip_speed"][m]).any() else np.nan
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (title, M) in zip(axes, maps.items()):
        rate = title.startswith("conv")
        im = ax.imshow(M, origin="lower", cmap="RdYlGn" if rate else "viridis", aspect="auto",
                       vmin=0 if rate else None, vmax=1 if rate else None)
        ax.set_xticks(range(len(xs)), [fmt(x) for x in xs])
        ax.set_yticks(range(len(ys)), [fmt(y) for y in ys])
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        ax.set_title(title)
        for i in range(len(ys)):
            for j in range(len(xs)):
                if np.isfinite(M[i, j]):  # black on light cells, white on dark ones (the cell's luminance)
                    r, g, b, _ = im.cmap(im.norm(M[i, j]))
                    ink = "k" if 0.299 * r + 0.587 * g + 0.114 * b > 0.5 else "w"
                    ax.text(j, i, f"{M[i, j]:.2g}", ha="center", va="center", fontsize=8, color=ink)
        fig.colorbar(im, ax=ax, shrink=0.8)
    path = figdir / "heatmaps.png"
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _attraction(cols, figdir: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    conv = cols["converged"]
    x, y = cols.get("initial.position[0]"), cols.get("initial.position[1]")
    if x is not None and y is not None:
        axes[0].scatter(x[conv], y[conv], c="tab:green", s=14, label="converged")
        axes[0].scatter(x[~conv], y[~conv], c="tab:red", marker="x", s=20, label="not converged")
        axes[0].plot(0, 0, "k*", ms=12)
        axes[0].set_xlabel("initial x (m)")
        axes[0].set_ylabel("initial y (m)")
        axes[0].set_aspect("equal", adjustable="datalim")
        axes[0].legend(fontsize=8)
    axes[0].set_title("region of attraction: initial position")
    d, tilt = cols["initial_distance"], cols["initial_los_tilt_deg"]
    axes[1].scatter(d[conv], tilt[conv], c="tab:green", s=14, label="converged")
    axes[1].scatter(d[~conv], tilt[~conv], c="tab:red", marker="x", s=20, label="not converged")
    axes[1].set_xlabel("initial distance from the target (m)")
    axes[1].set_ylabel("initial line-of-sight tilt (deg)")
    axes[1].set_title("region of attraction: distance and attitude")
    axes[1].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    path = figdir / "attraction.png"
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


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


def _failures_html(cols: dict[str, np.ndarray], spec: dict[str, Any],
                   guarantees: tuple[str, ...]) -> list[str]:
    """Which claims the failed runs miss, and the convergence rate along each parameter."""
    failed = ~cols["converged"].astype(bool)
    n_failed = int(failed.sum())
    out = ["<h2>Why runs fail</h2>"]
    if not n_failed:
        out.append("<p>No run failed.</p>")
    else:
        stopped = cols["diverged"].astype(bool) | _law_failed(cols)
        reasons = {"diverged (the physics)": cols["diverged"].astype(bool),
                   "the law failed (raised, or not three finite torques)": _law_failed(cols)}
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


def _versions_html(meta: dict[str, Any]) -> str:
    """What computed the rows: the versions (compared on resuming) and the lock file."""
    v, env = meta.get("versions", {}), meta.get("environment", {})
    text = ", ".join(f"{esc(k)} {esc(str(x))}" for k, x in v.items())
    lock = env.get("uv_lock")
    if lock:
        text += (f"; installed from <code>uv.lock</code> {esc(lock)}"
                 + ("" if env.get("uv_lock_matches") else " (but what ran is not the lock's versions)"))
    return f"<p>Versions: {text}.</p>"


def _engine_html(eng: dict[str, str], devices: list[str]) -> str:
    """Which engine computed the rows, on which device(s) and in which precision."""
    if eng.get("name") == "mjx":
        where = ", ".join(f"<code>{esc(d)}</code>" for d in devices or [eng.get("device", "?")])
        text = (f"<p>Computed by <b>MJX</b> (MuJoCo XLA) on {where} in "
                f"<b>{esc(eng.get('precision', '?'))}</b>. The controller's torque is held over each "
                "step; the kept runs below are re-simulated with C MuJoCo, the reference, and agree "
                "with these rows within the engines' measured agreement (docs/sweeps.md), not bit "
                "for bit.")
        if eng.get("precision") == "float32":
            text += (" In float32 the slip speed reads about 0.2-0.3 mm/s where C MuJoCo reads "
                     "0.02 mm/s, and it can spike (13 mm/s in one of six runs of the package's "
                     "test): do not trust float32 slip-free verdicts; rerun with --precision "
                     "float64 for those.")
        return text + "</p>"
    return ("<p>Computed by <b>C MuJoCo</b> (<code>mujoco.batch</code>) in float64: the law as a "
            "compiled <code>mjcb_control</code>, or in numpy between steps where the controller has "
            "a rate or noise or numba cannot compile the law.</p>")


def build(out: Path) -> Path:
    """Write ``out/report.html`` for the sweep stored in ``out``; returns its path."""
    out = Path(out)
    meta = json.loads((out / "spec.json").read_text())
    spec = meta["spec"]
    cols = load_table(out / "results.csv")
    n = len(cols["run"])
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    k = int(cols["converged"].sum())
    lo, hi = wilson(k, n)
    law = spec["base"].get("controller", {}).get("law", "paper")
    with registry.pinned(meta.get("laws")):  # the law that ran, whatever its file holds now
        guarantees = registry.resolve(law).guarantees
    body = [f"<h1>Sweep {esc(meta['name'])}</h1>",
            f"<p>{n} runs of the base scenario <code>{esc(spec['base']['name'])}</code> "
            f"(its full text is in <code>spec.json</code>), as the spec says:</p>",
            f"<pre>{esc(spec_toml(spec))}</pre>",
            _engine_html(meta.get("engine", C_ENGINE),
                         sorted({str(d) for d in cols["device"]}) if "device" in cols else []),
            _versions_html(meta),
            table(["runs", f"converged ({esc(', '.join(guarantees))})", "95 % interval", "diverged",
                   "the law failed", "slip-free"],
                  [[str(n), f"{k} ({k / n:.1%})", f"{lo:.1%} – {hi:.1%}",
                    str(int(cols["diverged"].sum())), str(int(_law_failed(cols).sum())),
                    str(int(cols["slip_free"].sum()))]])]
    body += _excluded_html(cols)
    body += belief_sweep.section(cols, spec, figdir, out, grid_index, wilson)  # laws on the estimate: first
    grid = list(spec["grid"])
    if len(grid) >= 2:
        body += ["<h2>Where the controller stops working</h2>",
                 f"<p>Over {esc(grid[0])} and {esc(grid[1])}, aggregated over everything else.</p>",
                 img(str(_heatmaps(cols, spec, grid[0], grid[1], figdir).relative_to(out)), "heatmaps")]
    if grid:
        rows = []
        point = cols["run"].astype(int) // int(spec["n_random"])
        index = {g: grid_index(cols, spec, g) for g in grid}
        for p in sorted(set(point.tolist())):
            m = point == p
            first = int(np.flatnonzero(m)[0])
            values = [spec["grid"][g][int(index[g][first])] for g in grid]
            kk, nn = int(cols["converged"][m].sum()), int(m.sum())
            a, b = wilson(kk, nn)
            fe = cols["final_position_error"][m]
            median = float(np.nanmedian(fe)) if np.isfinite(fe).any() else None
            rows.append([esc(", ".join(f"{g} = {fmt(v)}" for g, v in zip(grid, values))), f"{kk}/{nn}",
                         f"{a:.0%} – {b:.0%}", num(median, "m")])
        body += ["<h2>Convergence per grid point (95 % Wilson intervals)</h2>",
                 table(["grid point", "converged", "95 % interval", "median final position error"], rows)]
    body += sizing.section(cols, spec, figdir, out, grid_index, wilson)
    with registry.pinned(meta.get("laws")):
        body += slope_belief.section(cols, spec)
    body += _failures_html(cols, spec, guarantees)
    body += ["<h2>Region of attraction</h2>", img(str(_attraction(cols, figdir).relative_to(out)), "ROA")]
    rows = []
    for r in worst(out / "results.csv", spec["keep_worst"]):
        name = f"{meta['name']}-{int(r['run']):05d}"
        toml = out / "runs" / f"{name}.toml"
        cmd = f"spherebot-mj simulate {toml}" if toml.exists() else "(not kept)"
        rows.append([r["run"], r["converged"], r["diverged_reason"] or "–",
                     num(float(r["final_position_error"]) if r["final_position_error"] else None, "m"),
                     num(float(r["max_slip_speed"]) if r["max_slip_speed"] else None, "m/s"),
                     f"<code>{esc(cmd)}</code>"])
    body += ["<h2>Worst runs</h2>", table(["run", "converged", "stopped", "final position error",
                                          "max slip", "reproduce"], rows),
             "<p>The full table is <code>results.csv</code> (pandas: <code>pd.read_csv</code>); "
             "columns ending in <code>wall_time_s</code> are timings, everything else is "
             "deterministic.</p>"]
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>sweep {esc(meta['name'])}"
            f"</title><style>{CSS}</style></head><body>{''.join(body)}</body></html>")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path


__all__ = ["build", "load_table", "wilson"]
