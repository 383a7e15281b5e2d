"""What a controller knows: its law, the law's parameter values (gains and the robot
parameters it *believes*), the actuator limits, and how the values travel inside a
MuJoCo model for the compiled callback.

The believed parameters default to the robot's own (``controller.radius``,
``controller.mass`` and ``controller.inertia`` unset); setting them models
plant/model mismatch.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .law import NO_MOMENTUM, Law

# The custom numeric field of the MJCF model that carries the law's parameter values,
# in the law's order, to the compiled ``mjcb_control`` (:mod:`spherebot_mj.control.compiled`);
# :mod:`spherebot_mj.sim.model` writes it from the scenario.
CONTROLLER = "spherebot_controller"


@dataclass(frozen=True)
class Gains:
    """A law with its parameter values: floats, or arrays (N,) of them for N robots at once."""

    law: Law
    values: tuple[Any, ...]
    torque_limit: Any = None  # (3,) N m, or (N, 3) for N robots (inf: unlimited); None: none

    @classmethod
    def from_scenario(cls, scenario: Any) -> Gains:
        return cls(law=scenario.law, values=scenario.law_values,
                   torque_limit=scenario.actuators.torque_limit)

    @classmethod
    def stack(cls, scenarios: list[Any]) -> Gains:
        """The gains of N robots (one law) as arrays (N,), for the batched paths."""
        g = [cls.from_scenario(s) for s in scenarios]
        if len({x.law for x in g}) != 1:
            raise ValueError("robots of one batch must share one control law")
        values = tuple(np.array(col, dtype=float) for col in zip(*(x.values for x in g)))
        lim = np.array([x.torque_limit or (np.inf,) * 3 for x in g])  # (N, 3); inf: unlimited
        return cls(law=g[0].law, values=values, torque_limit=lim if np.isfinite(lim).any() else None)

    def __getitem__(self, name: str) -> Any:
        """The value of the parameter ``name``, e.g. ``gains["kp"]``."""
        return self.values[self.law.param_names.index(name)]

    def torque(self, x: Any, y: Any, R: Any, w: Any, h: Any = NO_MOMENTUM) -> Any:
        """(t1, t2, t3), N m, body frame, before actuator limits; floats or arrays. ``h``: the
        wheels' momentum (3), for a law that asks for it (``Law.uses_momentum``)."""
        return self.law(x, y, R, w, self.values, h)

    def torque_batch(self, x: Any, y: Any, R: Any, w: Any, h: Any = NO_MOMENTUM) -> tuple[Any, Any, Any]:
        """:meth:`torque` on arrays (N,): at once where the law takes arrays, else robot
        by robot (a user's law with branches or math calls), with the same numbers."""
        if self.law.vectorized or _takes_arrays(self.law):
            return self.torque(x, y, R, w, h)
        n = len(np.atleast_1d(x))
        col = lambda v, i: v[i] if np.ndim(v) else v  # noqa: E731
        rows = [self.law(float(col(x, i)), float(col(y, i)),
                         tuple(float(col(r, i)) for r in R), tuple(float(col(c, i)) for c in w),
                         tuple(float(col(v, i)) for v in self.values),
                         tuple(float(col(c, i)) for c in h))
                for i in range(n)]
        out = np.array(rows, dtype=float).reshape(n, 3)
        return out[:, 0], out[:, 1], out[:, 2]

    def numeric(self) -> list[float]:
        """The values as the model's custom numeric field :data:`CONTROLLER` holds them."""
        return [float(v) for v in self.values]


def saturate(tau: NDArray[np.float64], gains: Gains) -> NDArray[np.float64]:
    """Clip ``tau`` (..., 3) to the actuator limits, if any (as MuJoCo's ctrlrange does)."""
    if gains.torque_limit is None:
        return tau
    lim = np.asarray(gains.torque_limit)
    return np.clip(tau, -lim, lim)


def clip3(t1: float, t2: float, t3: float, lim: tuple[float, float, float]) -> tuple[float, float, float]:
    """:func:`saturate` on three floats (the idealized models' right-hand side, per call)."""
    return (min(max(t1, -lim[0]), lim[0]), min(max(t2, -lim[1]), lim[1]), min(max(t3, -lim[2]), lim[2]))


def torque(
    position: ArrayLike, R: ArrayLike, omega: ArrayLike, gains: Gains
) -> NDArray[np.float64]:
    """Control torque (..., 3), N m, body frame, actuator limits applied.

    Args:
      position: (..., 2) or (..., 3) centre position (m); z is ignored.
      R: (..., 3, 3) body-to-world rotations.
      omega: (..., 3) body angular velocities (rad/s).
    """
    p = np.asarray(position, dtype=float)
    Rm = np.asarray(R, dtype=float)
    w = np.asarray(omega, dtype=float)
    shape = np.broadcast_shapes(p.shape[:-1], Rm.shape[:-2], w.shape[:-1])

    def flat(a: np.ndarray) -> np.ndarray:
        return np.broadcast_to(a, shape).ravel()

    x = flat(p[..., 0])
    tau3 = gains.torque_batch(x, flat(p[..., 1]), [flat(Rm[..., i, j]) for i in range(3) for j in range(3)],
                              [flat(w[..., k]) for k in range(3)])
    tau = np.stack([np.broadcast_to(c, x.shape) for c in tau3], axis=-1).reshape(*shape, 3)
    return saturate(tau, gains)


_ARRAYS: weakref.WeakKeyDictionary[Law, bool] = weakref.WeakKeyDictionary()


def _takes_arrays(law: Law) -> bool:
    """Whether a user's law computes elementwise on arrays (probed once per version of its
    code, on two states; a law is a pure function of its arguments, so the probe changes
    nothing)."""
    key = law
    if key not in _ARRAYS:
        one, zero = np.ones(2), np.zeros(2)
        R = (one, zero, zero, zero, one, zero, zero, zero, one)
        try:
            with np.errstate(all="ignore"):
                out = law(one, 2 * one, R, (zero, zero, one), tuple([one] * len(law.params)),
                          (zero, zero, zero))
            ok = len(out) == 3 and all(np.shape(t) == (2,) for t in out)
        except Exception:  # noqa: BLE001 - a law that cannot take arrays runs robot by robot
            ok = False
        _ARRAYS[key] = ok
    return _ARRAYS[key]
