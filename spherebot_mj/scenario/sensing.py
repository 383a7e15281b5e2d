"""The [sensing] section: what the robot measures, and whether its law reads that or the truth.

``state = "truth"`` (the default, and what a scenario without [sensing] does): every law reads
the simulator's exact state, as before, bit for bit. ``state = "estimated"``: the law reads the
built-in estimator's belief (:mod:`spherebot_mj.sensing`), built from an IMU's gyro and
accelerometer (noise densities, biases and their random walks; the defaults are the
ICM-42688-P's datasheet figures, see :mod:`spherebot_mj.sensing.imu`), no-slip odometry and,
where there are any, position fixes from outside. The idealized models stay on the truth: they
are the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ScenarioError
from ..sensing.imu import ACCEL_DENSITY, GYRO_DENSITY
from .fields import check_section, field

STATES = ("truth", "estimated")


@dataclass(frozen=True)
class Sensing:
    """The robot's sensors and estimator (units SI; rates in Hz, densities per sqrt(Hz))."""

    state: str = field("truth", kind="str", choices=STATES,
                       help="what the law reads: truth (the simulator's state) or estimated")
    rate: float = field(200.0, positive=True,
                        help="Hz, the IMU's sample rate; the estimator and the law update at it")
    latency: float = field(0.0, nonnegative=True,
                           help="s, from a measurement to its torque reaching the motors")
    seed: int = field(0, kind="int", nonnegative=True, help="seed of the sensors' noise streams")
    imu_mount: tuple[float, float, float] = field(
        [0.0, 0.0, 0.0], kind="vector", n=3, help="m, the IMU's place in the body frame (inside the shell)")
    gyro_noise_density: float = field(GYRO_DENSITY, nonnegative=True,
                                      help="rad/s/sqrt(Hz), gyro white noise (ICM-42688-P: 4.9e-5)")
    gyro_bias: tuple[float, float, float] = field(
        [0.0, 0.0, 0.0], kind="vector", n=3, help="rad/s, the gyro's bias at the start (body axes)")
    gyro_bias_walk: float = field(0.0, nonnegative=True, help="rad/s/sqrt(s), the gyro bias's random walk")
    accel_noise_density: float = field(ACCEL_DENSITY, nonnegative=True,
                                       help="m/s^2/sqrt(Hz), accelerometer white noise (ICM-42688-P: 6.9e-4)")
    accel_bias: tuple[float, float, float] = field(
        [0.0, 0.0, 0.0], kind="vector", n=3, help="m/s^2, the accelerometer's bias at the start")
    accel_bias_walk: float = field(0.0, nonnegative=True,
                                   help="m/s^2/sqrt(s), the accelerometer bias's random walk")
    encoder_cpr: int = field(0, kind="int", nonnegative=True,
                             help="counts per revolution of each wheel's encoder (wheels only; 0: exact)")
    kp: float = field(1.0, nonnegative=True, help="1/s, the attitude filter's proportional gain (Mahony)")
    ki: float = field(0.3, nonnegative=True, help="1/s^2, the attitude filter's bias gain (Mahony)")
    odometry_drift: float = field(0.01, positive=True,
                                  help="m/sqrt(s), how fast the position filter believes odometry drifts")
    fix_rate: float = field(0.0, nonnegative=True, help="Hz, position fixes from outside (0: none)")
    fix_noise: float = field(0.01, nonnegative=True, help="m, each fix's noise (per axis)")
    fix_latency: float = field(0.0, nonnegative=True, help="s, from a fix's measurement to its arrival")
    fix_dropout: float = field(0.0, nonnegative=True, help="probability that a fix is lost")
    fix_gaps: tuple[tuple[float, float], ...] = field(
        (), kind="vectors", n=2, empty=True, help="[[t0, t1], ...] s: no fix arrives within these windows")
    estimator: str | None = field(None, kind="str", optional=True,
                                  help="the estimator: builtin (unset), 'file.py:fn' or 'module:fn'")

    def __post_init__(self) -> None:
        check_section(self, "sensing")
        if self.estimator is not None and self.estimator != "builtin":  # a user's: checked, its path absolute
            from ..control import registry
            from ..sensing import plugin

            object.__setattr__(self, "estimator", registry.canonical(self.estimator))
            plugin.resolve(self.estimator)
        if self.fix_dropout >= 1.0:
            raise ScenarioError(f"sensing.fix_dropout = {self.fix_dropout!r}: a probability below 1 "
                                "(1 would lose every fix: set fix_rate = 0 instead)")
        if self.fix_rate > self.rate:
            raise ScenarioError(f"sensing.fix_rate = {self.fix_rate:g} Hz is above sensing.rate = "
                                f"{self.rate:g} Hz: fixes arrive at an estimator update at most")
        for t0, t1 in self.fix_gaps:
            if not t1 > t0:
                raise ScenarioError(f"sensing.fix_gaps: [{t0:g}, {t1:g}] must end after it starts")
        if self.fix_latency > 1.0:
            raise ScenarioError(f"sensing.fix_latency = {self.fix_latency:g} s: at most 1 s (the "
                                "estimator keeps 1 s of its past to apply a late fix)")

    @property
    def estimated(self) -> bool:
        return self.state == "estimated"
