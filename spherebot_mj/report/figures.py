"""The report's figures (matplotlib, Agg; laid out and saved by :mod:`.plotting`). Each function
saves one PNG and returns its path.

Inputs are stored trajectories and the analysis dict; no figure simulates.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.ticker import NullFormatter

from ..checks import metrics
from ..sim.trajectory import Trajectory
from ..validation.studies import gaps
from .plotting import save, subplots

STYLE = {
    "paper": {"color": "#1f77b4", "ls": "--", "lw": 1.6, "label": "paper model"},
    "rolling": {"color": "#2ca02c", "ls": "-.", "lw": 1.6, "label": "rolling model"},
    "mujoco": {"color": "#d62728", "ls": "-", "lw": 1.2, "label": "MuJoCo"},
}
Runs = dict[str, Trajectory]


def _each(runs: Runs):
    """(trajectory, line style) of each model present, in a fixed order; a run that stopped
    early (its partial trajectory) says where in its label."""
    for m in ("paper", "rolling", "mujoco"):
        if m in runs:
            tr, st = runs[m], STYLE[m]
            if tr.info.get("partial") and len(tr):
                st = {**st, "label": f"{st['label']} (stopped at t = {tr.t[-1]:.3g} s)"}
            yield tr, st


def _time_axis(ax: Any, ylabel: str, *, legend: bool = True) -> None:
    """Label, grid and legend of a plot over time, as every time-series figure has them."""
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    if legend:
        ax.legend(fontsize=8)


def _positive(y: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    return np.maximum(y, floor)


def attitude_response(runs: Runs, name: str, path: Path) -> Path:
    """The paper's time-response figure: w components and r3 components, all models."""
    fig, axes = subplots(2, 3, sharex=True, axes=(2.75, 1.95), margins=(0.85, 0.55, 0.12, 0.65),
                         gaps=(0.85, 0.4))
    for tr, st in _each(runs):
        for k in range(3):
            axes[0, k].plot(tr.t, tr.angular_velocity[:, k], **st)
            axes[1, k].plot(tr.t, tr.rotation[:, 2, k], **st)
    for k in range(3):
        axes[0, k].set_ylabel(f"$\\omega_{k + 1}$ (rad/s)")
        axes[1, k].set_ylabel(f"$r_{{3{k + 1}}}$")
        axes[1, k].set_xlabel("time (s)")
        for ax in axes[:, k]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(f"{name}: time response of the attitude (body angular velocity, third row of R)")
    return save(fig, path)


def xy_path(runs: Runs, name: str, path: Path) -> Path:
    fig, ax = subplots(axes=(4.65, 4.25), margins=(0.78, 0.55, 0.12, 0.33))
    for tr, st in _each(runs):
        ax.plot(tr.position[:, 0], tr.position[:, 1], **st)
    first = next(iter(runs.values()))
    _draw_ground(ax, first.scenario)
    ax.plot(*first.position[0, :2], "ko", label="start")
    ax.plot(0, 0, marker="*", color="k", ms=12, ls="none", label="target (origin)")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    # the ground's limits are fixed (the paths' extent): keep them, and shape the box instead
    ax.set_aspect("equal", adjustable="datalim" if first.scenario.ground.plain else "box")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: (x, y) path of the centre")
    return save(fig, path, tight=not first.scenario.ground.plain)  # a box of the ground's shape


