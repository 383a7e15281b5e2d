"""The sweep report's "What the robot believes": for a sweep whose laws read the estimate
(``[sensing] state = "estimated"``; the rows' belief columns, :mod:`spherebot_mj.sweeps.belief`),
how often the claims hold on the truth, how often the robot believes they hold, and how often
it believes they hold when they do not (false confidence), overall, per cell of the grid and
along each swept parameter, with a figure.

False confidence is the number a builder needs: a robot that believes it is home stops there,
and nothing in it knows otherwise. It is given two ways: over all runs (how often a run ends
so), and over the runs that believe they succeeded (how far to trust the robot's own verdict).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .page import esc, img, table  # noqa: E402
from .table import grid_index, grid_points, wilson  # noqa: E402


def _flag(cols: dict[str, np.ndarray], key: str) -> np.ndarray:
    """A True/False column as booleans (missing values, or a missing column: False)."""
    v = cols.get(key)
    if v is None:
        return np.zeros(len(cols["run"]), bool)
    return np.array([x is True or x == "True" or (isinstance(x, np.bool_) and bool(x)) for x in v])


def _label(key: str, value: Any) -> str:
    """A grid value in a few words: the floor by its patches, a bias by its size, fixes by rate."""
    if key == "ground.patches":
        if not value:
            return "plain floor"
        mus = sorted({p[4] for p in value if len(p) > 4})
        friction = ", ".join(f"{m:g}" for m in mus)
        return f"{len(value)} patch{'es' if len(value) > 1 else ''} (friction {friction})"
    if key == "sensing.fix_rate":
        return "no fixes" if not value else f"fixes {value:g} Hz"
    if key in ("sensing.gyro_bias", "sensing.accel_bias") and isinstance(value, list):
        size = max(abs(float(x)) for x in value)
        what = "gyro" if "gyro" in key else "accel"
        if not size:
            return f"no {what} bias"
        return (f"gyro bias {math.degrees(size):.2g} deg/s" if what == "gyro"
                else f"accel bias {size:.2g} m/s²")
    if key == "controller.law":
        return f"law {value}"
    name = key.split(".")[-1]
    return f"{name} {value:g}" if isinstance(value, (int, float)) else f"{name} {value}"


def _cells(cols: dict[str, np.ndarray], spec: dict[str, Any]) -> list[tuple[str, np.ndarray]]:
    """(label, mask) per grid point, in the grid's order (the whole sweep without a grid)."""
    grid = list(spec["grid"])
    if not grid:
        return [("all runs", np.ones(len(cols["run"]), bool))]
    return [(", ".join(_label(g, v) for g, v in zip(grid, values)), m)
            for values, m in grid_points(cols, spec)]


def _pct(k: int, n: int) -> str:
    return f"{k / n:.0%}" if n else "–"


