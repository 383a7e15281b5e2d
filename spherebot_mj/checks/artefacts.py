"""Contact artefacts: where MuJoCo's soft contact did what a rigid ball cannot, so that a run
is not a result about the robot.

MuJoCo's contact is soft: at rest the ball sinks about 1e-3 of its radius into the floor
(0.37 mm for the paper's robot), and the rolling model, the closed forms and the paper all
take it as rigid. That is a fine approximation while the contact stays near rest; it is not
when the solver lets the ball deep into what it meets. A ball pushed by 20 N m against a box
taller than its radius went 39 to 58 mm into its face, the contact forces spiked to tens of
m g, and the soft contact's stored push launched it onto the top of the wall, which no torque
can do to a rigid ball (:func:`spherebot_mj.ground.climb_torque` is infinite there).

A MuJoCo run is called an artefact, with its reasons, when any of these holds:

* the deepest penetration exceeds :data:`PENETRATION_LIMIT` of the radius. The built-in
  obstacles and bumps, met at up to 2.3 m/s, sink it at most 8.6e-3 r (3.4 mm: the paper's
  law into the 2 cm sill; a 5 cm sill 7.7e-3 r), the wall 0.04 to 0.14 r; the limit lies
  three times above the first;
* the contact's normal force (all of the ball's contacts together) exceeds
  :data:`FORCE_LIMIT` times m g: the built-ins reach 3.5 m g, a 5 cm sill 4.5 m g; the wall
  hundreds;
* the centre got over the footprint of an obstacle at least as tall as the radius (a wall: a
  rigid ball driven by its own torque never leaves the floor against it, since the wall's
  friction is at most mu^2 / (1 + mu^2) of the weight);
* on a plane with nothing on it, the ball lost contact for longer than
  :data:`~spherebot_mj.checks.metrics.AIRBORNE_TIME_CONSTANTS` contact time constants:
  nothing can lift a ball driven by internal torques off a plane (the normal force is
  m g + m z'' >= 0); MuJoCo does, at high slip speeds.

The figures are from ``scripts/study_contact_artefacts.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import ground
from ..sim.trajectory import Trajectory
from .metrics import contact_loss

PENETRATION_LIMIT = 0.025  # of the radius (see the module docstring)
FORCE_LIMIT = 10.0  # times m g


def _over_box(xy: np.ndarray, box: tuple) -> np.ndarray:
    u, v = ground.box_axes(xy[:, 0], xy[:, 1], box)
    return (np.abs(u) <= 0.5 * box[2]) & (np.abs(v) <= 0.5 * box[3])


def assess(tr: Trajectory) -> dict[str, Any]:
    """The artefact verdict of a MuJoCo run: ``artefact`` (bool), ``reasons`` (one sentence
    each), the measured ``max_penetration_over_radius`` and ``max_normal_force_over_weight``,
    and the limits. Runs without contact diagnostics (the idealized models) are no artefact."""
    ex = tr.extras
    if "penetration" not in ex or not len(tr):
        return judge(tr.scenario, t=tr.t, penetration=None, normal_force=None, xy=None, lost=None)
    return judge(tr.scenario, t=tr.t, penetration=ex["penetration"], normal_force=ex["normal_force"],
                 xy=tr.position[:, :2], lost=ex["contact_count"] == 0)


def judge(s: Any, *, t: np.ndarray, penetration: np.ndarray | None, normal_force: np.ndarray | None,
          xy: np.ndarray | None, lost: np.ndarray | None) -> dict[str, Any]:
    """:func:`assess` from the samples of scenario ``s``'s run, for a single run and a sweep's
    row alike: times ``t`` (N,) s, the deepest ``penetration`` (N,) m, the ball's contacts'
    ``normal_force`` together (N,) N, the centre's ``xy`` (N, 2) m and whether it had no contact,
    ``lost`` (N,) bool; NaN samples (after a run stopped) are skipped. ``xy`` None skips the wall
    test (the batched engine keeps no path; a climbed wall also goes deep and pushes hard, caught
    by the first two); ``penetration`` None: no diagnostics, no verdict."""
    r, weight = s.robot.radius, s.robot.mass * s.simulation.gravity
    out: dict[str, Any] = {"artefact": False, "reasons": [], "penetration_limit": PENETRATION_LIMIT,
                           "force_limit": FORCE_LIMIT, "max_penetration_over_radius": None,
                           "max_normal_force_over_weight": None}
    if penetration is None or normal_force is None or not np.isfinite(penetration).any():
        return out
    pen = np.where(np.isfinite(penetration), penetration, -np.inf)
    push = np.where(np.isfinite(normal_force), normal_force, -np.inf)
    depth = float(np.max(pen)) / r
    force = max(float(np.max(push)), 0.0) / weight
    out.update(max_penetration_over_radius=depth, max_normal_force_over_weight=force)
    reasons = out["reasons"]
    if depth > PENETRATION_LIMIT:
        i = int(np.argmax(pen))
        reasons.append(f"the ball went {depth * r * 1e3:.3g} mm ({depth:.3g} r) into what it met at "
                       f"{t[i]:.3g} s, beyond {PENETRATION_LIMIT:g} r (a rigid contact's model no longer "
                       "holds)")
    if force > FORCE_LIMIT:
        i = int(np.argmax(push))
        reasons.append(f"the contact pushed with {force:.3g} m g at {t[i]:.3g} s, beyond "
                       f"{FORCE_LIMIT:g} m g")
    for k, box in enumerate(s.ground.obstacles):
        if xy is None:
            break
        over = _over_box(xy, box)
        if box[4] >= r and over.any():
            when = t[int(np.argmax(over))]
            reasons.append(f"the centre got over ground.obstacles[{k}] ({box[4]:g} m tall, not less than the "
                           f"radius {r:g} m) at {when:.3g} s, which no torque does to a rigid ball")
    if not s.ground.shapes and lost is not None:  # a plane (patches are flush with it)
        longest, airborne = contact_loss(t, lost, s.contact.solref[0])
        if airborne:
            reasons.append(f"it lost contact with the plane for {longest:.3g} s, which nothing lets a ball "
                           "driven by internal torques do")
    out["artefact"] = bool(reasons)
    return out


def detail(a: dict[str, Any]) -> str:
    """The verdict in one line."""
    if a["artefact"]:
        return "a contact artefact, not a result: " + "; ".join(a["reasons"])
    if a["max_penetration_over_radius"] is None:
        return "no contact diagnostics"
    return (f"deepest penetration {a['max_penetration_over_radius']:.2g} r "
            f"(limit {a['penetration_limit']:g} r), "
            f"largest push {a['max_normal_force_over_weight']:.3g} m g (limit {a['force_limit']:g} m g)")
