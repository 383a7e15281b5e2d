"""Reaction wheels inside the shell (``[actuators] kind = "wheels"`` with a ``[wheels]``
table): where a built robot's torque comes from.

Each wheel is a rotor at the shell's centre, on a hinge about its body-fixed unit axis a_i,
with axial inertia I_a and transverse inertia I_t (kg m^2) and mass m_w (kg), all part of
``robot.mass`` and ``robot.inertia``: the robot's inertia *with the rotors locked*, so the
paper's robot is unchanged. A DC motor on each hinge pushes the rotor one way and the shell
the other; its torque falls linearly from the stall torque ``max_torque`` to zero at the
no-load speed ``max_speed`` (back-EMF), and the bearings lose ``friction`` N m s.

The physics (body frame; w the shell's angular velocity, W_i the wheels' speeds relative
to it, n = R^T e3; :mod:`.wheels_math`):

    h = sum_i I_a (a_i . w + W_i) a_i                   the wheels' axial momentum
    I_c = I - sum_i I_a a_i a_i^T                       the shell with the rotors' free axes
    (I_c + m r^2 (E - n n^T)) w' = s - w x I_c w        s = -sum_i (q_i - b W_i) a_i - w x h
    h_i' = q_i - b W_i                                  q_i: the motor's torque on wheel i

(the paper's model with rotors: the same without the m r^2 term). The momentum about the
contact point, M = (I_c + m r^2 (E - n n^T)) w + h, is then constant in space on a flat
floor whatever the motors do: every bit of momentum the shell needs, the wheels must hold.

In MuJoCo each rotor is a body with its own inertial, a hinge joint (``damping`` = b) and a
non-colliding geom; the motor is an affine actuator on the hinge (MuJoCo's quasi-static DC
motor: force = max_torque (v - W / max_speed), v = ctrl in [-1, 1], within +-max_torque by
``forcerange``), so the motor curve is the plant's, in the model file too. The drive
(:func:`~.wheels_math.command`, compiled into ``mjcb_control`` with the law) turns the law's
body torque into the motors' voltages.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from . import rotors
from . import wheels_math as wm
from .kind import Drive, Momentum, Plan

if TYPE_CHECKING:
    from ..scenario import Scenario


def _w(scenario: Scenario) -> Any:
    """The scenario's ``[wheels]`` (a wheeled scenario always has one)."""
    w = scenario.wheels
    assert w is not None, "not a wheeled scenario"
    return w


def sizes(scenario: Scenario) -> tuple[int, int, int]:
    """(nq, nv, nu): the free joint and one hinge and motor per wheel."""
    k = len(_w(scenario).axes)
    return 7 + k, 6 + k, k


def plan(scenario: Scenario) -> Plan:
    """What the compiled callback's drive is: wheels, and how many."""
    return Plan("wheels", len(_w(scenario).axes))


def axes(scenario: Scenario) -> np.ndarray:
    """(k, 3) the wheels' unit axes, body frame."""
    return np.array(_w(scenario).axes, dtype=float)


def shell_inertia(scenario: Scenario) -> np.ndarray:
    """(3, 3): the shell's own inertia (robot.inertia less every rotor's, locked;
    :func:`~.rotors.shell_tensor`)."""
    w = _w(scenario)
    return rotors.shell_tensor(scenario.robot.inertia, axes(scenario), *w.inertia)


def free_inertia(scenario: Scenario) -> np.ndarray:
    """(3, 3) I_c = I - sum_i I_a a_i a_i^T: what the shell's angular acceleration sees (the
    rotors' transverse inertia and mass move with it; their axial inertia does not;
    :func:`~.rotors.free_tensor`)."""
    return rotors.free_tensor(scenario.robot.inertia, axes(scenario), _w(scenario).inertia[0])


def momentum_capacity(scenario: Scenario) -> float:
    """N m s: one wheel's axial momentum at its no-load speed (inf: no speed limit)."""
    w = _w(scenario)
    return w.inertia[0] * w.max_speed


