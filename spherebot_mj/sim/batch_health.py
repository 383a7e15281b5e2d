"""Which robots of a batch still run, and why each that stopped did.

A robot stops when its law fails (it raises, or returns a torque that is not finite: the
numpy controller says so in Python, the compiled one in its status words) or when its
physics diverges (:mod:`.divergence`: MuJoCo raised an error in it, reset it, or warned, or
its state is not finite). A stopped robot is left out of every later step of the batch
(:attr:`BatchHealth.ids`) and its metrics from then on are NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from mujoco import batch as mjbatch

from ..control import compiled_sensed, words
from ..control.law import Law
from . import divergence


@dataclass(frozen=True)
class CompiledStatus:
    """The compiled law's status, per robot: ``userdata`` (N, nuserdata) the robots' userdata,
    ``values`` the law's values (each a float or an (N,) array), ``estimator`` the estimator of
    a law on the estimate (:mod:`spherebot_mj.sensing.plugin`), None for a law on the truth."""

    userdata: np.ndarray
    law: Law
    values: tuple[Any, ...]
    estimator: Any = None

    def failed(self, active: np.ndarray) -> np.ndarray:
        """The running robots whose law failed inside the last call."""
        return np.flatnonzero(active & (self.userdata[:, words.STATUS] != 0))

    def why(self, j: int) -> str:
        values = tuple(float(np.atleast_1d(v)[j]) for v in self.values)
        if self.estimator is not None:
            return compiled_sensed.failure(self.law, values, self.userdata[j], self.estimator)
        return words.failure(self.law, values, self.userdata[j])


class BatchHealth:
    """The robots' health: ``active`` (N,) bool, ``diverged`` (why each stopped, None while it
    runs), ``law_failed`` (N,) bool (its law's failure, not the physics'), and ``ids`` the
    running robots' indices for ``mujoco.batch`` (None: all of them run).

    ``batch`` is the ``mujoco.batch.Batch`` and ``simtime``, ``qpos`` its bound time (N,) and
    qpos (N, nq); ``scratch`` an MjData of the batch's layout that a robot's data is copied
    into to read its warning counters; ``status`` the compiled law's (None: numpy controller).
    """

    def __init__(self, batch: Any, *, simtime: np.ndarray, qpos: np.ndarray, scratch: Any,
                 status: CompiledStatus | None = None) -> None:
        robots = len(simtime)
        self.batch, self.simtime, self.qpos, self.scratch, self.status = batch, simtime, qpos, scratch, status
        self.active = np.ones(robots, bool)
        self.diverged: list[str | None] = [None] * robots
        self.law_failed = np.zeros(robots, bool)
        self.ids: np.ndarray | None = None

    def fail(self, ids: np.ndarray, reason: str, t: float = 0.0, *, by: bool = False,
             law: bool = False) -> None:
        """Stop the robots ``ids`` that still run, for ``reason`` (a law's message as it is; a
        divergence's as "diverged at/by t"). Call :meth:`refresh` before the next step."""
        for j in ids:
            if self.active[j]:
                self.active[j] = False
                self.law_failed[j] = law
                self.diverged[j] = (reason if law
                                    else f"diverged {'by' if by else 'at'} t = {t:.4f} s ({reason})")

    def refresh(self) -> None:
        """The running robots' ids for the next step."""
        self.ids = None if self.active.all() else np.flatnonzero(self.active)

    def law_status(self) -> None:
        """Compiled: robots whose law failed inside the call (its status in userdata) stop here."""
        if self.status is None:
            return
        for j in self.status.failed(self.active):
            self.fail(np.array([j]), self.status.why(int(j)), law=True)
        self.refresh()

    def errors(self, exc: mjbatch.SimulationError, t: float, *, by: bool = False) -> None:
        """Robots MuJoCo raised an error in, each with its own message."""
        for j in np.asarray(exc.ids):
            self.fail(np.array([j]), self.batch.error(int(j)) or str(exc).split(": ", 1)[-1], t, by=by)
        self.refresh()

    def check(self, t_expected: float, t: float, *, warnings: bool) -> None:
        """At each sample (see :mod:`.divergence`): a reset robot's clock fell behind, a
        blown-up one is not finite; with ``warnings``, any warning counter that rose."""
        active = self.active
        for j in np.flatnonzero(active & (self.simtime != t_expected)):
            self.fail(np.array([j]), divergence.reset_reason(float(self.simtime[j])), t, by=True)
        bad = active & ~np.isfinite(self.qpos).all(axis=1)
        if bad.any():
            self.fail(np.flatnonzero(bad), "the state is not finite", t)
        if warnings:
            for j in np.flatnonzero(active):
                names = divergence.raised(self.batch.get_data(int(j), self.scratch).warning.number)
                if names:
                    self.fail(np.array([j]), divergence.warning_reason(names), t, by=True)
        self.refresh()
