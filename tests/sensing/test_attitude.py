"""The built-in attitude filter against the reference Mahony filter of ``ahrs``, on an IMU stream
recorded from MuJoCo (a ball rolling under a torque, the package's noise and biases added)."""

import math

import mujoco
import numpy as np
import pytest

from spherebot_mj.scenario.sensing import Sensing
from spherebot_mj.sensing import buffer
from spherebot_mj.sensing.attitude import mahony
from spherebot_mj.sim import model

from ..conftest import quiet


class Axis3:
    """The IMU noise model, one reading at a time (sensing/imu.py's convention): truth + bias +
    density sqrt(f_s) n, then the bias walks by walk sqrt(dt) m; n and m standard normals, 3 a
    reading, from ``default_rng([seed, stream])`` in blocks of 1024 (the oracle of the run's
    pre-drawn buffer, test_the_buffer_reads_what_the_noise_model_reads)."""

    def __init__(self, *, density, bias, walk, dt, seed, noise_stream, walk_stream):
        self.bias = list(bias)
        self._sigma, self._step = density / math.sqrt(dt), walk * math.sqrt(dt)
        self._noise = self._stream(seed, noise_stream) if density > 0 else None
        self._walk = self._stream(seed, walk_stream) if walk > 0 else None

    @staticmethod
    def _stream(seed, k):
        rng = np.random.default_rng([seed, k])
        while True:
            yield from rng.standard_normal((1024, 3)).tolist()

    def read(self, truth):
        out = [truth[i] + self.bias[i] for i in range(3)]
        if self._noise is not None:
            n = next(self._noise)
            out = [out[i] + self._sigma * n[i] for i in range(3)]
        if self._walk is not None:
            m = next(self._walk)
            self.bias = [self.bias[i] + self._step * m[i] for i in range(3)]
        return out[0], out[1], out[2]


def test_the_buffer_reads_what_the_noise_model_reads():
    """The run's buffer (its noise drawn before the run, past one block of draws) gives, update
    by update, the readings of the noise model taking its draws one at a time: white noise,
    initial biases and their walks, on both sensors."""
    se = Sensing(state="estimated", rate=200.0, gyro_bias=(0.0087, -0.0087, 0.0087), gyro_bias_walk=1e-4,
                 accel_bias=(0.1, 0.0, -0.1), accel_bias_walk=1e-3, seed=7)
    import dataclasses

    s = dataclasses.replace(quiet("paper-a", **{"simulation.duration": 6.0}), sensing=se)
    buf = buffer.make(s, (1.0, 0.0, 0.0, 0.0), 0.0, 0.0)
    dt = 1.0 / se.rate
    gyro = Axis3(density=se.gyro_noise_density, bias=se.gyro_bias, walk=se.gyro_bias_walk, dt=dt, seed=7,
                 noise_stream=10, walk_stream=12)
    acc = Axis3(density=se.accel_noise_density, bias=se.accel_bias, walk=se.accel_bias_walk, dt=dt, seed=7,
                noise_stream=11, walk_stream=13)
    rng = np.random.default_rng(0)
    n = buffer.updates(s)
    assert n > 1024
    for k in range(n):
        g, a = rng.normal(size=3), rng.normal(9.81, 1.0, size=3)
        buffer.read(buf, k * dt, *g, *a, 0.0, 0.0)
        assert tuple(buf[buffer.GYRO:buffer.GYRO + 3]) == gyro.read(g.tolist()), k
        assert tuple(buf[buffer.ACCEL:buffer.ACCEL + 3]) == acc.read(a.tolist()), k


ahrs = pytest.importorskip("ahrs")


