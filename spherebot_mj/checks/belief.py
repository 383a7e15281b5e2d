"""What the robot believed, against the truth: the claims judged as the robot would judge them
from its own estimate, the gap between belief and truth, and how fast it grew.

For a MuJoCo run whose law read the estimate (``[sensing] state = "estimated"``); the
trajectory's ``belief_*`` extras are the estimator's state on the output grid
(:mod:`spherebot_mj.sim.sensed`). The claims on the truth stay what
:mod:`spherebot_mj.checks.metrics` says; these are the robot's own view of them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import measures
from ..sim.trajectory import Trajectory


def has_belief(tr: Trajectory) -> bool:
    return "belief_position" in tr.extras


def gap(tr: Trajectory) -> np.ndarray:
    """(N,) m: how far the believed centre is from the true one."""
    return np.linalg.norm(tr.extras["belief_position"] - tr.position[:, :2], axis=1)


def attitude_error_deg(tr: Trajectory) -> np.ndarray:
    """(N,) deg: the angle between the believed line of sight R_b e3 and the true one R e3."""
    c = np.einsum("ni,ni->n", tr.extras["belief_rotation"][:, :, 2], tr.rotation[:, :, 2])
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def heading_error_deg(tr: Trajectory) -> np.ndarray:
    """(N,) deg: the believed attitude's error about the world's vertical, the yaw of
    E = R_b R^T (what the accelerometer cannot see; a wrong heading turns odometry's path)."""
    E = np.einsum("nij,nkj->nik", tr.extras["belief_rotation"], tr.rotation)
    return np.degrees(np.arctan2(E[:, 1, 0] - E[:, 0, 1], E[:, 0, 0] + E[:, 1, 1]))


def summary(tr: Trajectory, true: dict[str, Any]) -> dict[str, Any]:
    """The belief at the end against the truth (``true``: the run's final state, as
    :func:`spherebot_mj.checks.metrics.final_state` gives it), as plain data."""
    ex, ch = tr.extras, tr.scenario.checks
    bp, Rb, wb = ex["belief_position"][-1], ex["belief_rotation"][-1], ex["belief_angular_velocity"][-1]
    g = gap(tr)
    believed = {
        "position_error": float(np.hypot(*bp)),
        "los_tilt_deg": float(np.degrees(np.arccos(np.clip(Rb[2, 2], -1.0, 1.0)))),
        "spin_error": float(measures.spin_error(Rb[None], wb[None], tr.scenario.spin_rate)[0]),
    }
    T = float(tr.t[-1] - tr.t[0]) or 1.0
    return {
        "believed": believed,
        "true": {k: true[k] for k in ("position_error", "los_tilt_deg", "spin_error")},
        "believes_position_holds": believed["position_error"] <= ch.position_tolerance,
        "position_holds": true["position_error"] <= ch.position_tolerance,
        "final_gap": float(g[-1]),
        "max_gap": float(g.max()),
        "drift_rate": float(g[-1] / T),  # m/s: the end gap over the run
        "final_tilt_error_deg": abs(believed["los_tilt_deg"] - true["los_tilt_deg"]),
        "final_heading_error_deg": float(heading_error_deg(tr)[-1]),
        "final_attitude_error_deg": float(attitude_error_deg(tr)[-1]),
        "max_attitude_error_deg": float(attitude_error_deg(tr).max()),
        "final_gyro_bias_estimate": ex["belief_gyro_bias"][-1].tolist(),
        "fixes": int(ex["belief_fixes"][-1]),
    }


def sentence(b: dict[str, Any]) -> str:
    """The gap in words: "believes it is 2e-07 m from home; it is 0.144 m away"."""
    return (f"believes it is {b['believed']['position_error']:.3g} m from home; it is "
            f"{b['true']['position_error']:.3g} m away (belief and truth {b['final_gap']:.3g} m apart; "
            f"it believes its line of sight tilted {b['believed']['los_tilt_deg']:.3g} deg, it is "
            f"{b['true']['los_tilt_deg']:.3g} deg, and its heading is "
            f"{abs(b['final_heading_error_deg']):.3g} deg off)")