def _draw_ground(ax: Any, s: Any) -> None:
    """The floor's patches (yellow, as in the videos) and obstacles (grey) under a path, clipped
    to the paths' extent."""
    g = s.ground
    if g.plain:
        return
    from matplotlib.patches import Rectangle
    from matplotlib.transforms import Affine2D

    from ..sim.model import OBSTACLE_RGBA, PATCH_RGBA

    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for i, (a0, b0, a1, b1, _) in enumerate(g.patches):
        ax.add_patch(Rectangle((a0, b0), a1 - a0, b1 - b0, color=PATCH_RGBA[:3], alpha=0.45, lw=0, zorder=0,
                               label="patches (friction " + ", ".join(f"{p[4]:g}" for p in g.patches) + ")"
                               if i == 0 else None))
    for i, (x, y, length, width, _, yaw) in enumerate(g.obstacles):
        box = Rectangle((x - 0.5 * length, y - 0.5 * width), length, width, color=OBSTACLE_RGBA[:3], lw=0,
                        zorder=0,
                        label="obstacles (" + ", ".join(f"{o[4] * 100:g} cm" for o in g.obstacles) + " high)"
                        if i == 0 else None)
        box.set_transform(Affine2D().rotate_deg_around(x, y, yaw) + ax.transData)
        ax.add_patch(box)
    if s.bumps:
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Circle

        from ..sim.model import BUMP_RGBA

        rho = 0.25 * g.roughness_wavelength
        discs = [Circle((bx, by), rho) for bx, by, _, _ in s.bumps
                 if x0 - rho <= bx <= x1 + rho and y0 - rho <= by <= y1 + rho]
        ax.add_collection(PatchCollection(discs, facecolor=BUMP_RGBA[:3], alpha=0.5, lw=0, zorder=0))
        ax.plot([], [], "o", color=BUMP_RGBA[:3], alpha=0.5,
                label=f"bumps up to {g.roughness_amplitude * 100:g} cm")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def errors(runs: Runs, name: str, path: Path, tol: dict[str, float]) -> Path:
    """Position error and spin error, log scale, with the claims' tolerances."""
    fig, axes = subplots(1, 2, axes=(4.25, 3.1), margins=(0.82, 0.55, 0.12, 0.5), gaps=(0.95, 0))
    for tr, st in _each(runs):
        axes[0].semilogy(tr.t, _positive(metrics.position_error(tr)), **st)
        axes[1].semilogy(tr.t, _positive(metrics.spin_error(tr)), **st)
    axes[0].axhline(tol["position"], color="gray", lw=1, ls=":", label="tolerance")
    axes[1].axhline(tol["spin"], color="gray", lw=1, ls=":", label="tolerance")
    _time_axis(axes[0], "position error |(x, y)| (m)")
    _time_axis(axes[1], "spin error |R ω − e3| (rad/s)")
    fig.suptitle(f"{name}: convergence of position and spin (the proof's guarantees)")
    return save(fig, path)


def line_of_sight(runs: Runs, name: str, path: Path, expected: str, tol_deg: float) -> Path:
    fig, ax = subplots(axes=(6.2, 3.1), margins=(0.7, 0.55, 0.12, 0.33))
    for tr, st in _each(runs):
        ax.plot(tr.t, metrics.los_tilt_deg(tr), **st)
    target = 0.0 if expected == "up" else 180.0
    ax.axhspan(target - tol_deg, target + tol_deg, color="gray", alpha=0.25,
               label=f"the law's claim: {target:g}° ± {tol_deg:g}°")
    ax.set_ylim(-5, 185)
    ax.set_yticks([0, 30, 60, 90, 120, 150, 180])
    _time_axis(ax, "tilt of Z_b from Z_i (deg)")
    ax.set_title(f"{name}: line-of-sight tilt")
    return save(fig, path)


LAW_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2")