def recorded_stream(seconds=4.0, rate=200.0):
    """(gyro, accel) (n, 3) each: MuJoCo's noise-free gyro and accelerometer on a rolling ball
    (a torque about body x and z), then the ICM-42688-P's noise and a gyro bias of 0.5 deg/s."""
    se = Sensing(state="estimated", rate=rate, gyro_bias=(0.0087, -0.0087, 0.0087))
    s = quiet("paper-a", **{"controller.law": "paper"})
    import dataclasses

    s = dataclasses.replace(s, sensing=se)
    m = model.compile_model(s)
    d = mujoco.MjData(m)
    qpos0, qvel0 = model.initial_state(s, m)
    d.qpos[:], d.qvel[:] = qpos0, qvel0
    g_adr, a_adr = m.sensor_adr[m.sensor(model.GYRO).id], m.sensor_adr[m.sensor(model.ACCELEROMETER).id]
    hold = int(round(1 / (rate * m.opt.timestep)))
    dt = 1.0 / rate
    gyro = Axis3(density=se.gyro_noise_density, bias=se.gyro_bias, walk=0.0, dt=dt, seed=3,
                     noise_stream=10, walk_stream=12)
    acc = Axis3(density=se.accel_noise_density, bias=se.accel_bias, walk=0.0, dt=dt, seed=3,
                    noise_stream=11, walk_stream=13)
    G, A = [], []
    for k in range(int(seconds * rate)):
        d.ctrl[:] = [2.0 * math.sin(0.7 * k * dt), 0.0, 1.5]
        mujoco.mj_step(m, d, nstep=hold)
        mujoco.mj_forward(m, d)
        G.append(gyro.read(d.sensordata[g_adr:g_adr + 3].tolist()))
        A.append(acc.read(d.sensordata[a_adr:a_adr + 3].tolist()))
    return np.array(G), np.array(A), tuple(d.qpos[3:7]), dt


def test_mahony_matches_ahrs_on_a_recorded_stream():
    G, A, _, dt = recorded_stream()
    # the ball accelerates: the accelerometer reads more than gravity alone
    assert np.abs(np.linalg.norm(A, axis=1) - 9.81).max() > 0.3
    ref = ahrs.filters.Mahony(frequency=1 / dt, k_P=1.0, k_I=0.3)
    q_ref = np.array([1.0, 0.0, 0.0, 0.0])
    q, b = (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    worst_q = worst_b = 0.0
    for g, a in zip(G, A):
        q_ref = ref.updateIMU(q_ref, gyr=g, acc=a)
        q, b = mahony(q, b, tuple(g), tuple(a), dt, 1.0, 0.3)
        worst_q = max(worst_q, float(np.abs(np.array(q) - q_ref).max()))
        worst_b = max(worst_b, float(np.abs(np.array(b) - ref.b).max()))
    # the same algorithm in other arithmetic (numpy's cross and norm against ours): rounding only,
    # 800 updates of O(1e-16) each stay far below 1e-12; a changed sign or gain is O(1e-3) or more
    assert worst_q < 1e-12 and worst_b < 1e-12, (worst_q, worst_b)


def test_without_gains_the_filter_integrates_the_gyro_and_a_z_bias_turns_the_heading():
    """kp = ki = 0: a constant bias b_z about the body's z axis, upright and otherwise still,
    turns the believed heading at b_z: b_z t (the closed form) after t."""
    bz, dt, n = 0.01, 0.005, 2000
    q, b = (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for _ in range(n):
        q, b = mahony(q, b, (0.0, 0.0, bz), (0.0, 0.0, 9.81), dt, 0.0, 0.0)
    heading = 2.0 * math.atan2(q[3], q[0])
    assert heading == pytest.approx(bz * n * dt, rel=1e-9)


def test_the_accelerometer_corrects_tilt_not_heading():
    """Upright and still, a gyro bias on x and z: the filter learns b_x (the accelerometer sees
    the tilt it causes) but not b_z (gravity is along z: heading is unobservable)."""
    dt = 0.005
    q, b = (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for _ in range(int(120 / dt)):
        q, b = mahony(q, b, (0.01, 0.0, 0.01), (0.0, 0.0, 9.81), dt, 1.0, 0.3)
    assert b[0] == pytest.approx(0.01, abs=1e-5)
    assert abs(b[2]) < 1e-9
