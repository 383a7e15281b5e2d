"""The batch contract: what a batched engine takes and what it returns.

Two engines run many robots at once, :mod:`.engine` (C MuJoCo through ``mujoco.batch``) and
:mod:`.mjx_engine` (MuJoCo XLA). Both take scenarios of one :func:`structure_key` and return
a :class:`BatchResult`; :class:`BatchEngine` declares that call, so that the type checker
sees the two agree (each module states ``simulate_batch: BatchEngine``-compatibility with an
assignment the checker verifies).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .. import actuation
from ..control import sensing
from ..scenario import Scenario
from ..sensing import plugin


def structure_key(s: Scenario) -> tuple:
    """Scenarios with equal keys can share one batch (same step count and MjData layout)."""
    sim, con = s.simulation, s.contact
    return (sim.timestep, sim.integrator, s.n_samples, sim.steps_per_sample, con.condim, con.cone,
            sensing.held(s), sensing.hold_steps(s), sensing.noisy(s), sensing.estimated(s),
            s.controller.law, s.law.fingerprint,
            plugin.of(s).fingerprint,  # the estimator's code: a batch runs one
            actuation.of(s).plan(s),
            (len(s.ground.patches), len(s.ground.obstacles), tuple(s.bumps),  # the ground's geoms (and mesh)
             s.ground.heightfield, s.ground.heightfield_size))


@dataclass
class BatchResult:
    """Per-robot results on the output grid. Arrays (N, S) over N robots and S samples."""

    t: np.ndarray
    qpos: np.ndarray | None  # (N, S, 7) when recorded
    qvel: np.ndarray | None  # (N, S, 6)
    position_error: np.ndarray
    spin_error: np.ndarray
    los_tilt_deg: np.ndarray
    slip_speed: np.ndarray
    friction_utilization: np.ndarray
    final_angular_velocity: np.ndarray  # (N, 3)
    law_state: np.ndarray | None = None  # (N, S, n) a law with state's, when recorded (control/state.py)
    # the deepest penetration (m) and the contacts' normal force over the weight, for the
    # contact-artefact verdict (checks/artefacts.py); None from an engine that has none
    penetration: np.ndarray | None = None
    normal_force_over_weight: np.ndarray | None = None
    diverged: list[str | None] = field(default_factory=list)  # why it stopped, per robot (None: ran)
    law_failed: list[bool] = field(default_factory=list)  # it stopped because its law failed
    wheels: list[dict] = field(default_factory=list)  # per robot, its wheels' summary (wheeled robots)
    belief: np.ndarray | None = None  # (N, S, sensed.BELIEF): the estimated robots' belief (and qpos, qvel)
    wall_time_s: float = 0.0
    setup_s: float = 0.0  # compiling and settling the robots on the floor
    steps: int = 0  # physics steps per robot

    def __post_init__(self) -> None:
        if len(self.law_failed) != len(self.diverged):
            self.law_failed = [False] * len(self.diverged)


METRICS = ("position_error", "spin_error", "los_tilt_deg", "slip_speed", "friction_utilization",
           "penetration", "normal_force_over_weight")  # BatchResult's (N, S) arrays of metrics


class BatchEngine(Protocol):
    """A batched engine's ``simulate_batch``: the closed loop of every scenario of ``scenarios``
    (all of one :func:`structure_key`), qpos and qvel kept with ``record``, ``progress`` told
    the simulated time (s) as it goes. Each engine adds options of its own (keyword-only, with
    defaults: ``nthread``, ``precision``, ...)."""

    def __call__(self, scenarios: list[Scenario], *, record: bool = ...,
                 progress: Callable[[float], None] | None = ...) -> BatchResult: ...
