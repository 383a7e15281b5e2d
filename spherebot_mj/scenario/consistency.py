"""The cross-section checks: what each section allows on its own may still not fit the
others (wheels heavier than the robot, a start inside an obstacle, a controller rate that
does not divide the physics rate). :func:`check` refuses such a scenario with a one-line
``ScenarioError`` naming the keys and the fix; :func:`warnings` lists the legal but unusual
choices. Plain functions of a :class:`~spherebot_mj.scenario.core.Scenario`, which runs
:func:`check` when it is built."""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np

from .. import ground, heightfield
from ..actuation import rotors
from ..errors import ScenarioError

if TYPE_CHECKING:
    from .core import Scenario

# What recording one run takes per output sample, at most (MuJoCo's: state, torque, contact
# diagnostics and the trajectory's arrays, float64), to refuse a run that cannot fit.
BYTES_PER_SAMPLE = 64 * 8
BUMP_STEPS = 20  # timesteps a ball at 1 m/s takes at least across half a bump


def check(scenario: Scenario) -> None:
    """Every cross-section check, in order; the first that fails raises."""
    check_actuation(scenario)
    check_start_clear(scenario)
    check_start_on_flat_field(scenario)
    check_bumps(scenario)
    check_sensing(scenario)
    check_controller_rate(scenario)
    check_law_budget(scenario)
    check_memory(scenario)


def check_law_budget(scenario: Scenario) -> None:
    """A law that shares out the torque its actuators give (``Law.bounded_torque``: ``los-momentum``
    cuts its travel spin and rolling rate by how much of it holding the momentum takes) needs a
    finite budget: an unbounded one leaves nothing to share (inf - inf), and the law would answer
    NaN at its first call."""
    law = scenario.law
    if not law.bounded_torque:
        return
    names = [p.name for p in law.params]
    if math.isfinite(scenario.law_values[names.index("torque_budget")]):
        return
    if scenario.controller.torque_budget is not None:
        why, fix = f"controller.torque_budget = {scenario.controller.torque_budget:g}", (
            "give it a finite value")
    elif scenario.wheels is not None:
        why, fix = "wheels.max_torque = inf (motors without a stall torque)", (
            "give wheels.max_torque or controller.torque_budget")
    else:
        why, fix = "body torques without actuators.torque_limit", (
            "set actuators.torque_limit or controller.torque_budget, give it reaction wheels "
            "(actuators.kind = \"wheels\")")
    raise ScenarioError(f"controller.law = '{law.name}' budgets the torque its actuators give, and with "
                        f"{why} it is unbounded: {fix}, or use the law 'los'")


def _memory_bytes() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):  # not POSIX: assume a modest machine
        return 8.0 * 2**30


def check_controller_rate(scenario: Scenario) -> None:
    """controller.rate, if given, is a whole number of physics steps per update."""
    rate, dt = scenario.controller.rate, scenario.simulation.timestep
    if rate is not None:
        hold = 1.0 / (rate * dt)
        if hold < 1 - 1e-9 or abs(hold - round(hold)) > 1e-6 * hold:
            raise ScenarioError(
                f"controller.rate = {rate:g} Hz must divide the physics rate {1 / dt:g} Hz "
                "(a whole number of timesteps per controller update)"
            )


def check_memory(scenario: Scenario) -> None:
    """Recording one run (:data:`BYTES_PER_SAMPLE` per output sample) fits in half this
    machine's memory."""
    sim = scenario.simulation
    n = scenario.n_samples
    need, have = n * BYTES_PER_SAMPLE, _memory_bytes()
    if need > have / 2:
        raise ScenarioError(
            f"simulation.duration = {sim.duration:g} s at simulation.sample_rate = "
            f"{sim.sample_rate:g} Hz is {n:.3g} samples, about {need / 2**30:.3g} GiB to record one "
            f"run (this machine has {have / 2**30:.3g} GiB): shorten simulation.duration or lower "
            "simulation.sample_rate")


