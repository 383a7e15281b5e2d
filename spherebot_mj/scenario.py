"""The scenario: one typed, validated source of truth for a run.

A :class:`Scenario` feeds the MJCF builder, the idealized models, the controller
and every output. Load one with :func:`load` (a built-in name or a TOML path) or
:func:`from_dict`; construct sections directly from Python and they validate the
same way. Units are SI throughout: m, kg, s, rad, N m.

Errors are :class:`~spherebot_mj.errors.ScenarioError` with one line naming the
key, the value and what is allowed; legal but unusual choices (the paper's
Assumption 1 violated, a mass too small to hold the inertia) give a
:class:`~spherebot_mj.errors.SpherebotWarning`.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ScenarioError, SpherebotWarning
from .validation import check_section, field, unknown_key_error

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")
SOLVERS = ("newton", "cg", "pgs")
CLAIMS = ("position", "spin", "line_of_sight")
REQUIRED_CHOICES = CLAIMS + ("no_warnings",)
_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True)
class Robot:
    """The plant: a ball whose centre of mass is its geometric centre."""

    radius: float = field(0.4, positive=True, help="m, shell radius r")
    mass: float = field(4.0, positive=True, help="kg, total mass m")
    inertia: tuple[float, float, float] = field(
        [0.3, 0.4, 0.5], kind="vector", n=3, positive=True,
        help="kg m^2, principal moments J1, J2, J3 about the centre, body axes",
    )

    def __post_init__(self) -> None:
        check_section(self, "robot")
        _check_inertia(self.inertia, "robot.inertia")

    @property
    def mass_bound(self) -> float:
        """Smallest mass (kg) whose distribution inside the ball gives this inertia.

        J1 + J2 + J3 = 2 * integral |p|^2 dm <= 2 m r^2, so m >= sum(J) / (2 r^2).
        """
        return sum(self.inertia) / (2.0 * self.radius**2)


@dataclass(frozen=True)
class Controller:
    """Gains, and the parameters the controller *believes* (None: the robot's own)."""

    kp: float = field(5.0, positive=True, help="position gain k_p")
    kv: float = field(1.0, positive=True, help="velocity gain k_v")
    radius: float | None = field(
        None, positive=True, optional=True, help="m, radius the controller assumes"
    )
    inertia: tuple[float, float, float] | None = field(
        None, kind="vector", n=3, positive=True, optional=True,
        help="kg m^2, inertia the controller assumes",
    )
    rate: float | None = field(
        None, positive=True, optional=True,
        help="Hz, controller update rate (zero-order hold); default: continuous",
    )
    noise_position: float = field(0.0, nonnegative=True, help="m, std of measured x and y")
    noise_attitude: float = field(0.0, nonnegative=True, help="rad, std of the measured attitude")
    noise_angular_velocity: float = field(
        0.0, nonnegative=True, help="rad/s, std of the measured body angular velocity"
    )
    noise_seed: int = field(0, kind="int", nonnegative=True, help="seed of the measurement noise")

    def __post_init__(self) -> None:
        check_section(self, "controller")
        if self.inertia is not None:
            _check_inertia(self.inertia, "controller.inertia")


@dataclass(frozen=True)
class Initial:
    """Initial state; the ball starts rolling without slip: v(0) = r (R(0) w(0)) x e3."""

    position: tuple[float, float] = field(
        [4.0, 3.0], kind="vector", n=2, help="m, centre (x, y)"
    )
    rotation: tuple[tuple[float, float, float], ...] = field(
        [list(r) for r in _IDENTITY], kind="matrix", n=3, help="R(0), rows, body-to-world"
    )
    angular_velocity: tuple[float, float, float] = field(
        [0.0, 0.0, 0.0], kind="vector", n=3, help="rad/s, body frame"
    )

    def __post_init__(self) -> None:
        check_section(self, "initial")
        R = np.array(self.rotation)
        ortho = float(np.linalg.norm(R.T @ R - np.eye(3)))
        det = float(np.linalg.det(R))
        if ortho > 1e-6 or abs(det - 1.0) > 1e-6:
            raise ScenarioError(
                f"initial.rotation is not a rotation matrix (||R^T R - I|| = {ortho:.3g}, "
                f"det R = {det:.6g}; both must be within 1e-6 of 0 and 1): give R(0) in SO(3)"
            )


@dataclass(frozen=True)
class Contact:
    """Contact between shell and floor (both geoms get these values)."""

    friction: float = field(1.0, positive=True, help="sliding friction coefficient mu")
    torsional_friction: float = field(
        0.0, nonnegative=True, help="m, torsional friction (needs condim >= 4)"
    )
    rolling_friction: float = field(
        0.0, nonnegative=True, help="m, rolling friction (needs condim 6)"
    )
    condim: int = field(3, kind="int", choices=(1, 3, 4, 6), help="contact dimensionality")
    cone: str = field("elliptic", kind="str", choices=("elliptic", "pyramidal"), help="friction cone")
    impratio: float = field(
        100.0, positive=True, help="ratio of frictional to normal impedance; creep ~ 1/impratio"
    )
    solref: tuple[float, float] = field(
        [0.02, 1.0], kind="vector", n=2, positive=True, help="s and 1: timeconst, dampratio"
    )
    solimp: tuple[float, float, float, float, float] = field(
        [0.9, 0.95, 0.001, 0.5, 2.0], kind="vector", n=5, positive=True,
        help="dmin, dmax, width (m), midpoint, power",
    )

    def __post_init__(self) -> None:
        check_section(self, "contact")
        if self.torsional_friction > 0 and self.condim < 4:
            raise ScenarioError(
                f"contact.torsional_friction = {self.torsional_friction} has no effect with "
                f"condim = {self.condim}: set contact.condim = 4 (or 6)"
            )
        if self.rolling_friction > 0 and self.condim < 6:
            raise ScenarioError(
                f"contact.rolling_friction = {self.rolling_friction} has no effect with "
                f"condim = {self.condim}: set contact.condim = 6"
            )
        dmin, dmax = self.solimp[0], self.solimp[1]
        if not (0 < dmin <= dmax < 1):
            raise ScenarioError(
                f"contact.solimp = {list(self.solimp)}: need 0 < dmin <= dmax < 1"
            )


@dataclass(frozen=True)
class Actuators:
    """Torque limits per body axis (N m); None: unlimited. A scalar applies to all three."""

    torque_limit: tuple[float, float, float] | None = field(
        None, kind="vector", n=3, positive=True, optional=True,
        help="N m, |tau_i| <= limit_i about body x, y, z",
    )

    def __post_init__(self) -> None:
        lim = self.torque_limit
        if isinstance(lim, (int, float)) and not isinstance(lim, bool):
            object.__setattr__(self, "torque_limit", (lim, lim, lim))
        check_section(self, "actuators")


@dataclass(frozen=True)
class Simulation:
    """Time integration and output sampling."""

    duration: float = field(40.0, positive=True, help="s, simulated time")
    timestep: float = field(0.001, positive=True, help="s, physics step")
    integrator: str = field("rk4", kind="str", choices=INTEGRATORS, help="MuJoCo integrator")
    sample_rate: float = field(100.0, positive=True, help="Hz, output grid")
    gravity: float = field(9.81, positive=True, help="m/s^2")
    solver: str = field("newton", kind="str", choices=SOLVERS, help="MuJoCo constraint solver")
    iterations: int = field(100, kind="int", positive=True, help="constraint solver iterations")
    tolerance: float = field(1e-8, nonnegative=True, help="constraint solver tolerance")
    noslip_iterations: int = field(
        0, kind="int", nonnegative=True, help="MuJoCo's no-slip post-pass (0: off)"
    )

    def __post_init__(self) -> None:
        check_section(self, "simulation")
        if self.timestep > self.duration:
            raise ScenarioError(
                f"simulation.timestep = {self.timestep} exceeds simulation.duration = "
                f"{self.duration}: use a smaller timestep"
            )
        if 1.0 / self.sample_rate < self.timestep * (1 - 1e-9):
            raise ScenarioError(
                f"simulation.sample_rate = {self.sample_rate} Hz is faster than the physics "
                f"step ({1 / self.timestep:g} Hz): lower sample_rate or the timestep"
            )
        ratio = 1.0 / (self.sample_rate * self.timestep)
        if abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ScenarioError(
                f"simulation.sample_rate = {self.sample_rate} Hz does not divide the physics rate "
                f"{1 / self.timestep:g} Hz: the sample period must be a whole number of timesteps"
            )

    @property
    def steps_per_sample(self) -> int:
        return int(round(1.0 / (self.sample_rate * self.timestep)))


@dataclass(frozen=True)
class Checks:
    """Tolerances of the paper's claims and which checks decide the exit status."""

    position_tolerance: float = field(0.01, positive=True, help="m, on |(x, y)|")
    spin_tolerance: float = field(0.01, positive=True, help="rad/s, on |R w - e3|")
    los_tolerance_deg: float = field(1.0, positive=True, help="deg, on the tilt of Z_b")
    tail_fraction: float = field(0.1, positive=True, help="fraction of the run at its end")
    slip_tolerance: float = field(
        0.001, positive=True, help="m/s, contact slip speed counted as no-slip"
    )
    settle_time: float = field(
        0.1, nonnegative=True,
        help="s, ignored at the start by slip checks (contact take-up: ~5 solref time constants)",
    )
    line_of_sight: str = field(
        "up", kind="str", choices=("up", "down"),
        help="where the paper says Z_b ends: along Z_i (up) or against it (down)",
    )
    required: tuple[str, ...] = ("position", "spin", "no_warnings")

    def __post_init__(self) -> None:
        check_section(self, "checks")
        if self.tail_fraction > 1:
            raise ScenarioError(f"checks.tail_fraction = {self.tail_fraction}: must be <= 1")
        req = self.required
        if isinstance(req, str) or not isinstance(req, (list, tuple)):
            raise ScenarioError(f"checks.required = {req!r}: must be a list of check names")
        for name in req:
            if name not in REQUIRED_CHOICES:
                raise ScenarioError(
                    f"checks.required has {name!r}: valid names are {', '.join(REQUIRED_CHOICES)}"
                )
        object.__setattr__(self, "required", tuple(req))


SECTIONS: dict[str, type] = {
    "robot": Robot,
    "controller": Controller,
    "initial": Initial,
    "contact": Contact,
    "actuators": Actuators,
    "simulation": Simulation,
    "checks": Checks,
}


@dataclass(frozen=True)
class Scenario:
    """A complete run description. Build from sections, :func:`from_dict` or :func:`load`."""

    name: str = "scenario"
    robot: Robot = dataclasses.field(default_factory=Robot)
    controller: Controller = dataclasses.field(default_factory=Controller)
    initial: Initial = dataclasses.field(default_factory=Initial)
    contact: Contact = dataclasses.field(default_factory=Contact)
    actuators: Actuators = dataclasses.field(default_factory=Actuators)
    simulation: Simulation = dataclasses.field(default_factory=Simulation)
    checks: Checks = dataclasses.field(default_factory=Checks)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ScenarioError(f"name = {self.name!r}: must be a non-empty string")
        for key, cls in SECTIONS.items():
            if not isinstance(getattr(self, key), cls):
                raise ScenarioError(f"[{key}] must be a {cls.__name__}, got {getattr(self, key)!r}")
        rate, dt = self.controller.rate, self.simulation.timestep
        if rate is not None:
            hold = 1.0 / (rate * dt)
            if hold < 1 - 1e-9 or abs(hold - round(hold)) > 1e-6 * hold:
                raise ScenarioError(
                    f"controller.rate = {rate:g} Hz must divide the physics rate {1 / dt:g} Hz "
                    "(a whole number of timesteps per controller update)"
                )

    # Derived quantities used by every consumer: computed here, never copied.
    @property
    def controller_radius(self) -> float:
        return self.controller.radius if self.controller.radius is not None else self.robot.radius

    @property
    def controller_inertia(self) -> tuple[float, float, float]:
        c = self.controller.inertia
        return c if c is not None else self.robot.inertia

    @property
    def n_samples(self) -> int:
        """Number of output samples, t = 0 .. duration inclusive."""
        return int(math.floor(self.simulation.duration * self.simulation.sample_rate + 1e-9)) + 1

    @property
    def sample_times(self) -> np.ndarray:
        """The uniform output grid (s), shape (n_samples,)."""
        return np.arange(self.n_samples) / self.simulation.sample_rate

    def replace(self, **changes: Any) -> Scenario:
        """A copy with dotted keys changed, e.g. ``replace(**{"robot.mass": 1.0})``."""
        data = to_dict(self)
        for dotted, value in changes.items():
            section, _, key = dotted.rpartition(".")
            target = data.setdefault(section, {}) if section else data
            target[key] = value
        return from_dict(data, source=self.name)

    def warnings(self) -> list[str]:
        """Legal but unusual choices, as one-line messages (also emitted by :func:`from_dict`)."""
        out = []
        for who, J in (("robot", self.robot.inertia), ("controller", self.controller.inertia)):
            if J is not None and not (J[0] < J[1] < J[2]):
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
        return out


def _check_inertia(J: tuple[float, float, float], key: str) -> None:
    a, b, c = sorted(J)
    if a + b < c * (1 - 1e-12):
        raise ScenarioError(
            f"{key} = {list(J)} violates the triangle inequality (each moment must be <= the sum "
            "of the other two for a real body)"
        )


def from_dict(data: dict[str, Any], *, source: str = "scenario") -> Scenario:
    """Validate a nested dict (as read from TOML) into a :class:`Scenario`.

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
            names = [f.name for f in dataclasses.fields(cls)]
            for sub in value:
                if sub not in names:
                    raise unknown_key_error(sub, key, names)
            kwargs[key] = cls(**value)
        scenario = Scenario(**kwargs)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    for message in scenario.warnings():
        warnings.warn(f"{source}: {message}", SpherebotWarning, stacklevel=2)
    return scenario


def to_dict(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain nested dicts and lists (None values omitted), TOML-ready."""

    def plain(v: Any) -> Any:
        return [plain(x) for x in v] if isinstance(v, tuple) else v

    out: dict[str, Any] = {"name": scenario.name}
    for key in SECTIONS:
        section = getattr(scenario, key)
        out[key] = {
            f.name: plain(getattr(section, f.name))
            for f in dataclasses.fields(section)
            if getattr(section, f.name) is not None
        }
    return out


def to_toml(scenario: Scenario) -> str:
    """TOML text that :func:`load` reads back to an equal scenario."""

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
    for key, section in data.items():
        lines += ["", f"[{key}]"] + [f"{k} = {fmt(v)}" for k, v in section.items()]
    return "\n".join(lines) + "\n"


def _paper(name: str, rotation: list[list[float]], los: str) -> dict[str, Any]:
    return {
        "name": name,
        "robot": {"radius": 0.4, "mass": 4.0, "inertia": [0.3, 0.4, 0.5]},
        "controller": {"kp": 5.0, "kv": 1.0},
        "initial": {"position": [4.0, 3.0], "rotation": rotation, "angular_velocity": [0, 0, 0]},
        "simulation": {"duration": 40.0},
        "checks": {"line_of_sight": los},
    }


_S = math.sqrt(0.5)  # cos 45 deg, correctly rounded (1 / sqrt(2) is one ulp low)
BUILTIN: dict[str, dict[str, Any]] = {
    # The paper's Section V: R(0) a rotation by 45 degrees about x ...
    "paper-a": _paper("paper-a", [[1, 0, 0], [0, _S, -_S], [0, _S, _S]], "up"),
    # ... and R(0) = diag(1, -1, -1), upside down, for which the paper states that the
    # run ends with w = -e3, r3 = -e3: the line of sight pointing down.
    "paper-b": _paper("paper-b", [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "down"),
}


def builtin(name: str) -> Scenario:
    """A built-in scenario by name (see :data:`BUILTIN`)."""
    if name not in BUILTIN:
        raise ScenarioError(
            f"no built-in scenario '{name}': built-ins are {', '.join(BUILTIN)} (or give a .toml path)"
        )
    return from_dict(BUILTIN[name], source=name)


def load(spec: str | Path) -> Scenario:
    """A built-in scenario name or the path of a TOML scenario file."""
    spec = str(spec)
    if spec in BUILTIN:
        return builtin(spec)
    path = Path(spec)
    if not path.exists():
        if path.suffix.lower() != ".toml":
            raise ScenarioError(
                f"no built-in scenario '{spec}' and no such file: built-ins are "
                f"{', '.join(BUILTIN)}, or give the path of a .toml file"
            )
        raise ScenarioError(f"scenario file '{spec}' does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{spec}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{spec}: cannot read the file ({exc})") from None
    data.setdefault("name", path.stem)
    return from_dict(data, source=spec)