def section(cols: dict[str, np.ndarray], spec: dict[str, Any], figdir: Path, out: Path) -> list[str]:
    """HTML (a list of parts) of the belief against the truth, with its figure; [] for a sweep
    whose rows carry no belief (every law read the truth)."""
    if "false_confidence" not in cols:
        return []
    est = np.isfinite(cols["belief_fixes"].astype(float)) if "belief_fixes" in cols else np.zeros(0, bool)
    stopped = _flag(cols, "diverged") | _flag(cols, "law_failed")
    est = est | stopped  # a run that stopped believes nothing at the end (its columns are empty)
    n = int(est.sum())
    if not n:
        return []
    holds, believes = _flag(cols, "converged"), _flag(cols, "believes_converged")
    false = _flag(cols, "false_confidence")
    k, b, f = int((holds & est).sum()), int((believes & est).sum()), int((false & est).sum())
    lo, hi = wilson(f, n)
    pos_false = _flag(cols, "believes_position_holds") & ~_flag(cols, "position_holds") & est
    true_d = cols["final_position_error"].astype(float)
    believed_d = cols["believed_final_position_error"].astype(float)
    parts = ["<h2>What the robot believes</h2>",
             f"<p>In {n} of these runs the law read no exact state: it read what the built-in estimator "
             "believed (an IMU in the shell, no-slip odometry, position fixes where the run has them). "
             "Each run's claims are judged on the truth, as everywhere in this report, and also as the "
             "robot itself judges them from its belief, over the same tail and tolerances.</p>",
             f"<p class='finding' style='font-size:1.25em;border:2px solid #b00;padding:0.6em'><b>False "
             f"confidence: in {f} of {n} runs ({_pct(f, n)}, 95 % interval {lo:.0%} – {hi:.0%}) the robot "
             "believes the claims its law guarantees hold, and on the truth they do not.</b> That is "
             f"{f} of the {b} runs that believe they succeeded ({_pct(f, b)}): when this robot believes it "
             f"is done, it is wrong {_pct(f, b)} of the time.</p>",
             f"<p>The claims hold on the truth in {k} of {n} runs ({_pct(k, n)}); the robot believes they "
             f"hold in {b} ({_pct(b, n)}); it believes they fail though they hold in "
             f"{int((holds & ~believes & est).sum())}. "
             f"{_position_sentence(pos_false, true_d, believed_d, cols)}"
             "</p>"]
    cells = _cells(cols, spec)
    rows, classes, rates = [], [], []
    for label, m in cells:
        m = m & est
        nn = int(m.sum())
        if not nn:
            continue
        kk, bb, ff = int((holds & m).sum()), int((believes & m).sum()), int((false & m).sum())
        gap = cols["belief_final_gap"].astype(float)[m]
        att = cols["belief_final_attitude_error_deg"].astype(float)[m]
        head = np.abs(cols["belief_final_heading_error_deg"].astype(float)[m]) if (
            "belief_final_heading_error_deg" in cols) else np.full(nn, np.nan)
        rows.append([esc(label), str(nn), f"{kk} ({_pct(kk, nn)})", f"{bb} ({_pct(bb, nn)})",
                     f"<b>{ff}</b> ({_pct(ff, nn)})", _median(gap, "m"), _median(att, "deg"),
                     _median(head, "deg")])
        classes.append(["", "", "", "", "fail" if ff else "pass", "", "", ""])
        rates.append((label, ff, nn))
    parts += _claims_table(cols, est)
    parts.append(f"<p>{_worst_sentence(rates)} Per cell of the grid (median end gaps between belief "
                 "and truth: the believed centre from the true one; the believed line of sight Z_b "
                 "from the true one, which for a tilted Z_b includes the heading error; and the "
                 "heading error itself, about the vertical, which the accelerometer cannot see):</p>")
    parts.append(table(["cell", "runs", "claims hold (truth)", "robot believes they hold",
                        "false confidence (believes, and they do not)", "end gap, position",
                        "end gap, line of sight", "end gap, heading"], rows, classes))
    parts += _factors(cols, spec, est, holds, believes, false)
    tol = spec["set"].get("checks.position_tolerance",
                          spec["base"].get("checks", {}).get("position_tolerance"))
    fig = _figure(cells, est, holds, believes, false, true_d, believed_d, tol, figdir)
    parts += ["<p>Left: per cell, the share of its runs whose claims hold on the truth, that believe they "
              "hold, and with false confidence. Right: each run's believed final distance from the target "
              "against the true one (below the dashed lines: within the position tolerance).</p>",
              img(str(fig.relative_to(out)), "belief against truth")]
    return parts


def _claims_table(cols: dict[str, np.ndarray], est: np.ndarray) -> list[str]:
    """Claim by claim, over every run: holds on the truth, believed, believed and not holding."""
    rows = []
    for c in ("position", "spin", "line_of_sight"):
        if f"believes_{c}_holds" not in cols or f"{c}_holds" not in cols:
            continue
        h, b = _flag(cols, f"{c}_holds") & est, _flag(cols, f"believes_{c}_holds") & est
        n = int(est.sum())
        rows.append([esc(c.replace("_", " ")), f"{int(h.sum())} ({_pct(int(h.sum()), n)})",
                     f"{int(b.sum())} ({_pct(int(b.sum()), n)})", f"<b>{int((b & ~h).sum())}</b>",
                     str(int((h & ~b).sum()))])
    return ["<p>Claim by claim, over all these runs (each claim judged on every run, whether or not its "
            "law guarantees it: the paper's law guarantees position and spin only):</p>",
            table(["claim", "holds (truth)", "the robot believes it holds", "believes it, and it does not",
                   "holds, and the robot believes not"], rows)] if rows else []


def _median(x: np.ndarray, unit: str) -> str:
    x = x[np.isfinite(x)]
    return f"{np.median(x):.2g} {unit}" if len(x) else "–"


def _position_sentence(pos_false: np.ndarray, true_d: np.ndarray, believed_d: np.ndarray,
                       cols: dict[str, np.ndarray]) -> str:
    p = int(pos_false.sum())
    if not p:
        return "No run believed itself within the position tolerance of the target when it was not."
    d, bd = true_d[pos_false], believed_d[pos_false]
    j = int(np.nanargmax(d))
    return (f"In {p} runs the robot believed itself within the position tolerance of the target when it "
            f"was not: there it ended a median {np.nanmedian(d):.3g} m from the target, at most "
            f"{d[j]:.3g} m (run {int(cols['run'][pos_false][j])}, which believed it was {bd[j]:.2g} m away).")