def check_sensing(scenario: Scenario) -> None:
    """[sensing] against the physics step, the shell and the controller's own keys."""
    se, dt, c = scenario.sensing, scenario.simulation.timestep, scenario.controller
    if se is None:
        return
    for key, period in (("rate", 1.0 / se.rate), ("latency", se.latency)):
        steps = period / dt
        if (key == "rate" and steps < 1 - 1e-9) or abs(steps - round(steps)) > 1e-6 * max(steps, 1.0):
            raise ScenarioError(
                f"sensing.{key} = {getattr(se, key):g} {'Hz' if key == 'rate' else 's'} must be a whole "
                f"number of physics steps ({1 / dt:g} Hz)")
    if se.fix_rate:
        per = se.rate / se.fix_rate
        if abs(per - round(per)) > 1e-6 * per:
            raise ScenarioError(f"sensing.fix_rate = {se.fix_rate:g} Hz must divide sensing.rate = "
                                f"{se.rate:g} Hz (a fix arrives at an estimator update)")
    if se.encoder_cpr and scenario.wheels is None:
        raise ScenarioError(f"sensing.encoder_cpr = {se.encoder_cpr} on a robot without wheels (it has "
                            "no wheel to count): set it to 0, or give the robot wheels")
    if math.hypot(*se.imu_mount) >= scenario.robot.radius:
        raise ScenarioError(f"sensing.imu_mount = {list(se.imu_mount)} lies outside the shell (radius "
                            f"{scenario.robot.radius:g} m): mount the IMU inside the ball")
    if se.estimated:
        noisy = [k for k in ("noise_position", "noise_attitude", "noise_angular_velocity",
                             "noise_wheel_speed") if getattr(c, k)]
        if noisy:
            raise ScenarioError(f"controller.{noisy[0]} with [sensing] state = \"estimated\": the "
                                "estimator's sensors carry their own noise; set controller.noise_* to 0")
        if c.rate is not None and abs(c.rate - se.rate) > 1e-9 * se.rate:
            raise ScenarioError(f"controller.rate = {c.rate:g} Hz with [sensing] state = \"estimated\": "
                                f"the law updates with the estimator at sensing.rate = {se.rate:g} Hz; "
                                "remove controller.rate")


def check_bumps(scenario: Scenario) -> None:
    """Bumps the solver resolves: at 1 m/s the ball crosses a bump's half-width (a quarter of
    the wavelength) in at least :data:`BUMP_STEPS` timesteps."""
    g, dt = scenario.ground, scenario.simulation.timestep
    if g.roughness_amplitude and 0.25 * g.roughness_wavelength < BUMP_STEPS * dt:
        need = 4.0 * BUMP_STEPS * dt
        raise ScenarioError(
            f"ground.roughness_wavelength = {g.roughness_wavelength:g} m is finer than the solver "
            f"resolves at simulation.timestep = {dt:g} s (a ball at 1 m/s would cross a bump in under "
            f"{BUMP_STEPS} steps): give at least {need:g} m, or a smaller timestep")


def _places(scenario: Scenario) -> tuple[tuple[str, tuple[float, float]], ...]:
    """Where the ball must be able to rest on the plain floor: its start and the target."""
    start = scenario.initial.position
    return ((f"initial.position = {list(start)} puts the ball", start),
            ("the target (the origin, where the ball comes to rest) lies", (0.0, 0.0)))


def check_start_on_flat_field(scenario: Scenario) -> None:
    """On a height field the ball starts, and comes to rest at the target, where the field
    lies below the floor (its flat lowest value)."""
    g, r = scenario.ground, scenario.robot.radius
    if g.heightfield is None or g.heightfield_size is None:
        return
    hx, hy, top = g.heightfield_size
    field = heightfield.read(g.heightfield)
    ys, xs = np.linspace(-hy, hy, field.shape[0]), np.linspace(-hx, hx, field.shape[1])
    for what, (x0, y0) in _places(scenario):
        near = np.hypot(xs[None, :] - x0, ys[:, None] - y0) <= r
        if not near.any():
            continue
        rise = float(field[near].max()) * (top + heightfield.HEIGHTFIELD_SINK) - heightfield.HEIGHTFIELD_SINK
        if rise > 0.0:
            raise ScenarioError(f"{what} on ground.heightfield where it rises {rise:.3g} m: start the "
                                "ball, and put the target, where the field is flat (its lowest value)")


def check_start_clear(scenario: Scenario) -> None:
    """The ball does not start inside an obstacle, nor does one stand on the target (where the
    ball comes to rest): the footprint's horizontal distance d from the point must exceed the
    sphere's reach at the box's top, sqrt(r^2 - (r - h)^2) (r if h >= r)."""
    r = scenario.robot.radius
    for what, (x0, y0) in _places(scenario):
        for i, (x, y, length, width, height, yaw) in enumerate(scenario.ground.obstacles):
            u, v = ground.box_axes(x0, y0, (x, y, length, width, height, yaw))
            d = math.hypot(max(abs(u) - 0.5 * length, 0.0), max(abs(v) - 0.5 * width, 0.0))
            reach = r if height >= r else math.sqrt(r * r - (r - height) ** 2)
            if d < reach:
                raise ScenarioError(f"{what} inside ground.obstacles[{i}] ({d:.3g} m from its footprint, "
                                    f"within the ball's {reach:.3g} m reach at its {height:g} m top): "
                                    "keep the start and the target clear of it")


