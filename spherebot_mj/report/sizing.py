"""The wheel-sizing answer of a sweep over the wheels (``wheel-sizing``): which wheels meet
the law's claims, staying within their limits, in at least :data:`TARGET` of the runs, and
which is the smallest of them (the least momentum it can hold, I_a W0, then the least torque)
such that every larger wheel of the sweep passes too; with the Wilson interval of its rate,
since a cell of 20 runs at 19/20 is an observation, not a guarantee.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .page import esc, table  # noqa: E402

TARGET = 0.95
KEYS = ("wheels.inertia", "wheels.max_speed", "wheels.max_torque")


def _value(spec: dict[str, Any], cols: dict[str, np.ndarray], key: str, grid_index: Any) -> np.ndarray:
    """Per run, the value of ``key`` (its grid value, or the base's, or [set]'s)."""
    n = len(cols["run"])
    if key in spec["grid"]:
        vals = spec["grid"][key]
        ix = grid_index(cols, spec, key)
        return np.array([vals[i][0] if isinstance(vals[i], list) else vals[i] for i in ix], dtype=float)
    v = spec["set"].get(key, spec["base"].get("wheels", {}).get(key.split(".")[1]))
    v = v[0] if isinstance(v, list) else v
    return np.full(n, float(v))


def section(cols: dict[str, np.ndarray], spec: dict[str, Any], figdir: Path, out: Path,
            grid_index: Any, wilson: Any) -> list[str]:
    """HTML (a list of parts) answering the sizing question, with its picture; [] for a sweep
    that varies no wheel."""
    if not any(k in spec["grid"] for k in KEYS) or "wheels_within_limits" not in cols:
        return []
    axial = _value(spec, cols, "wheels.inertia", grid_index)
    speed = _value(spec, cols, "wheels.max_speed", grid_index)
    torque = _value(spec, cols, "wheels.max_torque", grid_index)
    ok = cols["converged"].astype(bool) & cols["wheels_within_limits"].astype(bool)
    saturated = ~cols["wheels_within_limits"].astype(bool)
    points: dict[tuple[float, float, float], np.ndarray] = {}
    for key in sorted(set(zip(axial, speed, torque))):
        points[key] = (axial == key[0]) & (speed == key[1]) & (torque == key[2])
    share = {key: ok[m].sum() / m.sum() for key, m in points.items()}
    # a cell counts when it and every cell at least as large on all three axes pass: the answer
    # cannot be a small cell that passed by luck beside larger ones that did not
    robust = {key: all(v >= TARGET for other, v in share.items()
                       if all(o >= c for o, c in zip(other, key))) for key in points}
    rows, best = [], None
    for (ia, w0, ts), m in sorted(points.items(), key=lambda kv: (kv[0][0] * kv[0][1], kv[0][2])):
        k, n = int(ok[m].sum()), int(m.sum())
        lo, hi = wilson(k, n)
        passes = k / n >= TARGET
        if robust[(ia, w0, ts)] and best is None:
            best = (ia, w0, ts, k, n, lo, hi)
        rows.append([f"{ia:g}", f"{w0:g}", f"{ia * w0:.3g}", f"{ts:g}", f"{k}/{n} ({k / n:.0%})",
                     f"{lo:.0%} – {hi:.0%}", f"{int(saturated[m].sum())}",
                     "✔" if robust[(ia, w0, ts)] else "✔ (a larger cell fails)" if passes else ""])
    if best is None and any(v >= TARGET for v in share.values()):
        answer = (f"<p><b>No wheels of this sweep meet the claims in {TARGET:.0%} of their runs as every "
                  "larger wheel does</b>: some cells passed beside larger ones that did not (marked in the "
                  "table), which is noise at this many runs per cell; more runs (random.n) will tell.</p>")
    elif best is None:
        answer = (f"<p><b>No wheels of this sweep meet the claims in {TARGET:.0%} of their runs</b>: "
                  "larger wheels, stronger motors, or a gentler law are needed.</p>")
    else:
        ia, w0, ts, k, n, lo, hi = best
        answer = (
            f"<p><b>The smallest wheels that met the claims in at least {TARGET:.0%} of their runs</b>, "
            "as did every larger wheel of the sweep (every claim the law guarantees, with every "
            f"wheel below 95 % of its no-load speed): axial inertia {ia:g} kg m², no-load speed "
            f"{w0:g} rad/s (it holds {ia * w0:.3g} N m s), stall torque {ts:g} N m: {k} of {n} runs. "
            "That is what was observed, not a guarantee: the 95 % interval of its success rate is "
            f"{lo:.0%} – {hi:.0%}; more runs per cell (random.n) narrow it.</p>")
    pic = _picture(points, ok, axial, speed, torque, figdir / "wheel-sizing.png")
    return ["<h2>Which wheels are enough?</h2>", answer,
            f'<img src="{esc(str(pic.relative_to(out)))}" alt="wheel sizing">',
            table(["I_a (kg m²)", "W0 (rad/s)", "momentum held at W0 (N m s)", "stall torque (N m)",
                   "meet the claims within limits", "95 % interval", "runs with a wheel past 95 % of W0",
                   f"≥ {TARGET:.0%}"], rows)]


def _picture(points: dict, ok: np.ndarray, axial: np.ndarray, speed: np.ndarray, torque: np.ndarray,
             path: Path) -> Path:
    """One panel per stall torque: the share of runs that meet the claims within limits over
    axial inertia x no-load speed, the cells at or above the target outlined."""
    torques = sorted(set(torque.tolist()))
    ias, w0s = sorted(set(axial.tolist())), sorted(set(speed.tolist()))
    fig, axes = plt.subplots(1, len(torques), figsize=(4.2 * len(torques), 3.8), squeeze=False)
    for c, (ax, ts) in enumerate(zip(axes[0], torques)):
        grid = np.full((len(w0s), len(ias)), np.nan)
        for (ia, w0, t), m in points.items():
            if t == ts:
                grid[w0s.index(w0), ias.index(ia)] = ok[m].mean()
        im = ax.imshow(grid, origin="lower", vmin=0, vmax=1, cmap="viridis", aspect="auto")
        for i in range(len(w0s)):
            for j in range(len(ias)):
                if np.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.0%}", ha="center", va="center",
                            color="w" if grid[i, j] < 0.6 else "k", fontsize=9)
                    if grid[i, j] >= TARGET:
                        ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="#D55E00",
                                                   lw=2.5))
        ax.set_xticks(range(len(ias)), [f"{v:g}" for v in ias])
        ax.set_yticks(range(len(w0s)), [f"{v:g}" for v in w0s])
        ax.set_xlabel("axial inertia I_a (kg m²)")
        if c == 0:
            ax.set_ylabel("no-load speed W0 (rad/s)")
        ax.set_title(f"stall torque {ts:g} N m")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.85, label="runs meeting the claims within limits")
    fig.suptitle(f"wheel sizing: outlined, at least {TARGET:.0%} of runs")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
