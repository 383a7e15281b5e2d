"""The wheel-sizing answer of a sweep over the wheels (``wheel-sizing``): which wheels meet
the law's claims, staying within their limits, in at least :data:`TARGET` of the runs, and
which is the smallest of them (the least momentum it can hold, I_a W0, then the least torque)
such that every larger wheel of the sweep passes too; with the Wilson interval of its rate,
since a cell of 20 runs at 19/20 is an observation, not a guarantee.

Two questions kept apart (where the sweep's rows carry ``feasible``, the closed-form bounds of
:mod:`spherebot_mj.checks.feasibility`): *can* these wheels meet the claims from starts like
these (the share of the starts the bounds allow, and of those, how many the law brought home
within the horizon: the rate is over the feasible starts), and *how fast* (the settling times
of the runs that converged, a column of their own). A figure draws each run's horizontal
momentum about the contact point against the most its wheels can hold, coloured by outcome.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .page import esc, table  # noqa: E402
from .table import grid_index, wilson  # noqa: E402

TARGET = 0.95
KEYS = ("wheels.inertia", "wheels.max_speed", "wheels.max_torque")


def _value(spec: dict[str, Any], cols: dict[str, np.ndarray], key: str) -> np.ndarray:
    """Per run, the value of ``key`` (its grid value, or the base's, or [set]'s)."""
    n = len(cols["run"])
    if key in spec["grid"]:
        vals = spec["grid"][key]
        ix = grid_index(cols, spec, key)
        return np.array([vals[i][0] if isinstance(vals[i], list) else vals[i] for i in ix], dtype=float)
    v = spec["set"].get(key, spec["base"].get("wheels", {}).get(key.split(".")[1]))
    v = v[0] if isinstance(v, list) else v
    return np.full(n, float(v))


def section(cols: dict[str, np.ndarray], spec: dict[str, Any], figdir: Path, out: Path) -> list[str]:
    """HTML (a list of parts) answering the sizing question, with its picture; [] for a sweep
    that varies no wheel."""
    if not any(k in spec["grid"] for k in KEYS) or "wheels_within_limits" not in cols:
        return []
    axial = _value(spec, cols, "wheels.inertia")
    speed = _value(spec, cols, "wheels.max_speed")
    torque = _value(spec, cols, "wheels.max_torque")
    ok = cols["converged"].astype(bool) & cols["wheels_within_limits"].astype(bool)
    saturated = ~cols["wheels_within_limits"].astype(bool)
    split = "feasible" in cols  # rows that carry the closed-form prediction
    feasible = cols["feasible"].astype(bool) if split else np.ones(len(ok), bool)
    settle = cols["settling_time"].astype(float) if "settling_time" in cols else np.full(len(ok), np.nan)
    points: dict[tuple[float, float, float], np.ndarray] = {}
    for key in sorted(set(zip(axial, speed, torque))):
        points[key] = (axial == key[0]) & (speed == key[1]) & (torque == key[2])
    # the rate over the starts the bounds allow (every start, for rows without the prediction)
    share = {key: ok[m & feasible].sum() / max(int((m & feasible).sum()), 1) for key, m in points.items()}
    # a cell counts when it and every cell at least as large on all three axes pass: the answer
    # cannot be a small cell that passed by luck beside larger ones that did not
    robust = {key: all(v >= TARGET for other, v in share.items()
                       if all(o >= c for o, c in zip(other, key))) for key in points}
    rows, best = [], None
    for (ia, w0, ts), m in sorted(points.items(), key=lambda kv: (kv[0][0] * kv[0][1], kv[0][2])):
        mf = m & feasible
        k, n = int(ok[mf].sum()), int(mf.sum())
        lo, hi = wilson(k, n) if n else (0.0, 1.0)
        passes = n > 0 and k / n >= TARGET
        if robust[(ia, w0, ts)] and best is None and n:
            best = (ia, w0, ts, k, n, lo, hi)
        times = settle[mf & ok]  # of those it counts: the feasible starts that met the claims
        times = times[np.isfinite(times)]
        when = f"{np.median(times):.0f} s ({times.min():.0f}–{times.max():.0f})" if times.size else "–"
        row = [f"{ia:g}", f"{w0:g}", f"{ia * w0:.3g}", f"{ts:g}"]
        if split:
            against = int((ok & m & ~feasible).sum())  # infeasible yet met the claims: a contradiction
            row += [f"{n}/{int(m.sum())}" + (f" ({against} infeasible met them!)" if against else "")]
        row += [f"{k}/{n} ({k / n:.0%})" if n else "–", f"{lo:.0%} – {hi:.0%}" if n else "–", when,
                f"{int(saturated[m].sum())}",
                "✔" if robust[(ia, w0, ts)] and n else "✔ (a larger cell fails)" if passes else ""]
        rows.append(row)
    of = "of their feasible starts" if split else "of their runs"
    if best is None and any(v >= TARGET for v in share.values()):
        answer = (f"<p><b>No wheels of this sweep meet the claims in {TARGET:.0%} {of} as every "
                  "larger wheel does</b>: some cells passed beside larger ones that did not (marked in the "
                  "table), which is noise at this many runs per cell; more runs (random.n) will tell.</p>")
    elif best is None:
        answer = (f"<p><b>No wheels of this sweep meet the claims in {TARGET:.0%} {of}</b>: "
                  "larger wheels, stronger motors, or a gentler law are needed.</p>")
    else:
        ia, w0, ts, k, n, lo, hi = best
        answer = (
            f"<p><b>The smallest wheels that met the claims in at least {TARGET:.0%} {of}</b>, "
            "as did every larger wheel of the sweep (every claim the law guarantees, with every "
            f"wheel below 95 % of its no-load speed): axial inertia {ia:g} kg m², no-load speed "
            f"{w0:g} rad/s (it holds {ia * w0:.3g} N m s), stall torque {ts:g} N m: {k} of {n} runs. "
            "That is what was observed, not a guarantee: the 95 % interval of its success rate is "
            f"{lo:.0%} – {hi:.0%}; more runs per cell (random.n) narrow it.</p>")
    parts = ["<h2>Which wheels are enough?</h2>", answer]
    if split:
        parts.append(
            "<p>A start is <i>feasible</i> for a wheel when the bounds allow it: the momentum about the "
            "contact point it holds, conserved on level ground, must sit in the wheels at the claimed end "
            "while the ball spins, within the motors' torque (less the back-EMF) and speed "
            "(<code>checks/feasibility.py</code>). No law can hold the exact claimed end from an "
            "infeasible start; the rate is over the feasible ones, and how fast the converged runs settled "
            f"is a column of its own. Of {int(feasible.sum())} feasible runs {int(ok[feasible].sum())} met "
            f"the claims; of {int((~feasible).sum())} infeasible runs {int(ok[~feasible].sum())} did"
            + _against(cols, ok, feasible) + ".</p>")
    pic = _picture(points, ok, axial, speed, torque, figdir / "wheel-sizing.png", feasible)
    parts.append(f'<img src="{esc(str(pic.relative_to(out)))}" alt="wheel sizing">')
    if split and "momentum_horizontal" in cols:
        region = _region(cols, ok, feasible, figdir / "wheel-sizing-feasible.png")
        parts.append(f'<img src="{esc(str(region.relative_to(out)))}" alt="feasible region">')
    head = ["I_a (kg m²)", "W0 (rad/s)", "momentum held at W0 (N m s)", "stall torque (N m)"]
    if split:
        head += ["feasible starts"]
    head += ["meet the claims within limits" + (" (of the feasible)" if split else ""), "95 % interval",
             "settling time of those, median (range)", "runs with a wheel past 95 % of W0",
             f"≥ {TARGET:.0%}"]
    return parts + [table(head, rows)]


def _against(cols: dict[str, np.ndarray], ok: np.ndarray, feasible: np.ndarray) -> str:
    """The clause naming the runs that met the claims from a start the bound calls infeasible:
    how far past the bound they were, and how long their motors sat at their limits."""
    against = ok & ~feasible
    if not against.any() or "momentum_horizontal" not in cols:
        return ""
    held = cols["momentum_horizontal"].astype(float)[against]
    margin = held / cols["horizontal_limit"].astype(float)[against]
    sat = (cols["saturated_fraction"].astype(float)[against] if "saturated_fraction" in cols
           else np.full(int(against.sum()), np.nan))
    return (f", against the bound: at {', '.join(f'{m:.0%}' for m in margin)} of their wheels' limit, "
            f"with a motor at its limit in {', '.join(f'{v:.0%}' for v in sat)} of the samples (the claims "
            "hold within their tolerances, 1 cm and 0.01 rad/s, which leave the bound's edge a little room)")


def _region(cols: dict[str, np.ndarray], ok: np.ndarray, feasible: np.ndarray, path: Path) -> Path:
    """Left: each run's |M_h| (N m s) against the most its wheels hold at the claimed end (the
    closed form, where one applies), coloured by outcome: the diagonal is the bound. Right: the
    same runs' margin (|M_h| over that limit) against their settling time, those that never settled
    drawn at the horizon: feasibility on one axis, how fast on the other."""
    x, y = cols["horizontal_limit"].astype(float), cols["momentum_horizontal"].astype(float)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.5, 4.4))
    settle = cols["settling_time"].astype(float) if "settling_time" in cols else np.full(len(x), np.nan)
    ratio = y / x
    horizon = float(np.nanmax(settle)) if np.isfinite(settle).any() else 1.0
    shown = np.where(ok & np.isfinite(settle), settle, 1.08 * horizon)
    for mask, colour, marker, label in (
            (feasible & ok, "#009E73", "o", "feasible, met the claims"),
            (feasible & ~ok, "#E69F00", "o", "feasible, missed them"),
            (~feasible & ~ok, "#555555", "x", "infeasible, missed them"),
            (~feasible & ok, "#CC79A7", "*", "infeasible, met them (against the bound)")):
        if mask.any():
            ax.scatter(x[mask], y[mask], s=18, c=colour, marker=marker, label=f"{label} ({int(mask.sum())})")
            bx.scatter(ratio[mask], shown[mask], s=18, c=colour, marker=marker)
    top = 1.25 * float(np.nanmax(x)) if np.isfinite(x).any() else 1.0
    ax.plot([0, top], [0, top], "k--", lw=1, label="|M_h| = the wheels' limit")
    ax.set_xlim(0, top)
    ax.set_xlabel("the most |M_h| the wheels hold at the claimed end (N m s)")
    ax.set_ylabel("the start's |M_h| about the contact point (N m s)")
    ax.set_title("feasible region: below the diagonal")
    ax.legend(fontsize=7, loc="upper right")
    bx.axvline(1.0, color="k", ls="--", lw=1)
    bx.axhline(horizon * 1.04, color="#999999", lw=0.8)
    bx.set_xlim(0, min(2.5, float(np.nanmax(ratio)) * 1.05) if np.isfinite(ratio).any() else 2.5)
    bx.set_xlabel("the start's |M_h| over the wheels' limit (1: the bound)")
    bx.set_ylabel("settling time (s); above the line: never settled")
    bx.set_title("how fast, against how near the bound")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def _picture(points: dict, ok: np.ndarray, axial: np.ndarray, speed: np.ndarray, torque: np.ndarray,
             path: Path, feasible: np.ndarray) -> Path:
    """One panel per stall torque: the share of the feasible runs that meet the claims within
    limits over axial inertia x no-load speed, the cells at or above the target outlined."""
    torques = sorted(set(torque.tolist()))
    ias, w0s = sorted(set(axial.tolist())), sorted(set(speed.tolist()))
    fig, axes = plt.subplots(1, len(torques), figsize=(4.2 * len(torques), 3.8), squeeze=False)
    for c, (ax, ts) in enumerate(zip(axes[0], torques)):
        grid = np.full((len(w0s), len(ias)), np.nan)
        for (ia, w0, t), m in points.items():
            if t == ts:
                mf = m & feasible
                grid[w0s.index(w0), ias.index(ia)] = ok[mf].mean() if mf.any() else np.nan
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
