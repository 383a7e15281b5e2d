"""The scenario: one typed, validated source of truth for a run.

A ``Scenario`` feeds the MJCF builder, the idealized models, the controller
and every output. Load one with ``load`` (a built-in name or a TOML path)
or ``from_dict``; construct sections directly from Python and they validate the
same way. Units are SI throughout: m, kg, s, rad, N m.

Errors are ``ScenarioError`` with one line naming the
key, the value and what is allowed; legal but unusual choices (the paper's
Assumption 1 violated, a mass too small to hold the inertia) give a
``SpherebotWarning``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import os
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import ground
from ..control import registry
from ..control.law import Law
from ..errors import ScenarioError, SpherebotWarning
from .fields import unknown_key_error
from .sections import (  # the package re-exports the sections' constants from sections.py itself
    Actuators,
    Checks,
    Contact,
    Controller,
    Ground,
    Initial,
    Robot,
    Simulation,
    Wheels,
)
from .sensing import Sensing

SECTIONS: dict[str, type] = {
    "robot": Robot,
    "controller": Controller,
    "initial": Initial,
    "contact": Contact,
    "ground": Ground,
    "actuators": Actuators,
    "wheels": Wheels,
    "simulation": Simulation,
    "checks": Checks,
    "sensing": Sensing,
}
OPTIONAL_SECTIONS = ("wheels", "sensing")  # None unless the scenario has them (and then not written out)


# What recording one run takes per output sample, at most (MuJoCo's: state, torque, contact
# diagnostics and the trajectory's arrays, float64), to refuse a run that cannot fit.
BYTES_PER_SAMPLE = 64 * 8
NAME_CHARS = "letters, digits, '.', '_' and '-'"


def _memory_bytes() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):  # not POSIX: assume a modest machine
        return 8.0 * 2**30


def check_name(name: Any, key: str) -> None:
    """A name that becomes part of file names: a safe slug, or a one-line ScenarioError."""
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{key} = {name!r}: must be a non-empty string")
    if (len(name) > 100 or name.startswith(".") or
            not all(c.isascii() and (c.isalnum() or c in "._-") for c in name)):
        raise ScenarioError(f"{key} = {name!r}: names become file names; use at most 100 {NAME_CHARS}, "
                            "not starting with '.'")


def slug(text: str) -> str:
    """``text`` made into a valid name (for names taken from file names)."""
    out = "".join(c if c.isascii() and (c.isalnum() or c in "._-") else "-" for c in text).lstrip(".")
    return out[:100] or "scenario"


BUMP_STEPS = 20  # timesteps a ball at 1 m/s takes at least across half a bump


@dataclass(frozen=True)
class Scenario:
    """A complete run description. Build from sections, ``from_dict`` or ``load``."""

    name: str = "scenario"
    robot: Robot = dataclasses.field(default_factory=Robot)
    controller: Controller = dataclasses.field(default_factory=Controller)
    initial: Initial = dataclasses.field(default_factory=Initial)
    contact: Contact = dataclasses.field(default_factory=Contact)
    ground: Ground = dataclasses.field(default_factory=Ground)
    actuators: Actuators = dataclasses.field(default_factory=Actuators)
    wheels: Wheels | None = None  # with actuators.kind = "wheels" (default wheels if not given)
    simulation: Simulation = dataclasses.field(default_factory=Simulation)
    checks: Checks = dataclasses.field(default_factory=Checks)
    sensing: Sensing | None = None  # what the robot measures; None: its law reads the truth

    def __post_init__(self) -> None:
        check_name(self.name, "name")
        if self.actuators.kind == "wheels" and self.wheels is None:
            object.__setattr__(self, "wheels", Wheels())
        for key, cls in SECTIONS.items():
            value = getattr(self, key)
            if not isinstance(value, cls) and not (value is None and key in OPTIONAL_SECTIONS):
                raise ScenarioError(f"[{key}] must be a {cls.__name__}, got {value!r}")
        self._check_actuation()
        self._check_start_clear()
        self._check_start_on_flat_field()
        self._check_bumps()
        self._check_sensing()
        rate, dt = self.controller.rate, self.simulation.timestep
        if rate is not None:
            hold = 1.0 / (rate * dt)
            if hold < 1 - 1e-9 or abs(hold - round(hold)) > 1e-6 * hold:
                raise ScenarioError(
                    f"controller.rate = {rate:g} Hz must divide the physics rate {1 / dt:g} Hz "
                    "(a whole number of timesteps per controller update)"
                )
        sim = self.simulation
        n = self.n_samples
        need, have = n * BYTES_PER_SAMPLE, _memory_bytes()
        if need > have / 2:
            raise ScenarioError(
                f"simulation.duration = {sim.duration:g} s at simulation.sample_rate = "
                f"{sim.sample_rate:g} Hz is {n:.3g} samples, about {need / 2**30:.3g} GiB to record one "
                f"run (this machine has {have / 2**30:.3g} GiB): shorten simulation.duration or lower "
                "simulation.sample_rate")

    def _check_sensing(self) -> None:
        """[sensing] against the physics step, the shell and the controller's own keys."""
        se, dt, c = self.sensing, self.simulation.timestep, self.controller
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
        if se.encoder_cpr and self.wheels is None:
            raise ScenarioError(f"sensing.encoder_cpr = {se.encoder_cpr} on a robot without wheels (it has "
                                "no wheel to count): set it to 0, or give the robot wheels")
        if math.hypot(*se.imu_mount) >= self.robot.radius:
            raise ScenarioError(f"sensing.imu_mount = {list(se.imu_mount)} lies outside the shell (radius "
                                f"{self.robot.radius:g} m): mount the IMU inside the ball")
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

    def _check_bumps(self) -> None:
        """Bumps the solver resolves: at 1 m/s the ball crosses a bump's half-width (a quarter of
        the wavelength) in at least :data:`BUMP_STEPS` timesteps."""
        g, dt = self.ground, self.simulation.timestep
        if g.roughness_amplitude and 0.25 * g.roughness_wavelength < BUMP_STEPS * dt:
            need = 4.0 * BUMP_STEPS * dt
            raise ScenarioError(
                f"ground.roughness_wavelength = {g.roughness_wavelength:g} m is finer than the solver "
                f"resolves at simulation.timestep = {dt:g} s (a ball at 1 m/s would cross a bump in under "
                f"{BUMP_STEPS} steps): give at least {need:g} m, or a smaller timestep")

    def _places(self) -> tuple[tuple[str, tuple[float, float]], ...]:
        """Where the ball must be able to rest on the plain floor: its start and the target."""
        return ((f"initial.position = {list(self.initial.position)} puts the ball", self.initial.position),
                ("the target (the origin, where the ball comes to rest) lies", (0.0, 0.0)))

    def _check_start_on_flat_field(self) -> None:
        """On a height field the ball starts, and comes to rest at the target, where the field
        lies below the floor (its flat lowest value)."""
        g, r = self.ground, self.robot.radius
        if g.heightfield is None or g.heightfield_size is None:
            return
        hx, hy, top = g.heightfield_size
        field = ground.read_heightfield(g.heightfield)
        ys, xs = np.linspace(-hy, hy, field.shape[0]), np.linspace(-hx, hx, field.shape[1])
        for what, (x0, y0) in self._places():
            near = np.hypot(xs[None, :] - x0, ys[:, None] - y0) <= r
            if not near.any():
                continue
            rise = float(field[near].max()) * (top + ground.HEIGHTFIELD_SINK) - ground.HEIGHTFIELD_SINK
            if rise > 0.0:
                raise ScenarioError(f"{what} on ground.heightfield where it rises {rise:.3g} m: start the "
                                    "ball, and put the target, where the field is flat (its lowest value)")

    def _check_start_clear(self) -> None:
        """The ball does not start inside an obstacle, nor does one stand on the target (where the
        ball comes to rest): the footprint's horizontal distance d from the point must exceed the
        sphere's reach at the box's top, sqrt(r^2 - (r - h)^2) (r if h >= r)."""
        r = self.robot.radius
        for what, (x0, y0) in self._places():
            for i, (x, y, length, width, height, yaw) in enumerate(self.ground.obstacles):
                u, v = ground.box_axes(x0, y0, (x, y, length, width, height, yaw))
                d = math.hypot(max(abs(u) - 0.5 * length, 0.0), max(abs(v) - 0.5 * width, 0.0))
                reach = r if height >= r else math.sqrt(r * r - (r - height) ** 2)
                if d < reach:
                    raise ScenarioError(f"{what} inside ground.obstacles[{i}] ({d:.3g} m from its footprint, "
                                        f"within the ball's {reach:.3g} m reach at its {height:g} m top): "
                                        "keep the start and the target clear of it")

    def _check_actuation(self) -> None:
        """The actuators against the robot, the start and the integrator (one line each)."""
        w, rob = self.wheels, self.robot
        W0 = self.initial.wheel_speeds
        if self.actuators.kind != "wheels":
            if w is not None:
                raise ScenarioError("a [wheels] table needs [actuators] kind = \"wheels\" (now "
                                    f"{self.actuators.kind!r}): set it, or remove [wheels]")
            if W0:
                raise ScenarioError("initial.wheel_speeds needs [actuators] kind = \"wheels\"")
            if self.controller.noise_wheel_speed:
                nw = self.controller.noise_wheel_speed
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
        A = np.array(w.axes)
        axial, transverse = w.inertia
        rotors = sum(transverse * (np.eye(3) - np.outer(a, a)) + axial * np.outer(a, a) for a in A)
        shell = np.diag(rob.inertia) - rotors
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
        if self.simulation.integrator == "implicitfast":
            raise ScenarioError(
                "simulation.integrator = \"implicitfast\" drops the gyroscopic derivatives that spinning "
                "wheels make (energy drifts 1e-3 in 20 s at 600 rad/s): use \"rk4\" (the default) or "
                "\"implicit\" with wheels")

    # Derived quantities used by every consumer: computed here, never copied.
    @functools.cached_property
    def bumps(self) -> tuple[tuple[float, float, float, float], ...]:
        """The floor's bumps (x, y, height, sphere radius; m) that MuJoCo's model holds: the
        ground's (:meth:`Ground.bumps`) less any a ball resting at the start or at the target
        (the origin) would touch (:func:`spherebot_mj.ground.bump_reach`): it starts at rest on
        the plain floor, and the target can be reached at rest."""
        r = self.robot.radius
        x0, y0 = self.initial.position
        return tuple((x, y, h, R) for x, y, h, R in self.ground.bumps()
                     if min(math.hypot(x - x0, y - y0), math.hypot(x, y)) >= ground.bump_reach(h, R, r))

    @property
    def controller_radius(self) -> float:
        return self.controller.radius if self.controller.radius is not None else self.robot.radius

    @property
    def controller_mass(self) -> float:
        return self.controller.mass if self.controller.mass is not None else self.robot.mass

    @property
    def law(self) -> Law:
        """The control law (``Law``) of ``controller.law``, as resolved when the scenario was
        built (its code and ``fingerprint``)."""
        return self.controller.bound_law

    @property
    def plant_inertia(self) -> tuple[float, float, float]:
        """(J1, J2, J3), kg m^2: the principal moments a law's torque acts on. The robot's own
        (``robot.inertia``); with wheels, the shell's with the rotors free about their axes,
        I - sum_i I_a a_i a_i^T (its diagonal, where the wheels' axes are not the body axes)."""
        if self.wheels is None:
            return self.robot.inertia
        ia = self.wheels.inertia[0]
        free = np.diag(self.robot.inertia) - ia * sum(np.outer(a, a) for a in np.array(self.wheels.axes))
        return (float(free[0, 0]), float(free[1, 1]), float(free[2, 2]))

    @property
    def initial_momentum(self) -> tuple[float, float, float]:
        """The wheels' axial momentum h (N m s, body frame) at the start: sum_i I_a (a_i . w(0) +
        W_i(0)) a_i; zeros without wheels."""
        if self.wheels is None:
            return (0.0, 0.0, 0.0)
        A = np.array(self.wheels.axes)
        W0 = np.array(self.initial.wheel_speeds or [0.0] * len(A))
        h = self.wheels.inertia[0] * (A @ np.array(self.initial.angular_velocity) + W0) @ A
        return (float(h[0]), float(h[1]), float(h[2]))

    @property
    def actuator_budget(self) -> dict[str, float]:
        """What the actuators can give, as a law believes it: ``torque_budget`` (N m, the
        wheels' stall torque, or the smallest body-torque limit; inf without a limit) and
        ``momentum_budget`` (N m s, what one wheel holds at its no-load speed; inf for body
        torques)."""
        w = self.wheels
        if w is not None:
            return {"torque_budget": w.max_torque, "momentum_budget": w.inertia[0] * w.max_speed}
        lim = self.actuators.torque_limit
        return {"torque_budget": min(lim) if lim is not None else math.inf, "momentum_budget": math.inf}

    @property
    def law_values(self) -> tuple[float, ...]:
        """The numbers the law takes after ``w``, in its order: its parameters and beliefs
        (by default the robot's own, and with wheels the shell's inertia a torque acts on)."""
        c, rob = self.controller, self.robot
        n = self.ground.normal
        robot = {"radius": rob.radius, "mass": rob.mass, **dict(zip(("J1", "J2", "J3"), self.plant_inertia)),
                 **self.actuator_budget, "n1": n[0], "n2": n[1], "gravity": self.simulation.gravity}
        given = {k: v for k, v in (("radius", c.radius), ("mass", c.mass), ("torque_budget", c.torque_budget),
                                   ("momentum_budget", c.momentum_budget)) if v is not None}
        if c.inertia is not None:
            given.update(zip(("J1", "J2", "J3"), c.inertia))
        if c.slope_deg is not None or c.slope_azimuth_deg is not None:  # a believed floor
            g = self.ground
            slope = g.slope_deg if c.slope_deg is None else c.slope_deg
            azimuth = g.slope_azimuth_deg if c.slope_azimuth_deg is None else c.slope_azimuth_deg
            believed = ground.normal(slope, azimuth)
            given.update(n1=believed[0], n2=believed[1])
        return self.law.values(c.law_params, given, robot)

    @property
    def spin_rate(self) -> float:
        """The spin about the world vertical (rad/s) the law claims: R w -> spin_rate e3."""
        law = self.law
        return self.controller.law_params[law.spin] if law.spin else 1.0

    @property
    def los_direction(self) -> str:
        """Where the law claims Z_b ends: "up" (along Z_i) or "down"."""
        law = self.law
        if law.direction:
            return "up" if self.controller.law_params[law.direction] > 0 else "down"
        return self.checks.line_of_sight

    @property
    def controller_inertia(self) -> tuple[float, float, float]:
        c = self.controller.inertia
        return c if c is not None else self.plant_inertia

    @property
    def n_samples(self) -> int:
        """Number of output samples, t = 0 .. duration inclusive."""
        return int(math.floor(self.simulation.duration * self.simulation.sample_rate + 1e-9)) + 1

    @property
    def sample_times(self) -> np.ndarray:
        """The uniform output grid (s), shape (n_samples,)."""
        return np.arange(self.n_samples) / self.simulation.sample_rate

    def replace(self, **changes: Any) -> Scenario:
        """A copy with dotted keys changed, e.g. ``replace(**{"robot.mass": 1.0})``.

        Changing ``controller.law`` drops the old law's parameters (set the new law's
        in the same call, e.g. ``**{"controller.law": "los", "controller.s": 2.0}``). Keeping
        it keeps the very code this scenario runs, even if its file has been edited since.
        """
        data = to_dict(self)
        new_law = changes.get("controller.law", self.controller.law)
        if registry.canonical(new_law) != self.controller.law:
            for key in self.controller.law_params:
                data["controller"].pop(key, None)
        for dotted, value in changes.items():
            section, _, key = dotted.rpartition(".")
            target = data.setdefault(section, {}) if section else data
            target[key] = value
        same = registry.canonical(new_law) == self.controller.law
        with registry.pinned(registry.sources_of([self.law]) if same else None):  # the code it runs
            return from_dict(data, source=self.name)

    def warnings(self) -> list[str]:
        """Legal but unusual choices, as one-line messages (also emitted by ``from_dict``)."""
        out = []
        for who, J in (("robot", self.robot.inertia), ("controller", self.controller.inertia)):
            if self.controller.law == "paper" and J is not None and not (J[0] < J[1] < J[2]):
                out.append(
                    f"{who}.inertia = {list(J)} violates the paper's Assumption 1 (J1 < J2 < J3); "
                    "its stability proof does not cover this robot"
                )
        bound = self.robot.mass_bound
        if self.robot.mass < bound:
            out.append(
                f"robot.mass = {self.robot.mass} kg is below {bound:.4g} kg, the least mass inside "
                f"a ball of radius {self.robot.radius} m that has this inertia (a small-mass study?)"
            )
        w, W0 = self.wheels, self.initial.wheel_speeds
        if w is not None and W0 and max(abs(v) for v in W0) >= w.max_speed:
            out.append(f"initial.wheel_speeds = {list(W0)}: a wheel starts at or beyond its no-load speed "
                       f"wheels.max_speed = {w.max_speed:g} rad/s, where its motor can only brake it")
        if w is not None:
            A = np.array(w.axes)
            free = np.diag(self.robot.inertia) - w.inertia[0] * A.T @ A
            off = float(np.abs(free - np.diag(np.diag(free))).max())
            if off > 1e-9 * float(np.abs(free).max()):
                out.append(f"wheels.axes: the shell's inertia with the rotors free has products of "
                           f"inertia up to {off:.3g} kg m^2 (axes other than the body axes), while a law "
                           "believes only its diagonal (J1, J2, J3): the drive then realizes the law's "
                           "torque on a slightly different body; put the wheels on the body axes, or on a "
                           "symmetric pyramid")
        return out

