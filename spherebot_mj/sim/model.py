"""Build the MuJoCo model of a scenario from ``models/scene.xml`` with ``MjSpec``.

The XML files hold structure (bodies, sites, actuators, cameras, looks); every
physical number comes from the :class:`~spherebot_mj.scenario.Scenario`, so a
file and a scenario never disagree. The controller's gains and beliefs travel in the
model too, as the custom numeric field :data:`~spherebot_mj.control.gains.CONTROLLER`, where
the compiled ``mjcb_control`` of :mod:`spherebot_mj.control.compiled` reads them.

Contact and integration defaults, and why (``scripts/study_contact.py``, paper-a):
  * elliptic cone, condim 3: sliding friction only, so the ball spins freely about
    the vertical as both idealized models assume (the paper's equilibrium spins
    at 1 rad/s).
  * impratio 100: MuJoCo's soft friction creeps inside the cone at a rate
    proportional to 1/impratio. Measured peak slip: 3.3 mm/s at impratio 1,
    0.33 at 10, 0.033 at 100, 0.0033 at 1000. At 100 the creep is far below the
    ~1 mm gap to the rolling model that contact compliance causes anyway (the
    ball rests 0.37 mm into the floor, so it rolls on a slightly shorter lever).
  * RK4 at 1 ms: the control law is continuous in time, like the idealized
    models, and RK4 evaluates it at every stage (4 callbacks a step). The gap to
    the rolling model is the same to 4 digits at 2, 1 and 0.5 ms (converged),
    whereas implicitfast's is first order in dt (1.43 mm at 1 ms, 2.75 mm at 2 ms)
    and it reads a spurious slip proportional to dt. 40 s simulate in ~1.3 s.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from .. import actuation, ground, heightfield, so3
from ..control.gains import CONTROLLER, Gains
from ..control.words import nuserdata as compiled_nuserdata  # the callback's capture and status
from ..errors import CallbackError, SpherebotWarning
from ..scenario import Scenario
from ..scenario.sections import Ground
from . import ground_step

BODY, GEOM, FLOOR, SITE, TARGET = "spherebot", "shell", "floor", "center", "target"
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}
_SOLVERS = {"newton": mujoco.mjtSolver.mjSOL_NEWTON, "cg": mujoco.mjtSolver.mjSOL_CG,
            "pgs": mujoco.mjtSolver.mjSOL_PGS}
_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


def models_dir() -> Path:
    """The folder holding ``spherebot.xml`` and ``scene.xml`` (installed or source tree)."""
    package = Path(__file__).resolve().parent.parent  # spherebot_mj/
    for candidate in (package / "models", package.parent / "models"):  # wheel, source tree
        if (candidate / "scene.xml").exists():
            return candidate
    raise FileNotFoundError(f"models/scene.xml not found beside {package}; reinstall spherebot-mj")


def build_spec(scenario: Scenario, *, scene: str = "scene.xml") -> mujoco.MjSpec:
    """An ``MjSpec`` of ``models/<scene>`` with the scenario's parameters applied."""
    spec = mujoco.MjSpec.from_file(str(models_dir() / scene))
    spec.modelname = f"spherebot {scenario.name}"
    rob, con, sim = scenario.robot, scenario.contact, scenario.simulation
    body = spec.body(BODY)
    body.pos = [0.0, 0.0, rob.radius]
    body.ipos = [0.0, 0.0, 0.0]
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    actuation.of(scenario).build(spec, scenario)  # the shell's inertial and the motors
    shell = spec.geom(GEOM)
    shell.size = [rob.radius, 0.0, 0.0]
    n = scenario.ground.normal
    if n != ground.E3:  # a slope: the floor and the target's disc tilted about the origin
        spec.geom(FLOOR).quat = list(ground.quat(n))
        target = spec.site(TARGET)
        target.quat = list(ground.quat(n))
        target.pos = [0.001 * v for v in n]
    contacts = [shell, spec.geom(FLOOR), *_ground_parts(spec, scenario)]
    for geom in contacts:  # the same values on all: no combination rule applies
        geom.friction = [con.friction, con.torsional_friction, con.rolling_friction]
        geom.condim = con.condim
        geom.solref = list(con.solref)
        geom.solimp = list(con.solimp)
    if scenario.ground.patches:  # the ground's friction decides its contacts (it changes under the ball)
        for geom in contacts[1:]:  # the floor, and what stands on it: a wet patch wets its bumps too
            geom.priority = 1
    opt = spec.option
    opt.timestep = sim.timestep
    opt.integrator = _INTEGRATORS[sim.integrator]
    opt.cone = _CONES[con.cone]
    opt.impratio = con.impratio
    opt.gravity = [0.0, 0.0, -sim.gravity]
    opt.solver = _SOLVERS[sim.solver]
    opt.iterations = sim.iterations
    opt.tolerance = sim.tolerance
    opt.noslip_iterations = sim.noslip_iterations
    g = Gains.from_scenario(scenario)
    # the law's values, then what the actuation's drive reads (see control.gains; never empty)
    spec.add_numeric(name=CONTROLLER, data=(g.numeric() + actuation.of(scenario).data(scenario)) or [0.0])
    if scenario.ground.patches:  # the compiled contact filter's table (sim/ground_step.py), after
        # the controller's field (which comes first), filled once the geoms have their ids
        spec.add_numeric(name=ground_step.GROUND,
                         data=[0.0] * ground_step.size(len(contacts) - 1, len(scenario.ground.patches)))
    spec.nuserdata = compiled_nuserdata(actuation.of(scenario).plan(scenario))
    if scenario.sensing is not None and scenario.sensing.estimated:
        _add_imu(spec, scenario)
        spec.nuserdata += 1  # the last word: the address of the run's sensing (control/compiled_sensed.py)
    return spec


