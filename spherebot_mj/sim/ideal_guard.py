"""The idealized models' solver guards: where a trial state shows a divergence, and the
samples that a step that failed had reached.

DOP853 calls the right-hand side at trial states of its own choosing; a state that is not
finite there (the model blew up within the step) makes the law answer NaN. :class:`Guarded`
says that is the model's divergence, not the law's failure; :func:`samples_up_to` recovers
the samples between the last accepted step and the law's failure, which the failed step's
dense output would have given.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import DOP853

from ..errors import LawError
from . import divergence

RHS = Callable[[float, np.ndarray], np.ndarray]


class Diverged(Exception):
    """The solver tried a state beyond MuJoCo's bound or not finite (at time ``t``, s)."""

    def __init__(self, t: float):
        super().__init__(t)
        self.t = t


def within(y: np.ndarray) -> bool:
    """Whether the state ``y`` is finite and within MuJoCo's bound (:data:`divergence.MAX_VALUE`)."""
    return bool(np.isfinite(y).all() and np.abs(y).max() <= divergence.MAX_VALUE)


class Guarded:
    """The right-hand side ``rhs``, where a failure of the law at a state that is not finite
    or beyond MuJoCo's bound is :class:`Diverged`: the model has diverged there, and the law
    is not to blame for what it answers (a law fed NaN answers NaN). ``last_t``: the time
    (s) of the latest call, where a failure happened."""

    def __init__(self, rhs: RHS):
        self.rhs = rhs
        self.last_t = 0.0

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        self.last_t = t
        try:
            return self.rhs(t, y)
        except LawError:
            if not within(y):
                raise Diverged(t) from None
            raise


def samples_up_to(rhs: RHS, t0: float, y0: np.ndarray, times: np.ndarray, *, rtol: float,
                  atol: float) -> list[np.ndarray]:
    """The states at ``times`` (s, up to the law's failure) after the last accepted step
    (``t0``, ``y0``) that the model reaches: each sample integrated from the one before (the
    solver's stages stay within the interval, so none tries a later time), to the first
    failure. They agree with an uninterrupted run's within the solver's tolerances, not bit
    for bit (other steps)."""
    out: list[np.ndarray] = []
    t, y = t0, np.asarray(y0, dtype=float)
    with np.errstate(all="ignore"):
        for target in times:
            if target <= t:
                continue
            try:
                solver = DOP853(rhs, t, y, float(target), rtol=rtol, atol=atol)
                while solver.status == "running":
                    solver.step()
            except (LawError, Diverged):
                break
            if solver.status != "finished" or not within(solver.y):
                break
            t, y = float(target), solver.y.copy()
            out.append(y)
    return out
