"""The sweep report: ``DIR/report.html`` and ``DIR/figures/``, from ``results.csv`` only.

Heatmaps of convergence rate, median settling time and peak slip over the first two
grid parameters; convergence rates with 95 % Wilson intervals per grid point (the
Monte Carlo draws of each); a region-of-attraction picture over the initial
conditions; and the worst runs, each with the command that reproduces it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..control import registry  # noqa: E402
from ..sweeps import worst  # noqa: E402
from ..sweeps.runner import C_ENGINE  # noqa: E402
from ..sweeps.spec import spec_toml  # noqa: E402
from . import belief_sweep, failures, sizing, slope_belief  # noqa: E402
from .page import CSS, esc, img, num, table  # noqa: E402
from .table import fmt, grid_index, grid_points, law_failed, load_table, wilson  # noqa: E402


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
                    str(int(cols["diverged"].sum())), str(int(law_failed(cols).sum())),
                    str(int(cols["slip_free"].sum()))]])]
    body += failures.excluded_html(cols)
    body += belief_sweep.section(cols, spec, figdir, out)  # laws on the estimate: first
    grid = list(spec["grid"])
    if len(grid) >= 2:
        body += ["<h2>Where the controller stops working</h2>",
                 f"<p>Over {esc(grid[0])} and {esc(grid[1])}, aggregated over everything else.</p>",
                 img(str(_heatmaps(cols, spec, grid[0], grid[1], figdir).relative_to(out)), "heatmaps")]
    if grid:
        rows = []
        for values, m in grid_points(cols, spec):
            kk, nn = int(cols["converged"][m].sum()), int(m.sum())
            a, b = wilson(kk, nn)
            fe = cols["final_position_error"][m]
            median = float(np.nanmedian(fe)) if np.isfinite(fe).any() else None
            rows.append([esc(", ".join(f"{g} = {fmt(v)}" for g, v in zip(grid, values))), f"{kk}/{nn}",
                         f"{a:.0%} – {b:.0%}", num(median, "m")])
        body += ["<h2>Convergence per grid point (95 % Wilson intervals)</h2>",
                 table(["grid point", "converged", "95 % interval", "median final position error"], rows)]
    body += sizing.section(cols, spec, figdir, out)
    with registry.pinned(meta.get("laws")):
        body += slope_belief.section(cols, spec)
    body += failures.section(cols, spec, guarantees)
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