def from_dict(data: dict[str, Any], *, source: str = "scenario") -> Scenario:
    """Validate a nested dict (as read from TOML) into a ``Scenario``.

    Raises ScenarioError naming ``source`` and the offending key.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a table of sections, got {data!r}")
    try:
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key == "name":
                kwargs["name"] = value
                continue
            if key not in SECTIONS:
                raise unknown_key_error(key, "", ["name", *SECTIONS])
            cls = SECTIONS[key]
            if not isinstance(value, dict):
                raise ScenarioError(f"[{key}] must be a table, got {value!r}")
            if cls is Controller:
                kwargs[key] = _controller(value)
                continue
            names = [f.name for f in dataclasses.fields(cls)]
            for sub in value:
                if sub not in names:
                    elsewhere = [other for other, c in SECTIONS.items() if other != key
                                 and sub in {f.name for f in dataclasses.fields(c)}]
                    if elsewhere:  # a key of another section: say where it lives
                        raise ScenarioError(f"unknown key '{sub}' in [{key}]: it belongs in [{elsewhere[0]}] "
                                            f"({elsewhere[0]}.{sub})")
                    raise unknown_key_error(sub, key, names)
            kwargs[key] = cls(**value)
        scenario = Scenario(**kwargs)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    for message in scenario.warnings():
        warnings.warn(f"{source}: {message}", SpherebotWarning, stacklevel=2)
    return scenario


def _controller(table: dict[str, Any]) -> Controller:
    """The [controller] table: common keys, and the keys of its law as the law's parameters."""
    common = [f.name for f in dataclasses.fields(Controller) if f.name != "params"]
    law = table.get("law", "paper")
    settable: tuple[str, ...] = ()
    if isinstance(law, str):
        settable = registry.resolve(law).settable()
    params = {k: v for k, v in table.items() if k not in common}
    for k in params:
        if k not in settable:
            listed = ", ".join(settable) or "none"
            close = difflib.get_close_matches(k, [*settable, *common], n=1, cutoff=0.5)
            hint = f"did you mean '{close[0]}'? " if close else ""
            raise ScenarioError(f"unknown key '{k}' in [controller]: {hint}law '{law}' has the parameters "
                                f"{listed}; common keys: {', '.join(common)}")
    return Controller(**{k: v for k, v in table.items() if k in common}, params=tuple(params.items()))


