"""The claims as the robot judges them from its own belief: the truth's formulas and verdicts
(:mod:`spherebot_mj.checks.claims`) on the estimator's state (the ``belief_*`` extras of a run
whose law read the estimate, :mod:`spherebot_mj.checks.belief`)."""

from __future__ import annotations

import numpy as np

from .. import measures
from ..sim.trajectory import Trajectory
from .claims import judge, los_error


def errors(tr: Trajectory) -> dict[str, np.ndarray]:
    """(N,) per claim: its error as the robot judges it from its belief over the run (the truth's
    formulas on the believed state; the robot believes the floor level): the believed distance
    from the target (m), spin error (rad/s) and line of sight's error (deg, from the direction
    the claim names)."""
    ex = tr.extras
    Rb = ex["belief_rotation"]
    return {"position": measures.position_error(ex["belief_position"]),
            "spin": measures.spin_error(Rb, ex["belief_angular_velocity"], tr.scenario.spin_rate),
            "line_of_sight": los_error(measures.los_tilt_deg(Rb), tr.scenario.los_direction)}


def claims(tr: Trajectory, errs: dict[str, np.ndarray] | None = None) -> dict[str, tuple[bool, float]]:
    """Per claim, (holds, largest error over the tail) as the robot judges it from its belief:
    the :func:`errors` (``errs``, where the caller has them already) judged as
    :func:`spherebot_mj.checks.claims.judge` judges the truth (the same tail and tolerances)."""
    ch = tr.scenario.checks
    tol = {"position": ch.position_tolerance, "spin": ch.spin_tolerance,
           "line_of_sight": ch.los_tolerance_deg}
    return {c: judge(tr.t, err, tol[c], ch) for c, err in (errors(tr) if errs is None else errs).items()}