def _worst_sentence(rates: list[tuple[str, int, int]]) -> str:
    """The cell(s) with the highest rate of false confidence, from (label, false, runs) per cell."""
    top = max((ff / nn for _, ff, nn in rates), default=0.0)
    if not top:
        return "No cell of the grid has a run with false confidence."
    worst = [(label, ff, nn) for label, ff, nn in rates if ff / nn == top]
    if len(worst) == 1:
        label, ff, nn = worst[0]
        return f"The most false confidence: {esc(label)}, {ff} of {nn} runs."
    return (f"The most false confidence, {top:.0%} of the runs, in {len(worst)} of the {len(rates)} cells: "
            + "; ".join(esc(label) for label, _, _ in worst) + ".")


def _factors(cols: dict[str, np.ndarray], spec: dict[str, Any], est: np.ndarray,
             holds: np.ndarray, believes: np.ndarray, false: np.ndarray) -> list[str]:
    """Along each swept parameter (aggregated over the others): the rates, in a table."""
    rows = []
    for key in spec["grid"]:
        ix = grid_index(cols, spec, key)
        for i, v in enumerate(spec["grid"][key]):
            m = (ix == i) & est
            nn = int(m.sum())
            if nn:
                ff = int((false & m).sum())
                rows.append([esc(key), esc(_label(key, v)), str(nn), _pct(int((holds & m).sum()), nn),
                             _pct(int((believes & m).sum()), nn), f"<b>{ff}</b> ({_pct(ff, nn)})",
                             _pct(ff, int((believes & m).sum()))])
    if not rows:
        return []
    return ["<p>Along each swept parameter, aggregated over the others (the last column: of the runs "
            "that believe they succeeded, the share that did not):</p>",
            table(["parameter", "value", "runs", "claims hold (truth)", "robot believes they hold",
                   "false confidence", "wrong when it believes it is done"], rows)]


def _figure(cells: list[tuple[str, np.ndarray]], est: np.ndarray, holds: np.ndarray, believes: np.ndarray,
            false: np.ndarray, true_d: np.ndarray, believed_d: np.ndarray, tol: float | None,
            figdir: Path) -> Path:
    """Left: per cell, the share of runs whose claims hold on the truth, that believe they hold,
    and with false confidence. Right: each run's believed distance from the target against the
    true one, false confidence in red."""
    cells = [(label, m & est) for label, m in cells if (m & est).any()]
    h = max(4.0, 0.32 * len(cells) + 1.5)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(15, h), gridspec_kw={"width_ratios": [1.5, 1]})
    y = np.arange(len(cells))
    rate = {name: np.array([(mask & m).sum() / m.sum() for _, m in cells])
            for name, mask in (("holds", holds), ("believes", believes), ("false", false))}
    ax.barh(y - 0.27, rate["holds"], 0.27, color="tab:green", label="claims hold (truth)")
    ax.barh(y, rate["believes"], 0.27, color="tab:blue", label="robot believes they hold")
    ax.barh(y + 0.27, rate["false"], 0.27, color="tab:red", label="false confidence")
    ax.set_yticks(y, [label for label, _ in cells], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the cell's runs")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("per cell: truth, belief, and false confidence")
    ok = est & np.isfinite(true_d) & np.isfinite(believed_d)
    tiny = 1e-6
    for mask, colour, marker, name in ((ok & holds, "tab:green", "o", "claims hold"),
                                       (ok & ~holds & ~false, "0.5", "o", "claims fail, and it knows"),
                                       (ok & false, "tab:red", "x", "false confidence")):
        bx.scatter(np.maximum(believed_d[mask], tiny), np.maximum(true_d[mask], tiny), s=18, c=colour,
                   marker=marker, label=f"{name} ({int(mask.sum())})")
    lim = [tiny, max(1.0, float(np.nanmax(np.r_[true_d[ok], believed_d[ok], 1.0])))]
    bx.plot(lim, lim, "k:", lw=0.8, label="belief = truth")
    if tol:
        bx.axvline(tol, color="tab:blue", lw=0.8, ls="--", label=f"position tolerance {tol:g} m, believed")
        bx.axhline(tol, color="tab:green", lw=0.8, ls="--", label=f"position tolerance {tol:g} m, true")
    bx.set_xscale("log")
    bx.set_yscale("log")
    bx.set_xlabel("believed final distance from the target (m)")
    bx.set_ylabel("true final distance from the target (m)")
    bx.set_title("where it believes it is, and where it is")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    path = figdir / "belief.png"
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