def to_dict(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain nested dicts and lists (None values omitted), TOML-ready."""

    def plain(v: Any) -> Any:
        return [plain(x) for x in v] if isinstance(v, tuple) else v

    out: dict[str, Any] = {"name": scenario.name}
    for key in SECTIONS:
        section = getattr(scenario, key)
        if section is None:  # an optional section the scenario does not have
            continue
        out[key] = {
            f.name: plain(getattr(section, f.name))
            for f in dataclasses.fields(section)
            if getattr(section, f.name) is not None and f.name != "params"
        }
    c = out["controller"]  # law, then its parameters, then the common keys
    out["controller"] = {"law": c.pop("law"), **scenario.controller.law_params, **c}
    return out


def to_toml(scenario: Scenario, *, comments: bool = False) -> str:
    """TOML text that ``load`` reads back to an equal scenario.

    With ``comments``, each key carries its unit and meaning, and the optional keys
    left unset appear commented out (a template to edit).
    """

    def fmt(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, float):
            return repr(v)
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    data = to_dict(scenario)
    lines = [f"name = {fmt(data.pop('name'))}"]
    law = scenario.law
    for key, section in data.items():
        lines += ["", f"[{key}]"]
        helps = {f.name: f.metadata["spec"].help for f in dataclasses.fields(SECTIONS[key])
                 if "spec" in f.metadata}
        if key == "controller":
            helps.update({p.name: f"law {law.name}: {p.help}" for p in law.params if p.help})
        for k, v in section.items():
            line = f"{k} = {fmt(v)}"
            lines.append(f"{line:40s} # {helps[k]}" if comments and helps.get(k) else line)
        if comments:
            lines += [f"# {k} ={' ' * max(1, 36 - len(k))}# {h}"
                      for k, h in helps.items() if k not in section]
    return "\n".join(lines) + "\n"
