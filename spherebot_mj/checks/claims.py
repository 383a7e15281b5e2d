"""The paper's claims, checked on a trajectory, with the measured value and the tolerance.

The paper claims that its closed loop drives

* ``position``: the centre to the origin, |(x, y)| -> 0 (m);
* ``spin``: the spatial angular velocity to e3, |R w - e3| -> 0 (rad/s);
* ``line_of_sight``: the body axis Z_b = R e3 onto Z_i (deg of tilt), or, for a
  start upside down, onto -Z_i (the paper's "w = -e3, r3 = -e3").

A claim *holds* when its error stays within the tolerance over the whole tail of
the run (the last ``checks.tail_fraction``); the value reported is the largest
error over that tail, and ``final`` the error at the last sample. The proof (LaSalle)
guarantees only position and spin: its limit set {x = y = 0, w = R^T e3} contains
every attitude spinning about the vertical, so the line of sight can end anywhere.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..sim.trajectory import Trajectory
from . import metrics

STATEMENTS = {
    "position": "the centre goes to the origin: |(x, y)| -> 0",
    "spin": "the robot spins about the world vertical at 1 rad/s: R w -> e3",
    "line_of_sight": "the line of sight Z_b = R e3 comes to coincide with Z_i",
    "line_of_sight_down": "the line of sight ends pointing down: r3 = -e3, w = -e3",
}


@dataclass(frozen=True)
class Claim:
    scenario: str
    model: str
    claim: str
    holds: bool
    value: float  # max error over the tail
    final: float  # error at the last sample
    tolerance: float
    unit: str
    statement: str
    tail_start: float  # s
    required: bool = False

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def error_series(tr: Trajectory, claim: str) -> tuple[np.ndarray, float, str]:
    """(error over time (N,), tolerance, unit) of one claim on ``tr``."""
    ch = tr.scenario.checks
    if claim == "position":
        return metrics.position_error(tr), ch.position_tolerance, "m"
    if claim == "spin":
        return metrics.spin_error(tr), ch.spin_tolerance, "rad/s"
    if claim == "line_of_sight":
        return los_error(metrics.los_tilt_deg(tr), tr.scenario.los_direction), ch.los_tolerance_deg, "deg"
    raise ValueError(f"unknown claim {claim!r}: claims are position, spin, line_of_sight")


def los_error(tilt_deg: np.ndarray, direction: str) -> np.ndarray:
    """Degrees from the direction claimed for Z_b: "up" (tilt 0) or "down" (tilt 180)."""
    return tilt_deg if direction == "up" else 180.0 - tilt_deg


def tail_start_of(t: np.ndarray, checks: Any) -> float:
    """First time (s) of the tail over which claims are judged, on the grid ``t``."""
    return float(t[-1] - checks.tail_fraction * (t[-1] - t[0]))


def tail_start(tr: Trajectory) -> float:
    """First time (s) of the tail over which claims are judged."""
    return tail_start_of(tr.t, tr.scenario.checks)


def judge(t: np.ndarray, err: np.ndarray, tol: float, checks: Any) -> tuple[bool, float]:
    """(holds, largest error over the tail): the verdict of one error series (N,) on grid t.

    Shared by single runs (:func:`check`) and sweep rows (``sweeps.runner``).
    """
    value = float(np.max(err[t >= tail_start_of(t, checks) - 1e-12]))
    return bool(np.isfinite(value) and value <= tol), value


def check(tr: Trajectory, claim: str, *, required: bool = False) -> Claim:
    """Judge one claim on one trajectory."""
    err, tol, unit = error_series(tr, claim)
    t0 = tail_start(tr)
    holds, value = judge(tr.t, err, tol, tr.scenario.checks)
    stated = claim
    if claim == "line_of_sight" and tr.scenario.los_direction == "down":
        stated = "line_of_sight_down"
    statement = STATEMENTS[stated]
    if claim == "spin" and tr.scenario.spin_rate != 1.0:
        statement = (f"the robot spins about the world vertical at {tr.scenario.spin_rate:g} rad/s: "
                     "R w -> s e3")
    return Claim(
        scenario=tr.scenario.name, model=tr.model, claim=claim,
        holds=holds, value=value, final=float(err[-1]),
        tolerance=tol, unit=unit, statement=statement, tail_start=t0, required=required,
    )


def check_all(tr: Trajectory, required: tuple[str, ...] = ()) -> list[Claim]:
    """All three claims on ``tr``; ``required`` names those that decide the exit status."""
    return [check(tr, c, required=c in required) for c in ("position", "spin", "line_of_sight")]