def laws_tilt(runs: dict[str, Runs], laws: dict[str, str], path: Path) -> Path:
    """Line-of-sight tilt over time of every scenario, one colour per law and one line style per
    scenario of that law: MuJoCo bold, the rolling model faint beside it (the two overlay where
    contact behaves as rolling). The legend, one entry a scenario, stands right of the plot."""
    fig, ax = subplots(axes=(6.4, 3.25), margins=(0.7, 0.55, 2.45, 0.33))
    colors = {law: LAW_COLORS[i % len(LAW_COLORS)] for i, law in enumerate(dict.fromkeys(laws.values()))}
    styles = ("-", "--", "-.", ":")
    k: dict[str, int] = {}
    for n, r in runs.items():
        law = laws[n]
        ls = styles[k.setdefault(law, 0) % len(styles)]
        k[law] += 1
        for m, lw, alpha in (("mujoco", 1.6, 1.0), ("rolling", 1.0, 0.45)):
            if m in r:
                ax.plot(r[m].t, metrics.los_tilt_deg(r[m]), color=colors[law], ls=ls, lw=lw, alpha=alpha,
                        label=f"{n} ({law})" if m == "mujoco" or "mujoco" not in r else None)
    ax.set_ylim(-5, 185)
    ax.set_yticks([0, 30, 60, 90, 120, 150, 180])
    _time_axis(ax, "tilt of Z_b from Z_i (deg)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              title="scenario (law)", title_fontsize=7)
    ax.set_title("line of sight under each law (0° = Z_b up); bold: MuJoCo, faint: rolling model",
                 fontsize=10)
    return save(fig, path)


def lyapunov(runs: Runs, name: str, path: Path) -> Path:
    fig, ax = subplots(axes=(6.2, 3.1), margins=(0.82, 0.55, 0.5, 0.33))
    for tr, st in _each(runs):
        V = metrics.lyapunov_function(tr)
        if V is not None:
            ax.semilogy(tr.t, _positive(V, 1e-16), **st)
    _time_axis(ax, "V = ½ eᵀJe + ½ kp (x² + y²)  (J)")
    ax.set_title(f"{name}: Lyapunov function (non-increasing along the paper's model)")
    return save(fig, path)


def torques(runs: Runs, name: str, path: Path) -> Path:
    fig, axes = subplots(1, 3, sharex=True, axes=(2.75, 2.8), margins=(0.78, 0.55, 0.12, 0.65), gaps=(0.8, 0))
    for tr, st in _each(runs):
        for k in range(3):
            axes[k].plot(tr.t, tr.torque[:, k], **st)
    for k, ax in enumerate(axes):
        ax.set_title(f"$\\tau_{k + 1}$ (body {'xyz'[k]})")
        _time_axis(ax, "N m", legend=k == 0)
    fig.suptitle(f"{name}: control torques")
    return save(fig, path)


def contact(runs: Runs, name: str, path: Path, mu: float, slip_tol: float) -> Path:
    """Slip speed, and friction utilization against the rolling model's mu_required / mu."""
    mj = runs["mujoco"]
    fig, axes = subplots(1, 2, axes=(4.25, 3.1), margins=(0.78, 0.55, 0.12, 0.5), gaps=(0.95, 0))
    axes[0].semilogy(mj.t, _positive(mj.extras["slip_speed"], 1e-9), **STYLE["mujoco"])
    axes[0].axhline(slip_tol, color="gray", ls=":", label="no-slip tolerance")
    axes[1].plot(mj.t, mj.extras["friction_utilization"], label="MuJoCo |F_t| / (μ F_n)",
                 color=STYLE["mujoco"]["color"])
    if "rolling" in runs:
        ro = runs["rolling"]
        axes[1].plot(ro.t, ro.extras["mu_required"] / mu, color=STYLE["rolling"]["color"], ls="--",
                     label="rolling model: μ_required / μ")
    axes[1].axhline(1.0, color="k", lw=0.8, ls=":", label="edge of the friction cone")
    _time_axis(axes[0], "slip speed at the contact (m/s)")
    _time_axis(axes[1], "friction utilization")
    fig.suptitle(f"{name}: does no-slip hold? (μ = {mu:g})")
    return save(fig, path)


def differences(runs: Runs, name: str, path: Path) -> Path:
    fig, axes = subplots(1, 3, sharex=True, axes=(2.97, 2.95), margins=(0.82, 0.55, 0.12, 0.5), gaps=(0.9, 0))
    pairs = [("mujoco", "rolling", "#2ca02c"), ("mujoco", "paper", "#1f77b4"),
             ("rolling", "paper", "#9467bd")]
    for a, b, color in pairs:
        if a in runs and b in runs:
            g = gaps(runs[a], runs[b])
            t = runs[a].t[: len(g["position"])]
            for ax, k in zip(axes, ("position", "attitude_deg", "angular_velocity")):
                ax.semilogy(t, _positive(g[k]), color=color, label=f"{a} − {b}")
    labels = ("position gap (m)", "attitude gap (deg)", "angular velocity gap (rad/s)")
    for i, (ax, lab) in enumerate(zip(axes, labels)):
        _time_axis(ax, lab, legend=i == 0)
    fig.suptitle(f"{name}: where the models part")
    return save(fig, path)


def mass_study(rows: list[dict[str, Any]], name: str, path: Path) -> Path:
    fig, ax = subplots(axes=(5.8, 3.45), margins=(0.78, 0.58, 0.12, 0.85))
    m = np.array([r["mass"] for r in rows])
    for key, color, label in (("mujoco-paper", "#1f77b4", "MuJoCo vs paper model"),
                              ("mujoco-rolling", "#2ca02c", "MuJoCo vs rolling model"),
                              ("rolling-paper", "#9467bd", "rolling vs paper model")):
        y = np.array([r.get(f"{key}_max_position", np.nan) for r in rows])
        ax.loglog(m, _positive(y), "o-", color=color, label=label)
    ax.set_xlabel("robot mass m (kg)")
    ax.set_ylabel("max position gap over the run (m)")
    ax.grid(alpha=0.3, which="both")
    sec = ax.secondary_xaxis("top", functions=(lambda x: x * rows[0]["mr2_over_J1"] / rows[0]["mass"],
                                               lambda y: y * rows[0]["mass"] / rows[0]["mr2_over_J1"]))
    sec.set_xlabel("m r² / J1")
    ax.legend(fontsize=8)
    fig.suptitle(f"{name}: the gap to the paper's model grows with m r² / J", fontsize=11)
    return save(fig, path)


def numerics(study: dict[str, Any], name: str, path: Path) -> Path | None:
    """The convergence plot of the numerics study; None when no run of it could be a reference."""
    if study["reference"] is None:
        return None
    fig, ax = subplots(axes=(5.8, 3.45), margins=(0.82, 0.58, 0.12, 0.33))
    rows = [r for r in study["rows"] if r["status"] == "ok"]
    for integ in sorted({r["integrator"] for r in rows}):
        rs = sorted((r for r in rows if r["integrator"] == integ), key=lambda r: r["timestep"])
        rs = [r for r in rs if r.get("max_position_diff", 0.0) > 0]  # the reference is 0
        ax.loglog([r["timestep"] * 1e3 for r in rs], [r["max_position_diff"] for r in rs], "o-",
                  label=integ)
    ref = study["reference"]
    steps = sorted({r["timestep"] * 1e3 for r in rows})  # the steps run, labelled as they read (0.5, 1, 2)
    ax.set_xticks(steps, labels=[f"{t:g}" for t in steps])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("timestep (ms)")
    ax.set_ylabel("max position difference from the reference (m)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: convergence (reference {ref['integrator']} at "
                 f"{ref['timestep'] * 1e3:g} ms)", fontsize=10)
    return save(fig, path)


WHEEL_COLORS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9")


def _motor_curve(ax: Any, tr: Any, w: Any) -> None:
    """The motors' operating points (wheel speed, torque), one colour a wheel, inside the DC
    motor's envelope: |q| <= stall torque, and speeding a wheel up at most
    stall (1 - |W| / no-load speed)."""
    for i in range(tr.wheel_speed.shape[1]):
        ax.plot(tr.wheel_speed[:, i], tr.motor_torque[:, i], ".", ms=1.5, alpha=0.5,
                color=WHEEL_COLORS[i % len(WHEEL_COLORS)])
    if np.isfinite(w.max_torque) and np.isfinite(w.max_speed):
        T, W0 = w.max_torque, w.max_speed
        ax.plot([-W0, 0, W0, W0, 0, -W0, -W0], [T, T, 0, -T, -T, 0, T], color="k", lw=1.0,
                label="DC motor's envelope")
        ax.legend(loc="lower left", fontsize=8)  # outside the envelope: empty
    ax.axhline(0, color="0.6", lw=0.6)
    ax.axvline(0, color="0.6", lw=0.6)
    ax.set_xlabel("wheel speed (rad/s)")
    ax.set_ylabel("motor torque (N m)")
    ax.set_title(f"operating points ({STYLE[tr.model]['label'] if tr.model in STYLE else tr.model})",
                 fontsize=10)
    ax.grid(alpha=0.3)


def wheels(runs: Runs, name: str, path: Path) -> Path | None:
    """Wheel speeds and motor torques over time against their limits (MuJoCo solid, the
    rolling model dashed): can real wheels make the torque the law asks for?"""
    runs = {m: tr for m, tr in runs.items() if tr.scenario.wheels is not None and len(tr)}
    if not runs:
        return None
    w = next(iter(runs.values())).scenario.wheels
    assert w is not None
    fig, axes = subplots(1, 3, gridspec_kw={"width_ratios": [1, 1, 0.8]}, axes=(3.65, 3.4),
                         margins=(0.82, 0.55, 0.12, 0.55), gaps=(0.85, 0))
    axes[1].sharex(axes[0])
    for m, ls, lw in (("mujoco", "-", 1.3), ("rolling", "--", 1.0)):
        tr = runs.get(m)
        if tr is None:
            continue
        for i in range(tr.wheel_speed.shape[1]):
            color = WHEEL_COLORS[i % len(WHEEL_COLORS)]
            label = f"wheel {i}" if m == "mujoco" or "mujoco" not in runs else None
            axes[0].plot(tr.t, tr.wheel_speed[:, i], color=color, ls=ls, lw=lw, label=label)
            axes[1].plot(tr.t, tr.motor_torque[:, i], color=color, ls=ls, lw=lw, label=label)
    if np.isfinite(w.max_speed):
        for sign in (1, -1):
            axes[0].axhline(sign * w.max_speed, color="k", lw=1.0,
                            label="no-load speed" if sign > 0 else None)
            axes[0].axhline(sign * 0.95 * w.max_speed, color="k", lw=0.8, ls=":",
                            label="95 %: the within-limits bound" if sign > 0 else None)
    if np.isfinite(w.max_torque):
        for sign in (1, -1):
            axes[1].axhline(sign * w.max_torque, color="k", lw=1.0,
                            label="stall torque" if sign > 0 else None)
    _time_axis(axes[0], "wheel speed relative to the shell (rad/s)")
    _time_axis(axes[1], "motor torque (N m)")
    _motor_curve(axes[2], runs.get("mujoco", next(iter(runs.values()))), w)
    fig.suptitle(f"{name}: the wheels against their limits (MuJoCo solid, rolling model dashed)")
    return save(fig, path)


def belief(runs: Runs, name: str, path: Path) -> Path | None:
    """What the robot believed against the truth (MuJoCo's run on the estimated state): the
    position error as it is and as the robot believes it, with the gap between them; the line of
    sight's tilt, true and believed, and the believed attitude's heading error."""
    from ..checks import belief as bf

    tr = runs.get("mujoco")
    if tr is None or not bf.has_belief(tr) or not len(tr):
        return None
    fig, axes = subplots(1, 2, axes=(4.25, 3.1), margins=(0.82, 0.55, 0.12, 0.5), gaps=(0.95, 0))
    believed = np.hypot(*tr.extras["belief_position"].T)
    axes[0].semilogy(tr.t, _positive(metrics.position_error(tr)), color="#d62728", label="true (MuJoCo)")
    axes[0].semilogy(tr.t, _positive(believed), color="#0072b2", ls="--", label="as the robot believes")
    axes[0].semilogy(tr.t, _positive(bf.gap(tr)), color="#555555", lw=1, ls=":", label="belief − truth")
    axes[0].axhline(tr.scenario.checks.position_tolerance, color="gray", lw=1, ls="-.", label="tolerance")
    _time_axis(axes[0], "distance from the target (m)")
    Rb = tr.extras["belief_rotation"]
    axes[1].plot(tr.t, metrics.los_tilt_deg(tr), color="#d62728", label="tilt of Z_b, true")
    axes[1].plot(tr.t, np.degrees(np.arccos(np.clip(Rb[:, 2, 2], -1, 1))), color="#0072b2", ls="--",
                 label="tilt of Z_b, believed")
    axes[1].plot(tr.t, np.abs(bf.heading_error_deg(tr)), color="#009e73", lw=1, label="heading error, |deg|")
    _time_axis(axes[1], "angle (deg)")
    fig.suptitle(f"{name}: what the robot believes (its law reads the estimate) against the truth")
    return save(fig, path)