IMU_SITE, GYRO, ACCELEROMETER = "imu", "gyro", "accelerometer"


def _add_imu(spec: mujoco.MjSpec, scenario: Scenario) -> None:
    """The IMU: a site at ``sensing.imu_mount`` (body axes), MuJoCo's gyro and accelerometer on
    it (noise-free: :mod:`spherebot_mj.sensing.imu` adds the errors). Only a scenario whose law
    reads the estimate has them, so every other model is as it was."""
    assert scenario.sensing is not None
    spec.body(BODY).add_site(name=IMU_SITE, pos=list(scenario.sensing.imu_mount), size=[0.01, 0, 0], group=5)
    spec.add_sensor(name=GYRO, type=mujoco.mjtSensor.mjSENS_GYRO, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=IMU_SITE)
    spec.add_sensor(name=ACCELEROMETER, type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE)


def ground_geoms(model: mujoco.MjModel) -> list[int]:
    """The ids of the geoms the ball meets on the ground: the floor, the obstacles, the bumps
    and the height field (by the names :func:`build_spec` gives them)."""
    names = [model.geom(i).name for i in range(model.ngeom)]
    return [i for i, n in enumerate(names)
            if n in (FLOOR, "heightfield") or (n.startswith(("obstacle", "bump")) and n[-1].isdigit())]


PATCH_RGBA = (0.94, 0.89, 0.26, 0.85)  # Okabe-Ito yellow: floor of another friction
OBSTACLE_RGBA = (0.45, 0.42, 0.40, 1.0)  # warm grey: obstacles standing on the floor
BUMP_RGBA = (0.62, 0.56, 0.48, 1.0)  # light brown: the bumps of a rough floor
HIDDEN_GROUP = 4  # geoms that collide but are drawn otherwise (renderers show groups 0-2)


def _cap_mesh(bumps: Sequence[tuple[float, float, float, float]], rho: float, n: tuple = ground.E3,
              slices: int = 24, rings: int = 6) -> tuple[list[float], list[int]]:
    """Vertices and triangles of every bump's cap (x, y, h, R each), for drawing only: a fan
    about the top and ``rings`` rings down to the rim, where the cap meets the floor (on a
    slope of normal ``n``, tilted onto the plane above each bump's (x, y))."""
    Q = so3.quat_to_matrix(np.array(ground.quat(n)))
    vert: list[tuple[float, float, float]] = []
    face: list[tuple[int, int, int]] = []
    for x, y, h, R in bumps:
        top = len(vert)
        vert.append((x, y, h))
        rim = math.asin(min(1.0, rho / R))
        for k in range(1, rings + 1):
            a = k / rings * rim  # polar angle on the bump's sphere
            radius, z = R * math.sin(a), h - R * (1.0 - math.cos(a))
            turns = [2.0 * math.pi * j / slices for j in range(slices)]
            vert += [(x + radius * math.cos(t), y + radius * math.sin(t), z) for t in turns]
        if n != ground.E3:  # onto the plane: about the bump's foot, by the floor's tilt
            z0 = float(ground.height(x, y, n))
            vert[top:] = [tuple(np.array([x, y, z0]) + Q @ np.array([vx - x, vy - y, vz]))
                          for vx, vy, vz in vert[top:]]
        face += [(top, top + 1 + j, top + 1 + (j + 1) % slices) for j in range(slices)]
        for k in range(rings - 1):
            r0, r1 = top + 1 + k * slices, top + 1 + (k + 1) * slices
            for j in range(slices):
                a0, b0, a1, b1 = r0 + j, r0 + (j + 1) % slices, r1 + j, r1 + (j + 1) % slices
                face += [(a0, a1, b1), (a0, b1, b0)]
    return [c for v in vert for c in v], [i for f in face for i in f]


