"""The sections of a scenario: robot, controller, initial state, contact, ground, actuators,
wheels, simulation and checks. Each validates itself on construction (one-line
:class:`~spherebot_mj.errors.ScenarioError`); :mod:`spherebot_mj.scenario` assembles them.
Units are SI: m, kg, s, rad, N m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import ground, heightfield
from ..control import registry
from ..control.law import Law
from ..errors import ScenarioError
from .fields import check_section, field

INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")
SOLVERS = ("newton", "cg", "pgs")
CLAIMS = ("position", "spin", "line_of_sight")
REQUIRED_CHOICES = CLAIMS + ("no_warnings",)
_IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
RADIUS_RANGE = (1e-6, 1e6)  # m: a micrometre to a thousand kilometres (robot.radius)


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
        if not RADIUS_RANGE[0] <= self.radius <= RADIUS_RANGE[1]:
            raise ScenarioError(f"robot.radius = {self.radius!r}: must be between {RADIUS_RANGE[0]:g} "
                                f"and {RADIUS_RANGE[1]:g} m (no robot is smaller or larger; beyond, "
                                "r^2 and m r^2 leave the range the models compute in)")
        _check_inertia(self.inertia, "robot.inertia")

    @property
    def mass_bound(self) -> float:
        """Smallest mass (kg) whose distribution inside the ball gives this inertia.

        J1 + J2 + J3 = 2 * integral |p|^2 dm <= 2 m r^2, so m >= sum(J) / (2 r^2).
        Divided by r twice, not by r^2: r^2 neither underflows to 0 nor overflows.
        """
        return sum(self.inertia) / 2.0 / self.radius / self.radius


@dataclass(frozen=True)
class Controller:
    """The control law, its parameters, what it believes, and how it measures.

    ``law`` names a built-in law (``paper``, ``los``) or a user's
    (``file.py:function``, ``package.module:function``); ``params`` holds that law's
    parameters (given or defaulted, validated for that law), which a TOML
    ``[controller]`` table writes as keys beside ``law``. ``radius``, ``mass`` and
    ``inertia`` are what every law believes (None: the robot's own), ``torque_budget``
    and ``momentum_budget`` what it believes its actuators give (None: what they do give), and
    ``slope_deg`` and ``slope_azimuth_deg`` the floor it believes (None: the ground's; a law
    taking the normal's ``n1``, ``n2`` reads them).
    """

    law: str = field("paper", kind="str",
                     help=f"control law: {', '.join(registry.names())}, file.py:function or "
                          "module:function")
    params: tuple[tuple[str, float], ...] = ()
    radius: float | None = field(
        None, positive=True, optional=True, help="m, radius the controller assumes"
    )
    mass: float | None = field(
        None, positive=True, optional=True, help="kg, mass the controller assumes"
    )
    inertia: tuple[float, float, float] | None = field(
        None, kind="vector", n=3, positive=True, optional=True,
        help="kg m^2, inertia the controller assumes",
    )
    torque_budget: float | None = field(
        None, positive=True, optional=True, infinite=True,
        help="N m, the torque the law believes its actuators give (default: wheels.max_torque, or the "
             "smallest actuators.torque_limit; inf: unlimited)")
    momentum_budget: float | None = field(
        None, positive=True, optional=True, infinite=True,
        help="N m s, the momentum the law believes one wheel holds (default: wheels.inertia[0] x "
             "wheels.max_speed; inf for body torques)")
    slope_deg: float | None = field(
        None, nonnegative=True, optional=True,
        help="deg, the floor's slope the law believes (a law taking n1, n2: los-slope; default: "
             "ground.slope_deg)")
    slope_azimuth_deg: float | None = field(
        None, optional=True,
        help="deg, the downhill direction the law believes (default: ground.slope_azimuth_deg)")
    rate: float | None = field(
        None, positive=True, optional=True,
        help="Hz, controller update rate (zero-order hold); default: continuous",
    )
    noise_position: float = field(0.0, nonnegative=True, help="m, std of measured x and y")
    noise_attitude: float = field(0.0, nonnegative=True, help="rad, std of the measured attitude")
    noise_angular_velocity: float = field(
        0.0, nonnegative=True, help="rad/s, std of the measured body angular velocity"
    )
    noise_wheel_speed: float = field(
        0.0, nonnegative=True, help="rad/s, std of the measured wheel speeds (wheels only)")
    noise_seed: int = field(0, kind="int", nonnegative=True, help="seed of the measurement noise")

    def __post_init__(self) -> None:
        check_section(self, "controller")
        if self.slope_deg is not None and self.slope_deg >= 90.0:
            raise ScenarioError(f"controller.slope_deg = {self.slope_deg:g}: a believed slope is below "
                                "90 deg (from the horizontal), e.g. 5")
        if self.inertia is not None:
            _check_inertia(self.inertia, "controller.inertia")
        given = self.params
        if isinstance(given, dict):
            given = tuple(given.items())
        if not isinstance(given, tuple) or not all(isinstance(p, tuple) and len(p) == 2 for p in given):
            raise ScenarioError(f"controller.params = {self.params!r}: must map parameter names to numbers")
        law = registry.resolve(self.law)  # a relative law file: from the working directory
        object.__setattr__(self, "law", law.name)  # canonical: the absolute path of a law file
        object.__setattr__(self, "_law", law)  # the code this scenario runs (see Scenario.law)
        object.__setattr__(self, "params", law.resolve(dict(given)))

    def __getattr__(self, name: str) -> float:
        """A law parameter by name, e.g. ``controller.kp`` for the paper's law."""
        params = self.__dict__.get("params")
        if params is not None:
            for key, value in params:
                if key == name:
                    return value
        raise AttributeError(f"Controller has no field or law parameter {name!r}")

    @property
    def bound_law(self) -> Law:
        """The ``Law`` resolved when this controller was built: the code it runs (an edited
        law file makes a new scenario, not a changed one)."""
        return self.__dict__["_law"]

    @property
    def law_params(self) -> dict[str, float]:
        """The law's parameters (without the beliefs), name to value, in the law's order."""
        return dict(self.params)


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
    wheel_speeds: tuple[float, ...] | None = field(
        None, kind="list", optional=True,
        help="rad/s, each wheel's speed relative to the shell (wheels only; default 0)")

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


MAX_BUMPS = 10_000  # more would make every step's collision slow
MIN_BUMP = 0.004  # m, the tallest bump at the least (the smallest is a quarter of it: 1 mm)


@dataclass(frozen=True)
class Ground:
    """The floor (:mod:`spherebot_mj.ground`): a plane through the origin, level or a slope of
    ``slope_deg`` falling towards ``slope_azimuth_deg`` (from +x towards +y). Gravity stays
    along -Z_i, so on a slope the surface normal and a controller's vertical part.

    A level floor may carry friction ``patches`` (rectangles flush with the floor, with their
    own sliding friction: a wet or icy patch), ``obstacles`` (boxes standing on it: a
    threshold, a cable guard, a step up onto a platform) and roughness (random bumps, smooth
    spherical caps: :func:`spherebot_mj.ground.bumps`). All are MuJoCo's alone: the idealized
    models roll on the plain floor, so the comparison shows what they cost."""

    slope_deg: float = field(0.0, nonnegative=True, help="deg, the floor's slope from the horizontal "
                                                          "(0: level)")
    slope_azimuth_deg: float = field(0.0, help="deg, the downhill direction, from +x towards +y")
    patches: tuple[tuple[float, float, float, float, float], ...] = field(
        (), kind="vectors", n=5, empty=True,
        help="[x_min, y_min, x_max, y_max, friction] each: rectangles of the floor (m) with their own "
             "sliding friction mu")
    obstacles: tuple[tuple[float, float, float, float, float, float], ...] = field(
        (), kind="vectors", n=6, empty=True,
        help="[x, y, length, width, height, yaw_deg] each: boxes standing on the floor, centred at "
             "(x, y) (m), length along the yaw direction (deg from +x)")
    roughness_amplitude: float = field(0.0, nonnegative=True,
                                       help="m, the tallest bump's height (0: a smooth floor)")
    roughness_wavelength: float = field(1.0, positive=True,
                                        help="m, the bumps' spacing; each bump is half of it across")
    roughness_seed: int = field(0, kind="int", nonnegative=True, help="the bumps' places and heights")
    roughness_extent: float = field(6.0, positive=True,
                                    help="m, half the side of the rough square about the origin")
    heightfield: str | None = field(None, kind="str", optional=True,
                                    help="a .npy (2-D array) or .png (grey levels) of heights, rows along y")
    heightfield_size: tuple[float, float, float] | None = field(
        None, kind="vector", n=3, positive=True, optional=True,
        help="m, [half x, half y, top]: the field spans |x|, |y| within them, its values scaled from 1 mm "
             "below the floor (its lowest) to top above it (its highest)")

    def __post_init__(self) -> None:
        check_section(self, "ground")
        if self.slope_deg >= 90.0:
            raise ScenarioError(f"ground.slope_deg = {self.slope_deg:g}: a slope is below 90 deg (90 is a "
                                "wall): give the angle from the horizontal, e.g. 5")
        for key in ("patches", "obstacles"):
            if getattr(self, key) and self.slope_deg != 0.0:
                raise ScenarioError(f"ground.{key} on a slope (ground.slope_deg = {self.slope_deg:g}) is not "
                                    f"supported yet: give {key} on a level floor (slope_deg = 0)")
        for i, (x0, y0, x1, y1, mu) in enumerate(self.patches):
            if not (x0 < x1 and y0 < y1):
                raise ScenarioError(f"ground.patches[{i}] = {[x0, y0, x1, y1, mu]}: give [x_min, y_min, "
                                    "x_max, y_max, friction] with x_min < x_max and y_min < y_max")
            if not mu > 0:
                raise ScenarioError(f"ground.patches[{i}]: friction = {mu:g} must be > 0 (0.05 is ice)")
            for j, (a0, b0, a1, b1, _) in enumerate(self.patches[:i]):
                if x0 < a1 and a0 < x1 and y0 < b1 and b0 < y1:
                    raise ScenarioError(f"ground.patches[{i}] overlaps ground.patches[{j}]: patches may "
                                        "touch but not overlap (which friction would hold there?)")
        self._check_heightfield()
        quarter = 0.25 * self.roughness_wavelength
        if self.roughness_amplitude > quarter:
            raise ScenarioError(
                f"ground.roughness_amplitude = {self.roughness_amplitude:g} m is taller than a bump is wide "
                f"({quarter:g} m, a quarter of ground.roughness_wavelength): lower it, or lengthen the "
                "wavelength")
        if self.roughness_amplitude and self.roughness_amplitude < MIN_BUMP:
            raise ScenarioError(
                f"ground.roughness_amplitude = {self.roughness_amplitude:g} m: bumps lower than "
                f"{MIN_BUMP:g} m are lost in the contact's softness (the ball rests about 0.4 mm into the "
                "floor, and a bump's sphere metres wide would touch it far from the bump): give 0, or at "
                "least that")
        if self.roughness_amplitude and ground.bump_count(self.roughness_wavelength,
                                                          self.roughness_extent) < 1:
            raise ScenarioError(
                f"ground.roughness_extent = {self.roughness_extent:g} m holds no bump of "
                f"ground.roughness_wavelength = {self.roughness_wavelength:g} m: give an extent of at "
                "least half the wavelength")
        count = ground.bump_count(self.roughness_wavelength, self.roughness_extent) ** 2
        if self.roughness_amplitude and count > MAX_BUMPS:
            raise ScenarioError(f"ground.roughness_extent / roughness_wavelength make {count} bumps (at most "
                                f"{MAX_BUMPS}): shrink the extent or lengthen the wavelength")
        for i, (_, _, length, width, height, _) in enumerate(self.obstacles):
            if min(length, width, height) <= 0:
                raise ScenarioError(f"ground.obstacles[{i}]: length, width and height must be > 0 (m), "
                                    f"got {length:g}, {width:g}, {height:g}")

    @property
    def normal(self) -> tuple[float, float, float]:
        """n_p, the floor's unit normal (world frame)."""
        return ground.normal(self.slope_deg, self.slope_azimuth_deg)

    @property
    def tilted(self) -> tuple[float, float, float] | None:
        """n_p on a slope, None on a level floor (where every formula is the level one, bit
        for bit)."""
        return None if self.slope_deg == 0.0 else self.normal

    def _check_heightfield(self) -> None:
        if self.heightfield is None:
            if self.heightfield_size is not None:
                raise ScenarioError("ground.heightfield_size needs ground.heightfield (a .npy or .png file)")
            return
        if self.heightfield_size is None:
            raise ScenarioError(f"ground.heightfield = {self.heightfield!r} needs ground.heightfield_size = "
                                "[half x, half y, top] (m)")
        if self.slope_deg or self.roughness_amplitude:
            raise ScenarioError("ground.heightfield on a slope or with roughness_amplitude is not supported: "
                                "give one kind of rough ground on a level floor")
        shape = heightfield.shape_of(self.heightfield)  # from its header: nothing loaded yet
        hx, hy, _ = self.heightfield_size
        cell = min(2.0 * hx / (shape[1] - 1), 2.0 * hy / (shape[0] - 1)) if len(shape) == 2 else 0.0
        if len(shape) == 2 and min(shape) >= 2 and cell < heightfield.MIN_CELL:
            raise ScenarioError(
                f"ground.heightfield {self.heightfield!r}: cells of {cell:.3g} m are finer than MuJoCo's "
                f"height field resolves for a rolling ball (at least {heightfield.MIN_CELL:g} m: every "
                "triangle edge costs it speed, scripts/study_ground.py): enlarge heightfield_size or give "
                "fewer samples")
        heightfield.check_size(self.heightfield, shape)  # too many, or not 2-D
        heightfield.read(self.heightfield)  # one-line errors for what only its values show

    @property
    def files(self) -> tuple[str, ...]:
        """The data files this ground reads (its height field's), for the digests of stored runs."""
        return () if self.heightfield is None else (self.heightfield,)

    @property
    def plain(self) -> bool:
        """A floor the idealized models describe: a plane of one friction, nothing on it."""
        return not self.patches and not self.shapes

    @property
    def shapes(self) -> bool:
        """Something stands on the floor (obstacles or bumps): contacts off the plane."""
        return bool(self.obstacles) or self.roughness_amplitude > 0.0 or self.heightfield is not None

    def bumps(self) -> tuple[tuple[float, float, float, float], ...]:
        """The bumps, (x, y, height, sphere radius) each (m): :func:`spherebot_mj.ground.bumps`."""
        if not self.roughness_amplitude:
            return ()
        return ground.bumps(self.roughness_amplitude, self.roughness_wavelength, self.roughness_seed,
                            self.roughness_extent)


ACTUATOR_KINDS = ("body-torque", "wheels")


@dataclass(frozen=True)
class Actuators:
    """Where the torque comes from: ``body-torque`` (three torques on the shell from nowhere,
    the paper's robot; ``torque_limit`` per body axis, N m, None: unlimited, a scalar for all
    three) or ``wheels`` (reaction wheels inside the shell: the ``[wheels]`` table)."""

    kind: str = field("body-torque", kind="str", choices=ACTUATOR_KINDS,
                      help="body-torque (torques on the shell from nowhere) or wheels (reaction wheels)")
    torque_limit: tuple[float, float, float] | None = field(
        None, kind="vector", n=3, positive=True, optional=True,
        help="N m, |tau_i| <= limit_i about body x, y, z (body-torque only)",
    )

    def __post_init__(self) -> None:
        lim = self.torque_limit
        if isinstance(lim, (int, float)) and not isinstance(lim, bool):
            object.__setattr__(self, "torque_limit", (lim, lim, lim))
        check_section(self, "actuators")
        if self.kind == "wheels" and self.torque_limit is not None:
            raise ScenarioError("actuators.torque_limit is the body-torque actuators' limit: with "
                                "kind = \"wheels\" the motors' limits are wheels.max_torque and "
                                "wheels.max_speed")


@dataclass(frozen=True)
class Wheels:
    """Reaction wheels inside the shell (``[actuators] kind = "wheels"``), each a rotor at the
    centre on a hinge about its body-fixed axis, driven by a DC motor pushing against the
    shell. Their mass and inertia are part of ``robot.mass`` and ``robot.inertia`` (the robot
    with the rotors locked). Defaults: the Cubli's wheels (Gajamohan et al., IROS 2012:
    0.57e-3 kg m^2, 0.126 N m, 549 rad/s) scaled to the paper's 4 kg ball of radius 0.4 m."""

    axes: tuple[tuple[float, float, float], ...] = field(
        [list(r) for r in _IDENTITY], kind="vectors", n=3,
        help="the wheels' axes in the body frame: three or more that span (made unit length)")
    mass: float = field(0.2, nonnegative=True, help="kg, each wheel (part of robot.mass)")
    inertia: tuple[float, float] = field(
        [0.005, 0.0025], kind="vector", n=2, positive=True,
        help="kg m^2, each wheel's axial and transverse inertia (part of robot.inertia)")
    max_torque: float = field(0.5, positive=True, infinite=True,
                              help="N m, the motor's stall torque (inf: ideal motors)")
    max_speed: float = field(600.0, positive=True, infinite=True,
                             help="rad/s, no-load speed: the motor's torque falls linearly to 0 there "
                                  "(inf: no back-EMF)")
    friction: float = field(0.0, nonnegative=True, help="N m s, viscous friction of each bearing")
    gyroscopic_compensation: bool = field(
        True, kind="bool", help="the drive adds the wheels' gyroscopic torque w x h and their "
                                "friction to the torque the law asks for (false: u = -A^+ tau)")

    def __post_init__(self) -> None:
        check_section(self, "wheels")
        A = np.array(self.axes, dtype=float)
        norms = np.linalg.norm(A, axis=1)
        if (norms < 1e-9).any():
            i = int(np.argmin(norms))
            raise ScenarioError(f"wheels.axes[{i}] = {list(self.axes[i])}: an axis must be a non-zero "
                                "vector (its direction is the wheel's axis)")
        A = A / norms[:, None]
        object.__setattr__(self, "axes", tuple(tuple(float(v) for v in a) for a in A))
        spread = float(np.linalg.svd(A.T, compute_uv=False)[-1]) if len(A) >= 3 else 0.0
        if spread < 0.05:
            raise ScenarioError(
                f"wheels.axes: {len(A)} axes that do not span all three directions (the smallest "
                f"singular value of [a_1 ... a_k] is {spread:.3g}, below 0.05): the wheels could not "
                "make every body torque; give three or more axes that span, e.g. the body axes")
        axial, transverse = self.inertia
        if axial > 2.0 * transverse * (1 + 1e-12):
            raise ScenarioError(
                f"wheels.inertia = {list(self.inertia)}: the axial inertia exceeds twice the "
                "transverse one, which no rotor has (a thin disc has exactly twice): check the order, "
                "[axial, transverse]")
        if self.max_torque == math.inf and self.max_speed != math.inf:
            raise ScenarioError("wheels.max_speed needs a motor with a stall torque: set "
                                "wheels.max_torque too, or max_speed = inf")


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
        0.0, nonnegative=True,
        help="s, ignored at the start by slip checks (default 0: slip is judged over the whole run, "
             "the start included, where the torque switches on)",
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


def _check_inertia(J: tuple[float, float, float], key: str) -> None:
    a, b, c = sorted(J)
    if a + b < c * (1 - 1e-12):
        raise ScenarioError(
            f"{key} = {list(J)} violates the triangle inequality (each moment must be <= the sum "
            "of the other two for a real body)"
        )