def data(scenario: Scenario) -> list[float]:
    """The drive's data (see :mod:`.wheels_math`): compensation flag, then per wheel its
    axis, its row of A^+, I_a, b, 1 / gain and 1 / W0."""
    w = _w(scenario)
    A = axes(scenario)
    P = np.linalg.pinv(A.T)  # (k, 3): u = -P b is the least-norm solution of A^T-weighted sum
    out = [1.0 if w.gyroscopic_compensation else 0.0]
    gain, _, _ = motors(scenario)
    inv_w0 = 1.0 / w.max_speed  # 0 for max_speed = inf: no back-EMF
    for i, a in enumerate(A):
        out += [*a.tolist(), *P[i].tolist(), w.inertia[0], w.friction, 1.0 / gain, inv_w0]
    return out


def motors(scenario: Scenario) -> tuple[float, float, float]:
    """(gain, bias, limit) of every wheel's motor, as MuJoCo's actuator and
    :func:`~.wheels_math.motor` take them (limit 0: ideal motors)."""
    w = _w(scenario)
    if math.isinf(w.max_torque):
        return 1.0, 0.0, 0.0
    return w.max_torque, -w.max_torque / w.max_speed, w.max_torque  # bias 0 at max_speed = inf


def build(spec: Any, scenario: Scenario) -> None:
    """Replace the body-torque motors of ``models/spherebot.xml`` by the wheels: the shell's
    inertial less the rotors', a rotor body, hinge and motor per wheel."""
    import mujoco

    w = _w(scenario)
    body = spec.body("spherebot")
    Ish = shell_inertia(scenario)
    body.mass = scenario.robot.mass - len(w.axes) * w.mass
    body.inertia = [0.0, 0.0, 0.0]
    body.fullinertia = [Ish[0, 0], Ish[1, 1], Ish[2, 2], Ish[0, 1], Ish[0, 2], Ish[1, 2]]
    for act in list(spec.actuators):
        spec.delete(act)
    gain, bias, limit = motors(scenario)
    r = scenario.robot.radius
    for i, a in enumerate(axes(scenario)):
        rotor = body.add_body(name=f"wheel_{i}", pos=[0.0, 0.0, 0.0])
        rotor.mass = w.mass
        rotor.ipos = [0.0, 0.0, 0.0]
        rotor.iquat = _z_to(a)  # its principal axes: the transverse pair, and a_i (exact, so a
        rotor.inertia = [w.inertia[1], w.inertia[1], w.inertia[0]]  # thin disc's I_a = 2 I_t passes)
        rotor.explicitinertial = True
        rotor.add_joint(name=f"wheel_{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=a.tolist(),
                        damping=w.friction)
        # a disc inside the shell, for the eye only: it collides with nothing and weighs nothing
        quat = _z_to(a)
        rotor.add_geom(name=f"wheel_{i}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.3 * r, 0.02 * r, 0.0],
                       quat=quat, contype=0, conaffinity=0, group=4, mass=0.0, rgba=[0.4, 0.4, 0.45, 1.0])
        act = spec.add_actuator(name=f"motor_{i}", target=f"wheel_{i}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        act.gainprm[0] = gain
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE if bias != 0 else mujoco.mjtBias.mjBIAS_NONE
        act.biasprm[2] = bias
        if limit > 0:  # the voltage within +-1, the current (torque) within the stall torque
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-1.0, 1.0]
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-limit, limit]
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def _z_to(a: np.ndarray) -> list[float]:
    """Quaternion (w, x, y, z) turning +z onto the unit vector ``a``."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ a)
    if c < -1 + 1e-12:
        return [0.0, 1.0, 0.0, 0.0]
    v = np.cross(z, a)
    q = np.array([1.0 + c, *v])
    return (q / np.linalg.norm(q)).tolist()


def initial(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(wheel angles (k,) = 0, wheel speeds (k,) rad/s relative to the shell)."""
    W = scenario.initial.wheel_speeds or (0.0,) * len(_w(scenario).axes)
    return np.zeros(len(W)), np.array(W, dtype=float)


def momentum_vector(w: np.ndarray, W: np.ndarray, scenario: Scenario) -> np.ndarray:
    """h (..., 3), N m s, body frame, from w (..., 3) and W (..., k)."""
    A = axes(scenario)
    ia = _w(scenario).inertia[0]
    return ia * (np.einsum("...j,kj->...k", w, A) + W) @ A


