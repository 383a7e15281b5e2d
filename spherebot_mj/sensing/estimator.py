"""The estimator of one run, on the Python path: the run's sensing buffer (:mod:`.buffer`) and
the built-in estimator (:mod:`.builtin`), the same functions the compiled callback runs.

At every update (``sensing.rate``) it reads the IMU and the fixes (:func:`.buffer.read`: the
sensors' errors from the pre-drawn noise), then lets the estimator update its state. Its state
belongs to one run (one buffer a run: a batch of robots holds one each), and :meth:`belief` is
what the law reads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import so3
from . import buffer, builtin, plugin

if TYPE_CHECKING:
    from ..scenario import Scenario


class Estimator:
    """The estimator of one run of ``scenario`` (its [sensing] section)."""

    def __init__(self, scenario: Scenario, q0: tuple[float, float, float, float], x0: float, y0: float):
        self.code = plugin.of(scenario)
        self.buf = buffer.make(scenario, q0, x0, y0)
        o = int(self.buf[buffer.O_STATE])
        self.state = self.buf[o:int(self.buf[buffer.O_GAPS])]
        self.params = self.buf[0:builtin.NPARAMS]

    def update(self, t: float, gyro_true: list[float], accel_true: list[float],
               true_xy: tuple[float, float]) -> None:
        """One update at time ``t`` (s): the IMU's true rate and specific force (body frame),
        and the true centre (for the fixes from outside, taken ``fix_latency`` ago)."""
        b = self.buf
        g, a = gyro_true, accel_true
        buffer.read(b, t, g[0], g[1], g[2], a[0], a[1], a[2], true_xy[0], true_xy[1])
        self.code.update(self.state, self.params, t, b[buffer.GYRO:buffer.GYRO + 3],
                       b[buffer.ACCEL:buffer.ACCEL + 3], b[buffer.FIX:buffer.FIX + 5])

    def belief(self) -> tuple[float, float, tuple[float, ...], tuple[float, float, float]]:
        """(x, y, R (9, row-major), w (body, rad/s)): what the law reads."""
        x, y, qw, qx, qy, qz, w1, w2, w3 = (float(v) for v in self.code.belief(self.state))
        return x, y, so3.quat_entries(qw, qx, qy, qz), (w1, w2, w3)

    def row(self) -> list[float]:
        """(x, y, qw, qx, qy, qz, b1, b2, b3, w1, w2, w3, fixes): as recorded at a sample."""
        x, y, qw, qx, qy, qz, w1, w2, w3 = self.code.belief(self.state)
        bias = builtin.gyro_bias(self.state) if self.code.nstate is None else (float("nan"),) * 3
        return [float(v) for v in (x, y, qw, qx, qy, qz, *bias, w1, w2, w3,
                                   self.buf[buffer.FIXES])]