def _ground_parts(spec: mujoco.MjSpec, scenario: Scenario) -> list:
    """The obstacles, boxes standing on the floor, and the bumps, spherical caps (all take the
    contact's values like the floor), and
    each patch's film (drawn, never touched: :mod:`spherebot_mj.sim.patches` sets the floor's
    friction under the ball before every step)."""
    g = scenario.ground
    world = spec.worldbody
    parts = []
    for i, (x, y, length, width, height, yaw) in enumerate(g.obstacles):
        half = 0.5 * np.radians(yaw)
        parts.append(world.add_geom(name=f"obstacle{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                    size=[0.5 * length, 0.5 * width, 0.5 * height], pos=[x, y, 0.5 * height],
                                    quat=[np.cos(half), 0.0, 0.0, np.sin(half)], rgba=list(OBSTACLE_RGBA)))
    n = g.normal  # on a slope each bump stands on the plane above (x, y), along its normal
    for i, (x, y, h, radius) in enumerate(scenario.bumps):  # spherical caps: MuJoCo's exact collider
        foot = (x, y, float(ground.height(x, y, n)))
        parts.append(world.add_geom(name=f"bump{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                                    size=[radius, 0.0, 0.0],
                                    pos=[foot[k] + (h - radius) * n[k] for k in range(3)],
                                    rgba=list(BUMP_RGBA), group=HIDDEN_GROUP))
    if scenario.bumps:  # drawn as one fine mesh: a sphere metres wide is drawn in coarse facets
        vert, face = _cap_mesh(scenario.bumps, 0.25 * g.roughness_wavelength, n)
        spec.add_mesh(name="bumps", uservert=vert, userface=face)
        world.add_geom(name="bumps_drawn", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="bumps", contype=0,
                       conaffinity=0, rgba=list(BUMP_RGBA))
    if g.heightfield is not None and g.heightfield_size is not None:  # its 0 a little below the floor:
        hx, hy, top = g.heightfield_size  # only where it rises is it touched; its highest at top
        field = heightfield.read(g.heightfield)
        spec.add_hfield(name="heightfield", size=[hx, hy, top + heightfield.HEIGHTFIELD_SINK, 0.05],
                        nrow=field.shape[0],
                        ncol=field.shape[1], userdata=field.ravel().tolist())
        parts.append(world.add_geom(name="heightfield", type=mujoco.mjtGeom.mjGEOM_HFIELD,
                                    hfieldname="heightfield", pos=[0.0, 0.0, -heightfield.HEIGHTFIELD_SINK],
                                    rgba=list(BUMP_RGBA)))
    for i, (x0, y0, x1, y1, _) in enumerate(g.patches):
        world.add_geom(name=f"patch{i}", type=mujoco.mjtGeom.mjGEOM_BOX, contype=0, conaffinity=0,
                       size=[0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.0005],
                       pos=[0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0005], rgba=list(PATCH_RGBA))
    return parts


def check_no_hook() -> None:
    """Raise CallbackError while a Python mjcb_control is installed (MuJoCo then refuses to compile)."""
    if mujoco.get_mjcb_control() is not None:
        raise CallbackError(
            "cannot compile a MuJoCo model while a Python mjcb_control is installed "
            "(MuJoCo refuses): compile before entering physics.control_hook"
        )


def compile_model(scenario: Scenario, *, scene: str = "scene.xml") -> mujoco.MjModel:
    """The compiled model of ``scenario``. Must run while no Python mjcb_control is set."""
    check_no_hook()
    return build_spec(scenario, scene=scene).compile()


START_KEY = "start"  # the keyframe holding the scenario's initial state in written MJCF


def to_xml(scenario: Scenario) -> str:
    """Self-contained MJCF text of the scenario's model (what ``spherebot-mj model`` writes),
    with the scenario's initial state as the keyframe :data:`START_KEY` and a comment that
    says the controller is not in the file and how to run it."""
    check_no_hook()
    spec = build_spec(scenario)
    qpos, qvel = initial_state(scenario, spec.compile())
    spec.add_key(name=START_KEY, qpos=qpos.tolist(), qvel=qvel.tolist())
    spec.compile()
    xml = spec.to_xml()
    note = (f"\n  <!-- spherebot-mj model of scenario '{scenario.name}'. The keyframe '{START_KEY}' holds "
            "its initial state (plain MuJoCo: mj_resetDataKeyframe(m, d, 0), or the viewer's "
            f"'Load key'). The controller (law '{scenario.controller.law}') is not in this file: "
            "MuJoCo alone applies no torque. To run the closed loop: spherebot-mj simulate "
            "SCENARIO." + (" Its friction patches are drawn only: spherebot-mj sets the floor's friction "
                           "under the ball before every step." if scenario.ground.patches else "") + " -->")
    head, sep, rest = xml.partition(">")
    return head + sep + note + rest


