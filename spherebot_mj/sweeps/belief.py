"""A sweep row's belief columns: for a run whose law read the estimate (``[sensing] state =
"estimated"``), the gap between what the robot believed and the truth at the end, and the claims
as the robot judges them from its belief beside the truth's verdict (:mod:`spherebot_mj.checks.belief`).

``false_confidence``, the number a builder needs: the robot believes every claim its law
guarantees holds, and on the truth one does not (it believes it is home, and stops elsewhere).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import so3
from ..checks import belief, believed
from ..sim import sensed
from ..sim.trajectory import Trajectory

CLAIMS = ("position", "spin", "line_of_sight")
COLUMNS = ("belief_final_gap", "belief_max_gap", "belief_final_attitude_error_deg",
           "belief_final_heading_error_deg", "believed_final_position_error", "believed_final_los_tilt_deg",
           "believed_final_spin_error", *(f"believes_{c}_holds" for c in CLAIMS), "believes_converged",
           "false_confidence", "belief_fixes")


def trajectory(s: Any, results: Any, j: int) -> Trajectory:
    """Robot ``j`` of a batch's ``results`` (with its belief recorded) as a single run's
    trajectory holds it: the truth (qpos, qvel) and the ``belief_*`` extras."""
    q, v = results.qpos[j], results.qvel[j]
    n = len(results.t)
    return Trajectory(t=results.t, position=q[:, 0:3], rotation=so3.quat_to_matrix(q[:, 3:7]),
                      angular_velocity=v[:, 3:6], torque=np.zeros((n, 3)), model="mujoco", scenario=s,
                      extras=sensed.extras(results.belief[j]))


def columns(s: Any, results: Any, j: int, ok: bool, *, converged: bool) -> dict[str, Any]:
    """The belief columns of robot ``j`` (none for a run on the truth; empty values for a run that
    stopped). ``converged``: the truth's verdict on the claims the law guarantees.

    Gaps in m (the believed centre from the true one) and deg (the believed line of sight from the
    true one; the heading: the believed attitude's error about the vertical); ``believed_*``: the
    errors the robot believes at the end; ``believes_*_holds``: each claim judged on the belief
    over the same tail and tolerance as the truth's ``*_holds``.
    """
    if getattr(results, "belief", None) is None:
        return {}
    if not ok:
        return {k: (False if k.startswith("believes_") or k == "false_confidence" else None) for k in COLUMNS}
    tr = trajectory(s, results, j)
    gap = belief.gap(tr)
    errors = believed.errors(tr)
    verdicts = believed.claims(tr, errors)
    believes = {c: verdicts[c][0] for c in CLAIMS}
    believes_converged = all(believes[c] for c in s.law.guarantees)
    Rb = tr.extras["belief_rotation"][-1]
    return {
        "belief_final_gap": float(gap[-1]), "belief_max_gap": float(gap.max()),
        "belief_final_attitude_error_deg": float(belief.attitude_error_deg(tr)[-1]),
        "belief_final_heading_error_deg": float(belief.heading_error_deg(tr)[-1]),
        "believed_final_position_error": float(errors["position"][-1]),
        "believed_final_los_tilt_deg": float(np.degrees(np.arccos(np.clip(Rb[2, 2], -1.0, 1.0)))),
        "believed_final_spin_error": float(errors["spin"][-1]),
        **{f"believes_{c}_holds": believes[c] for c in CLAIMS},
        "believes_converged": believes_converged,
        "false_confidence": bool(believes_converged and not converged),
        "belief_fixes": int(tr.extras["belief_fixes"][-1]),
    }
