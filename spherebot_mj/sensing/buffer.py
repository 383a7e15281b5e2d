"""A run's sensing in one float64 array: the sensors' settings and pre-drawn noise, their
state, the estimator's state and the control callback's words (hold, latency queue).

Both control callbacks of a law on the estimate work on this array: the Python one
(:mod:`spherebot_mj.sim.sensed`) and the compiled one
(:mod:`spherebot_mj.control.compiled_sensed`, which finds it through the run's
``d->userdata``), with the same functions (:func:`read` here, the estimator's ``update``), so
the two give the same numbers bit for bit. One array a run: the robots of a batch never
share one.

The noise is drawn before the run, from the streams of :mod:`.imu` (``default_rng([seed,
k])``, standard normals in blocks of :data:`BLOCK` rows, so a longer run draws the same
numbers first): a row per update for the gyro's and the accelerometer's noise and bias walks
(only those whose density or walk is not 0), a row per fix for the fixes' noise and
dropouts. Memory: 8 bytes x 3 a row and noise, 0.6 MB for 60 s of both IMU noises at 200 Hz.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import builtin, plugin, position

if TYPE_CHECKING:
    from ..scenario import Scenario

# the header: the estimator's params first (builtin.NPARAMS words: dt, kp, ki, radius, q2)
FIX_NOISE, DROPOUT, FIX_EVERY, LAG, HOLD, CTRL_LAG, RK4, STEP_S = 5, 6, 7, 8, 9, 10, 11, 12
GSIG, GSTEP, ASIG, ASTEP, NGAP, NQUEUE, NUP, NFIX = 13, 14, 15, 16, 17, 18, 19, 20
O_STATE, O_GAPS, O_TRUTH, O_GN, O_AN, O_GW, O_AW, O_FN, O_DROP, O_QUEUE = range(21, 31)  # offsets
# the run's words
K, FIXES, CUR_FIX, CUR_DROP, GB, AB = 31, 32, 33, 34, 35, 38  # updates, fixes, cursors, true biases
TRIG, PREV, STEP, CALLS, QHEAD, QLEN, CTRL = 41, 42, 43, 44, 45, 46, 47  # the callback's (CTRL: 3)
GYRO, ACCEL, FIX = 50, 53, 56  # the readings of the last update (3, 3, 5)
GYRO_ADR, ACCEL_ADR, LENGTH = 61, 62, 63  # the sensors' addresses in sensordata, the buffer's words
HEADER = 64
BLOCK = 1024  # rows of noise drawn at a time, from each stream


def updates(scenario: Scenario) -> int:
    """The estimator updates of a run: one every hold physics steps, the first at t = 0."""
    from ..control import sensing

    steps = (scenario.n_samples - 1) * scenario.simulation.steps_per_sample
    return steps // sensing.hold_steps(scenario) + 1


def _normals(seed: int, k: int, rows: int, width: int) -> np.ndarray:
    rng = np.random.default_rng([seed, k])
    blocks = [rng.standard_normal((BLOCK, width)) for _ in range(-(-rows // BLOCK))]
    return np.concatenate(blocks)[:rows].ravel() if blocks else np.empty(0)


def make(scenario: Scenario, q0: tuple[float, float, float, float], x0: float, y0: float) -> np.ndarray:
    """The buffer of one run of ``scenario`` (its [sensing]), the estimator started at the
    attitude q0 and the position (x0, y0) m."""
    from ..control import sensing

    se = scenario.sensing
    assert se is not None
    dt = 1.0 / se.rate
    n_up = updates(scenario)
    every = round(se.rate / se.fix_rate) if se.fix_rate else 0
    lag = int(round(se.fix_latency / dt))
    n_fix = n_up // every + 1 if every else 0
    hold = sensing.hold_steps(scenario)
    ctrl_lag = int(round(se.latency / scenario.simulation.timestep))
    nqueue = ctrl_lag // hold + 2
    keep = position.keep(max(se.fix_latency, dt) + 2 * dt, dt)
    parts: list[np.ndarray] = []
    at = [HEADER]

    def put(a: np.ndarray) -> int:
        parts.append(np.asarray(a, dtype=float))
        at[0] += len(parts[-1])
        return at[0] - len(parts[-1])

    code = plugin.of(scenario)
    nstate = code.nstate if code.nstate is not None else builtin.size(keep)
    o_state = put(np.zeros(nstate))
    o_gaps = put(np.array([v for gap in se.fix_gaps for v in gap]))
    o_truth = put(np.zeros(2 * (lag + 1)))
    noise = [_normals(se.seed, 10, n_up, 3) if se.gyro_noise_density > 0 else None,
             _normals(se.seed, 11, n_up, 3) if se.accel_noise_density > 0 else None,
             _normals(se.seed, 12, n_up, 3) if se.gyro_bias_walk > 0 else None,
             _normals(se.seed, 13, n_up, 3) if se.accel_bias_walk > 0 else None,
             _normals(se.seed, 14, n_fix, 2) if every else None,
             np.random.default_rng([se.seed, 15]).random(n_fix) if every and se.fix_dropout > 0 else None]
    offsets = [put(a) if a is not None else -1 for a in noise]
    o_queue = put(np.zeros(4 * nqueue))
    buf = np.concatenate([np.zeros(HEADER), *parts])
    buf[0:builtin.NPARAMS] = (dt, se.kp, se.ki, scenario.controller.radius or scenario.robot.radius,
                              se.odometry_drift * se.odometry_drift)
    buf[FIX_NOISE], buf[DROPOUT], buf[FIX_EVERY], buf[LAG] = se.fix_noise, se.fix_dropout, every, lag
    buf[HOLD], buf[CTRL_LAG] = hold, ctrl_lag
    buf[RK4], buf[STEP_S] = scenario.simulation.integrator == "rk4", scenario.simulation.timestep
    # white noise of density / sqrt(dt) a reading, a walk of walk * sqrt(dt) a reading (:mod:`.imu`)
    buf[GSIG], buf[GSTEP] = se.gyro_noise_density / math.sqrt(dt), se.gyro_bias_walk * math.sqrt(dt)
    buf[ASIG], buf[ASTEP] = se.accel_noise_density / math.sqrt(dt), se.accel_bias_walk * math.sqrt(dt)
    buf[NGAP], buf[NQUEUE], buf[NUP], buf[NFIX] = len(se.fix_gaps), nqueue, n_up, n_fix
    buf[O_STATE], buf[O_GAPS], buf[O_TRUTH], buf[O_QUEUE] = o_state, o_gaps, o_truth, o_queue
    buf[O_GN:O_DROP + 1] = offsets
    buf[GB:GB + 3], buf[AB:AB + 3] = se.gyro_bias, se.accel_bias
    buf[TRIG] = buf[PREV] = -1.0
    buf[LENGTH] = len(buf)
    if code.nstate is None:
        builtin.start(buf[o_state:o_state + nstate], buf[0:builtin.NPARAMS], q0, x0, y0)
    else:  # a user's: its belief at the start, the rest zeros
        buf[o_state:o_state + plugin.NBELIEF] = (x0, y0, *q0, 0.0, 0.0, 0.0)
    return buf


def read(buf, t: float, gx: float, gy: float, gz: float, ax: float, ay: float, az: float,  # type: ignore[no-untyped-def]
         tx: float, ty: float) -> None:
    """The sensors at the update at time ``t`` (s), from the IMU's true rate (gx, gy, gz) rad/s
    and specific force (ax, ay, az) m/s^2 (body frame) and the true centre (tx, ty) m: the
    readings into buf[GYRO], buf[ACCEL] and buf[FIX] (see :mod:`spherebot_mj.sensing.builtin`)."""
    k = int(buf[K])
    n = min(k, int(buf[NUP]) - 1)  # a row of each noise an update (never past the drawn rows)
    _axis(buf, GYRO, GB, gx, gy, gz, int(buf[O_GN]), buf[GSIG], int(buf[O_GW]), buf[GSTEP], n)
    _axis(buf, ACCEL, AB, ax, ay, az, int(buf[O_AN]), buf[ASIG], int(buf[O_AW]), buf[ASTEP], n)
    lag = int(buf[LAG])
    o = int(buf[O_TRUTH]) + 2 * (k % (lag + 1))
    buf[o] = tx
    buf[o + 1] = ty
    every = int(buf[FIX_EVERY])
    buf[FIX + 4] = 0.0
    if every > 0 and k % every == 0 and k >= lag:
        c = min(int(buf[CUR_FIX]), int(buf[NFIX]) - 1)
        buf[CUR_FIX] += 1.0
        n0 = buf[int(buf[O_FN]) + 2 * c]
        n1 = buf[int(buf[O_FN]) + 2 * c + 1]
        lost = False
        if buf[DROPOUT] > 0.0:
            c = min(int(buf[CUR_DROP]), int(buf[NFIX]) - 1)
            buf[CUR_DROP] += 1.0
            lost = buf[int(buf[O_DROP]) + c] < buf[DROPOUT]
        gap = False
        for i in range(int(buf[NGAP])):
            if buf[int(buf[O_GAPS]) + 2 * i] <= t <= buf[int(buf[O_GAPS]) + 2 * i + 1]:
                gap = True
        if not lost and not gap:
            o = int(buf[O_TRUTH]) + 2 * ((k + 1) % (lag + 1))  # the truth lag updates ago
            sigma = buf[FIX_NOISE]
            buf[FIX] = buf[o] + sigma * n0
            buf[FIX + 1] = buf[o + 1] + sigma * n1
            buf[FIX + 2] = t - lag * buf[0]
            buf[FIX + 3] = sigma
            buf[FIX + 4] = 1.0
            buf[FIXES] += 1.0
    buf[K] = k + 1.0


def _axis(buf, out: int, bias: int, x: float, y: float, z: float, o_noise: int, sigma: float,  # type: ignore[no-untyped-def]
          o_walk: int, step: float, n: int) -> None:
    """One three-axis sensor: truth + bias + sigma n; the bias walks (:mod:`.imu`)."""
    buf[out] = x + buf[bias]
    buf[out + 1] = y + buf[bias + 1]
    buf[out + 2] = z + buf[bias + 2]
    if o_noise >= 0:
        for i in range(3):
            buf[out + i] = buf[out + i] + sigma * buf[o_noise + 3 * n + i]
    if o_walk >= 0:
        for i in range(3):
            buf[bias + i] = buf[bias + i] + step * buf[o_walk + 3 * n + i]