def check_actuation(scenario: Scenario) -> None:
    """The actuators against the robot, the start and the integrator (one line each)."""
    w, rob = scenario.wheels, scenario.robot
    W0 = scenario.initial.wheel_speeds
    if scenario.actuators.kind != "wheels":
        if w is not None:
            raise ScenarioError("a [wheels] table needs [actuators] kind = \"wheels\" (now "
                                f"{scenario.actuators.kind!r}): set it, or remove [wheels]")
        if W0:
            raise ScenarioError("initial.wheel_speeds needs [actuators] kind = \"wheels\"")
        if scenario.controller.noise_wheel_speed:
            nw = scenario.controller.noise_wheel_speed
            raise ScenarioError(f"controller.noise_wheel_speed = {nw:g} needs "
                                "[actuators] kind = \"wheels\" (a robot without wheels measures no wheel "
                                "speed): set it to 0, or give the robot wheels")
        return
    assert w is not None
    k = len(w.axes)
    if k * w.mass >= rob.mass:
        raise ScenarioError(f"wheels.mass = {w.mass:g} kg: {k} wheels weigh {k * w.mass:g} kg, not less "
                            f"than robot.mass = {rob.mass:g} kg (the wheels are part of the robot): "
                            "lighter wheels, or a heavier robot")
    shell = rotors.shell_tensor(rob.inertia, np.array(w.axes), *w.inertia)
    moments = np.linalg.eigvalsh(shell)
    if moments[0] <= 0 or moments[0] + moments[1] < moments[2] * (1 - 1e-9):
        raise ScenarioError(
            f"wheels.inertia = {list(w.inertia)}: {k} rotors leave the shell the moments "
            f"{', '.join(f'{m:.4g}' for m in moments)} kg m^2 (robot.inertia less the rotors'), "
            "which no body has (each must be > 0, and no more than the sum of the other two): "
            "smaller wheels, or a robot with more inertia")
    if W0 is not None and len(W0) != k:
        raise ScenarioError(f"initial.wheel_speeds = {list(W0)}: {len(W0)} speeds for {k} wheels: "
                            "give one per wheels.axes entry")
    if scenario.simulation.integrator == "implicitfast":
        raise ScenarioError(
            "simulation.integrator = \"implicitfast\" drops the gyroscopic derivatives that spinning "
            "wheels make (energy drifts 1e-3 in 20 s at 600 rad/s): use \"rk4\" (the default) or "
            "\"implicit\" with wheels")


def warnings(scenario: Scenario) -> list[str]:
    """Legal but unusual choices, as one-line messages (:meth:`Scenario.warnings
    <spherebot_mj.scenario.core.Scenario.warnings>`)."""
    out = []
    for who, J in (("robot", scenario.robot.inertia), ("controller", scenario.controller.inertia)):
        if scenario.controller.law == "paper" and J is not None and not (J[0] < J[1] < J[2]):
            out.append(
                f"{who}.inertia = {list(J)} violates the paper's Assumption 1 (J1 < J2 < J3); "
                "its stability proof does not cover this robot"
            )
    bound = scenario.robot.mass_bound
    if scenario.robot.mass < bound:
        out.append(
            f"robot.mass = {scenario.robot.mass} kg is below {bound:.4g} kg, the least mass inside "
            f"a ball of radius {scenario.robot.radius} m that has this inertia (a small-mass study?)"
        )
    w, W0 = scenario.wheels, scenario.initial.wheel_speeds
    if w is not None and W0 and max(abs(v) for v in W0) >= w.max_speed:
        out.append(f"initial.wheel_speeds = {list(W0)}: a wheel starts at or beyond its no-load speed "
                   f"wheels.max_speed = {w.max_speed:g} rad/s, where its motor can only brake it")
    if w is not None:
        free = rotors.free_tensor(scenario.robot.inertia, np.array(w.axes), w.inertia[0])
        off = float(np.abs(free - np.diag(np.diag(free))).max())
        if off > 1e-9 * float(np.abs(free).max()):
            out.append(f"wheels.axes: the shell's inertia with the rotors free has products of "
                       f"inertia up to {off:.3g} kg m^2 (axes other than the body axes), while a law "
                       "believes only its diagonal (J1, J2, J3): the drive then realizes the law's "
                       "torque on a slightly different body; put the wheels on the body axes, or on a "
                       "symmetric pyramid")
    return out
