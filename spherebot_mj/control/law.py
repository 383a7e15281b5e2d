"""A control law as a plug-in: a plain function and what it declares.

The contract (the paper's law and the line-of-sight law follow it too)::

    def my_law(x, y, R, w, p1, p2, ...) -> (t1, t2, t3)

* ``x, y``: the centre (m); ``R``: nine floats, row-major, body-to-world; ``w``: the
  three body angular-velocity components (rad/s);
* each further parameter is a float named in the signature. Its value comes from the
  scenario's ``[controller]`` table, else from the function's default, else, for the
  names in ``BELIEFS``, from what the controller believes (``controller.radius``,
  ``controller.mass``, ``controller.inertia``; by default the robot's own);
* it returns the body-frame torque (N m), before actuator limits.

A law with state (integral action, a filter) declares it with ``spherebot_mj.law_state``,
takes ``state`` right after ``w`` (after ``wheel_momentum``) and returns the torques, then the
state's rate: see :mod:`.state`, which also holds one run's state.

Written in plain arithmetic on its arguments, a law runs unchanged on Python floats
(the single-run callback), on numpy arrays (all robots of a sweep at once) and
compiled by numba into MuJoCo's C ``mjcb_control`` (``compiled``).
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ScenarioError
from .state import NO_MOMENTUM, declaration

# filled from what the controller believes: the robot's radius, mass and inertia, what its
# actuators can give (torque_budget N m, momentum_budget N m s), the floor's normal (its
# horizontal components n1, n2) and gravity (m/s^2): see Scenario.law_values
BELIEFS = ("radius", "mass", "J1", "J2", "J3", "torque_budget", "momentum_budget", "n1", "n2", "gravity")
# [controller] keys common to every law: no law parameter may take one of these names
RESERVED = ("law", "params", "inertia", "rate", "noise_position", "noise_attitude",
            "noise_angular_velocity", "noise_wheel_speed", "noise_seed")
STATE_ARGS = ("x", "y", "R", "w")
# what a law may ask for by name, right after w: the wheels' axial momentum h (3, N m s, body
# frame; zeros for a robot without wheels), to manage the momentum its torque costs them
MOMENTUM = "wheel_momentum"


@dataclass(frozen=True)
class Param:
    """One parameter of a law: its default (None: none), unit and meaning, and bounds."""

    name: str
    default: float | None = None
    help: str = ""
    positive: bool = False
    nonzero: bool = False
    choices: tuple[float, ...] = ()
    within: tuple[float, float] | None = None  # (low, high): low <= value <= high

    def check(self, value: Any, *, law: str) -> float:
        """The value as a float, or a one-line ScenarioError naming the law and the key."""
        key = f"controller.{self.name}"
        about = f" ({self.help})" if self.help else ""
        if isinstance(value, (numbers.Integral, numbers.Real)) and not isinstance(value, (bool, np.bool_)):
            value = float(value)  # numpy's numbers too
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{key} = {value!r}: must be a number{about}")
        v = float(value)
        if not math.isfinite(v):
            raise ScenarioError(f"{key} = {value!r}: must be finite{about}")
        if self.positive and v <= 0:
            raise ScenarioError(f"{key} = {value!r}: must be > 0{about}")
        if self.nonzero and v == 0:
            raise ScenarioError(f"{key} = {value!r}: must not be 0 for law '{law}'{about}")
        if self.choices and v not in self.choices:
            allowed = " or ".join(f"{c:g}" for c in self.choices)
            raise ScenarioError(f"{key} = {value!r}: must be {allowed}{about}")
        if self.within is not None and not self.within[0] <= v <= self.within[1]:
            low, high = self.within
            raise ScenarioError(f"{key} = {value!r}: must be from {low:g} to {high:g}{about}")
        return v


@dataclass(frozen=True, eq=False)
class Law:
    """A control law: the function, its parameters in signature order, and its claims.

    Attributes:
      name: ``"paper"``, ``"los"``, or the user's ``"file.py:function"`` /
        ``"package.module:function"``.
      function: ``f(x, y, R, w, *values) -> (t1, t2, t3)``.
      params: every parameter after ``w``, in order.
      spin: name of the parameter that sets the spin about the vertical the law claims
        (rad/s), or None for the paper's 1 rad/s.
      direction: name of the parameter (+1 / -1) that says where Z_b ends, or None:
        then ``checks.line_of_sight`` says it.
      vectorized: the function takes numpy arrays elementwise (else the batched paths
        call it once per robot).
      lyapunov: the law has the paper's V (``checks.metrics.lyapunov_function``).
      guarantees: the claims its design guarantees (a sweep's ``converged``); the paper's
        proof covers position and spin only.
      fingerprint: SHA-256 (16 hex digits) of a user law's source; ``"builtin"`` otherwise.
      source: a user law's source text (what stored runs keep to be reproduced), or None.
      uses_momentum: the function takes ``wheel_momentum`` (the wheels' axial momentum h,
        body frame, N m s) right after ``w``: ``f(x, y, R, w, wheel_momentum, *values)``.
      state_names: a law with state (:mod:`.state`): the names of its state's components, in
        order; ``()`` for a pure law. Such a law takes ``state`` right after ``w`` (after
        ``wheel_momentum``) and returns the three torques, then d(state)/dt, one a component.
      state0: the state's initial values, one per name.
      bounded_torque: the law shares out its actuators' torque (``torque_budget``), which must
        then be finite (a scenario without a bound is refused: inf - inf would be NaN).

    Pickled by name and code (:mod:`.registry` registers how, imported with the package
    whichever of its modules comes first): a worker process rebuilds the very law that ran
    here, not whatever its file holds there.
    """

    name: str
    function: Callable[..., Any]
    params: tuple[Param, ...]
    summary: str = ""
    builtin: bool = False
    spin: str | None = None
    direction: str | None = None
    vectorized: bool = True
    lyapunov: bool = False
    guarantees: tuple[str, ...] = ("position", "spin")
    fingerprint: str = "builtin"
    source: str | None = None
    uses_momentum: bool = False  # its signature asks for wheel_momentum right after w
    state_names: tuple[str, ...] = ()  # a law with state: its components (see control/state.py)
    state0: tuple[float, ...] = ()
    bounded_torque: bool = False  # its torque_budget must be finite (scenario/consistency.py)

    @property
    def stateful(self) -> bool:
        return bool(self.state_names)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def settable(self) -> tuple[str, ...]:
        """The parameters a ``[controller]`` table sets (beliefs come from their own keys)."""
        return tuple(p.name for p in self.params if p.name not in BELIEFS)

    def resolve(self, given: Mapping[str, Any]) -> tuple[tuple[str, float], ...]:
        """The law's settable parameters, each given or defaulted, validated, in order.

        Raises ScenarioError for a parameter the law does not have (listing those it
        has) or one with no value.
        """
        for key in given:
            if key not in self.settable():
                raise unknown_param_error(key, self)
        out = []
        for p in self.params:
            if p.name in BELIEFS:
                continue
            if p.name in given:
                out.append((p.name, p.check(given[p.name], law=self.name)))
            elif p.default is not None:
                out.append((p.name, p.check(p.default, law=self.name)))
            else:
                raise ScenarioError(
                    f"controller.{p.name} is missing: law '{self.name}' needs a value for it "
                    f"(set it in [controller], or give the function a default)")
        return tuple(out)

    def values(self, settings: Mapping[str, float], given: Mapping[str, float],
               robot: Mapping[str, float]) -> tuple[float, ...]:
        """The numbers passed after ``w``, in signature order: a parameter's setting; for a
        belief, the one ``[controller]`` gives, else the function's default, else the robot's."""
        out = []
        for p in self.params:
            if p.name in settings:
                out.append(settings[p.name])
            elif p.name in given:
                out.append(given[p.name])
            elif p.default is not None:
                out.append(p.default)
            else:
                out.append(robot[p.name])
        return tuple(out)

    def __call__(self, x: Any, y: Any, R: Any, w: Any, values: tuple[Any, ...],
                 h: Any = NO_MOMENTUM) -> Any:
        if self.state_names:
            raise TypeError(f"law '{self.name}' has state ({', '.join(self.state_names)}): it runs "
                            "through control.state.Memory, which holds the state")
        if self.uses_momentum:
            return self.function(x, y, R, w, h, *values)
        return self.function(x, y, R, w, *values)

    def bound(self, h: Any) -> Callable[..., Any]:
        """``f(x, y, R, w, *values)``: the function with the wheels' momentum ``h`` given."""
        if not self.uses_momentum:
            return self.function
        fn = self.function
        return lambda x, y, R, w, *values: fn(x, y, R, w, h, *values)


def unknown_param_error(key: str, law: Law) -> ScenarioError:
    import difflib

    names = law.settable()
    close = difflib.get_close_matches(key, names, n=1, cutoff=0.5)
    listed = ", ".join(names) if names else "none"
    hint = f"did you mean '{close[0]}'? " if close else ""
    return ScenarioError(
        f"controller.{key}: law '{law.name}' has no parameter '{key}'; {hint}its parameters: {listed} "
        "(common keys: law, radius, mass, inertia, rate, noise_*)")


def from_function(name: str, fn: Callable[..., Any], **declared: Any) -> Law:
    """A ``Law`` from a function that follows the contract (a user's law).

    Raises ScenarioError, one line, when the signature does not fit.
    """
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"controller.law = '{name}': cannot read its signature ({exc})") from None
    ps = list(sig.parameters.values())
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    bad = [p.name for p in ps if p.kind not in kinds]
    if bad or len(ps) < 4:
        raise ScenarioError(
            f"controller.law = '{name}': the signature must be (x, y, R, w, p1, p2, ...) with named "
            f"parameters only, got {sig}")
    taken = [p.name for p in ps[4:] if p.name in RESERVED]
    if taken:
        raise ScenarioError(
            f"controller.law = '{name}': parameter {taken[0]} is also a [controller] key of every law "
            f"({', '.join(RESERVED)}): rename it in the function")
    uses_momentum = len(ps) > 4 and ps[4].name == MOMENTUM
    if any(p.name == MOMENTUM for p in ps[5 if uses_momentum else 4:]):
        raise ScenarioError(f"controller.law = '{name}': {MOMENTUM} must come right after w in the "
                            f"signature, (x, y, R, w, {MOMENTUM}, p1, ...), got {sig}")
    first = 5 if uses_momentum else 4
    names, state0 = declaration(name, fn, [p.name for p in ps], first, sig)
    params = []
    for p in ps[first + (1 if names else 0):]:
        default = None if p.default is inspect.Parameter.empty else p.default
        if default is not None and (isinstance(default, bool) or not isinstance(default, (int, float))):
            raise ScenarioError(
                f"controller.law = '{name}': parameter {p.name} has the default {default!r}; "
                "parameters are floats")
        params.append(Param(p.name, None if default is None else float(default)))
    return Law(name=name, function=fn, params=tuple(params), uses_momentum=uses_momentum,
               state_names=names, state0=state0, **declared)