def wheel_momenta(w: np.ndarray, W: np.ndarray, scenario: Scenario) -> np.ndarray:
    """h_i (..., k), N m s: each wheel's absolute axial momentum I_a (a_i . w + W_i)."""
    return _w(scenario).inertia[0] * (np.einsum("...j,kj->...k", w, axes(scenario)) + W)


def contact_momentum(R: np.ndarray, w: np.ndarray, W: np.ndarray, v: np.ndarray, z: np.ndarray | float,
                     scenario: Scenario, mass: float) -> np.ndarray:
    """(..., 3) N m s, world frame: the angular momentum about the contact point below the
    centre, R (I_c w + h) + m z e3 x v, for the centre's height z (m) and velocity v
    (..., 3, m/s, world); ``mass`` is the model's rolling mass (0 for the paper's model)."""
    Ic = free_inertia(scenario)
    body = w @ Ic.T + momentum_vector(w, W, scenario)
    zz = np.asarray(z, dtype=float)[..., None]
    e3xv = np.stack([-v[..., 1], v[..., 0], np.zeros_like(v[..., 0])], axis=-1)
    return np.einsum("...ij,...j->...i", R, body) + mass * zz * e3xv


def kinetic_energy(w: np.ndarray, W: np.ndarray, v: np.ndarray, scenario: Scenario,
                   mass: float) -> np.ndarray:
    """T (...,), J: the centre's translation (``mass``: 0 for the paper's model), the shell's
    rotation with the rotors' free axes, and the wheels' spin sum_i h_i^2 / (2 I_a)."""
    Ic = free_inertia(scenario)
    h = wheel_momenta(w, W, scenario)
    return (0.5 * mass * np.sum(v * v, axis=-1) + 0.5 * np.einsum("...i,ij,...j->...", w, Ic, w)
            + np.sum(h * h, axis=-1) / (2.0 * _w(scenario).inertia[0]))


def rolling_velocity(R: np.ndarray, w: np.ndarray, lever: float) -> np.ndarray:
    """(..., 3) m/s: the centre's velocity when rolling without slip, lever (R w) x e3."""
    spatial = np.einsum("...ij,...j->...i", R, w)
    return lever * np.stack([spatial[..., 1], -spatial[..., 0], np.zeros_like(spatial[..., 0])], axis=-1)


def equivalent_torque(w: np.ndarray, W: np.ndarray, q: np.ndarray, scenario: Scenario) -> np.ndarray:
    """(..., 3) N m: the body torque the wheels give the shell, -sum_i (q_i - b W_i) a_i - w x h
    (the law's, while no limit is hit): what ``Trajectory.torque`` holds for a wheeled robot."""
    A = axes(scenario)
    net = q - _w(scenario).friction * W
    return -net @ A - np.cross(w, momentum_vector(w, W, scenario))




def drive(scenario: Scenario) -> Drive:
    """``drive(t1, t2, t3, qvel, ctrl)``: the Python callbacks' drive, the very arithmetic the
    compiled callback runs (:func:`~.wheels_math.command`) on floats."""
    p = [float(v) for v in data(scenario)]
    k = len(_w(scenario).axes)

    def apply(t1: float, t2: float, t3: float, qvel: Any, ctrl: Any) -> None:
        v = qvel.tolist() if hasattr(qvel, "tolist") else list(qvel)
        wm.command(t1, t2, t3, v[3], v[4], v[5], v[6:6 + k], p, k, ctrl)

    return apply


def momentum(scenario: Scenario) -> Momentum:
    """``momentum(qvel)``: the wheels' axial momentum h (3, N m s, body frame) from MuJoCo's
    qvel (or a list laid out as it), the arithmetic the compiled callback runs."""
    p = [float(v) for v in data(scenario)]
    k = len(_w(scenario).axes)

    def h(qvel: Any) -> tuple[float, float, float]:
        v = qvel.tolist() if hasattr(qvel, "tolist") else list(qvel)
        return wm.momentum(v[3], v[4], v[5], v[6:6 + k], p, k)

    return h