def rest_height(model: mujoco.MjModel, radius: float) -> float:
    """Height (m) of the centre when the ball rests on the floor: a little less than r.

    Found by letting the ball, started at z = r at rest, settle under gravity with
    zero torque for 2 s or 40 contact time constants, whichever is longer.
    """
    data = mujoco.MjData(model)
    data.qpos[:7] = [0.0, 0.0, radius, 1.0, 0.0, 0.0, 0.0]
    timeconst = float(model.geom_solref[model.geom(GEOM).id][0])
    steps = int(np.ceil(max(2.0, 40.0 * timeconst) / model.opt.timestep))
    messages: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: messages.append(" ".join(str(msg).split())))
    try:
        mujoco.mj_step(model, data, nstep=steps)
    finally:
        mujoco.set_mju_user_warning(previous)
    z = float(data.qpos[2])
    if messages or data.warning.number.any() or not np.isfinite(z) or not 0 < z <= radius:
        from ..errors import DivergenceError

        why = messages[0].rstrip(".") if messages else f"the centre ended at z = {z:g} m"
        raise DivergenceError(f"the ball at rest on the floor, before the run, does not settle ({why}): "
                              "check robot.mass, robot.inertia, the contact's solref and solimp, and "
                              "simulation.timestep")
    return z


_REST: dict[tuple, float] = {}
_PLAIN = {f"ground.{f.name}": f.default for f in dataclasses.fields(Ground)}  # the plain level floor


def _rest_key(s: Scenario) -> tuple:
    """Everything in the model the resting height depends on: the robot, the whole contact and
    every physics option (not the initial pose, the controller, the duration or the output
    grid). A sweep over any of these then settles each robot in its own model."""
    sim = s.simulation
    return (s.robot, s.contact, s.actuators.kind, s.wheels, sim.timestep, sim.integrator, sim.gravity,
            sim.solver, sim.iterations, sim.tolerance, sim.noslip_iterations)


def physics_key(s: Scenario) -> tuple:
    """Scenarios with equal keys compile to the same physics (their models differ only in
    names and the controller's numeric field): the resting key, the actuators and the ground."""
    return (*_rest_key(s), s.actuators, s.ground)


def initial_state(scenario: Scenario, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(qpos (nq,), qvel (nv,)) of the idealized models' start, resting on the floor: the free
    joint's 7 and 6, then the actuation's own joints (the wheels' angles, 0, and speeds).

    The centre is at its resting distance from the floor's plane above (x(0), y(0)) and moves
    as rolling requires: v(0) = (R(0) w(0)) x (l n_p), where l is the distance from the centre
    to the contact point (r less half the penetration) and n_p the floor's normal (e3 when
    level). The resting distance is found on a level floor (on a slope the ball would roll
    away while it settles; on a floor with patches or obstacles it is found on the plain floor).
    """
    r = scenario.robot.radius
    key = _rest_key(scenario)
    n = scenario.ground.normal
    if key not in _REST:  # a sweep settles each kind of robot once
        plain = n == ground.E3 and scenario.ground.plain
        if plain:
            level = model
        else:
            with warnings.catch_warnings():  # the scenario's own warnings were said when it was made
                warnings.simplefilter("ignore", SpherebotWarning)
                level = compile_model(scenario.replace(**_PLAIN))
        _REST[key] = rest_height(level, r)
    d = _REST[key]
    x0, y0 = scenario.initial.position
    z = (d - n[0] * x0 - n[1] * y0) / n[2]
    R0 = np.array(scenario.initial.rotation)
    w0 = np.array(scenario.initial.angular_velocity)
    extra_q, extra_v = actuation.of(scenario).initial(scenario)
    qpos = np.concatenate([scenario.initial.position, [z], so3.quat_from_matrix(R0), extra_q])
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    lever = float(np.dot(n, qpos[:3] - data.contact[0].pos)) if data.ncon else r
    o1, o2, o3 = R0 @ w0
    n1, n2, n3 = n
    v0 = lever * np.array([o2 * n3 - o3 * n2, o3 * n1 - o1 * n3, o1 * n2 - o2 * n1])
    return qpos, np.concatenate([v0, w0, extra_v])
