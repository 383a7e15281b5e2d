"""The scenario: one typed, validated source of truth for a run.

A ``Scenario`` feeds the MJCF builder, the idealized models, the controller
and every output. Load one with ``load`` (a built-in name or a TOML path)
or ``from_dict``; construct sections directly from Python and they validate the
same way. Units are SI throughout: m, kg, s, rad, N m.

Errors are ``ScenarioError`` with one line naming the
key, the value and what is allowed; legal but unusual choices (the paper's
Assumption 1 violated, a mass too small to hold the inertia) give a
``SpherebotWarning``.

This module assembles the sections into the :class:`Scenario` and reads one from a dict;
the rest lives beside it: the names (:mod:`.names`), the cross-section checks and warnings
(:mod:`.consistency`), the derived quantities (:mod:`.derived`) and the document form
(:mod:`.io`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import registry
from ..control.law import Law
from ..errors import ScenarioError, SpherebotWarning
from . import consistency, derived
from .io import OPTIONAL_SECTIONS, SECTIONS, read_sections, to_dict, to_toml
from .names import check_name, slug
from .sections import (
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

# the names this module has always offered (their homes are the modules above)
__all__ = ["SECTIONS", "Scenario", "check_name", "from_dict", "slug", "to_dict", "to_toml"]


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
        consistency.check(self)

    # Derived quantities used by every consumer: computed once (in .derived), never copied.
    @functools.cached_property
    def bumps(self) -> tuple[tuple[float, float, float, float], ...]:
        """The floor's bumps (x, y, height, sphere radius; m) that MuJoCo's model holds: the
        ground's (:meth:`Ground.bumps`) less any a ball resting at the start or at the target
        (the origin) would touch (:func:`spherebot_mj.ground.bump_reach`): it starts at rest on
        the plain floor, and the target can be reached at rest."""
        return derived.bumps(self)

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
        return derived.plant_inertia(self)

    @property
    def initial_momentum(self) -> tuple[float, float, float]:
        """The wheels' axial momentum h (N m s, body frame) at the start: sum_i I_a (a_i . w(0) +
        W_i(0)) a_i; zeros without wheels."""
        return derived.initial_momentum(self)

    @property
    def actuator_budget(self) -> dict[str, float]:
        """What the actuators can give, as a law believes it: ``torque_budget`` (N m, the
        wheels' stall torque, or the smallest body-torque limit; inf without a limit) and
        ``momentum_budget`` (N m s, what one wheel holds at its no-load speed; inf for body
        torques)."""
        return derived.actuator_budget(self)

    @property
    def law_values(self) -> tuple[float, ...]:
        """The numbers the law takes after ``w``, in its order: its parameters and beliefs
        (by default the robot's own, and with wheels the shell's inertia a torque acts on)."""
        return derived.law_values(self)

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
        return consistency.warnings(self)


def from_dict(data: dict[str, Any], *, source: str = "scenario") -> Scenario:
    """Validate a nested dict (as read from TOML) into a ``Scenario``.

    Raises ScenarioError naming ``source`` and the offending key.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario must be a table of sections, got {data!r}")
    try:
        scenario = Scenario(**read_sections(data))
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    for message in scenario.warnings():
        warnings.warn(f"{source}: {message}", SpherebotWarning, stacklevel=2)
    return scenario
