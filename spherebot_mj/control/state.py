"""Laws with state: the declaration, and one run's state of such a law.

A law with state (integral action, a filter, an observer) declares its state's components and
takes their current values as ``state``, right after ``w`` (after ``wheel_momentum`` when it
asks for that), and returns the three torques, then the state's rate, one per component::

    @spherebot_mj.law_state(("ix", "iy"))            # initial zeros; or initial=(...)
    def my_law(x, y, R, w, state, ki=0.1):
        ix, iy = state
        return t1, t2, t3, x, y                       # torques (N m), then d(ix)/dt, d(iy)/dt

The law itself stays a pure function of its arguments, the state included (``check_start``
probes it as it probes any law). Who integrates the state is the model's business:

* the idealized models (``sim.ideal``): the state joins the ODE's, and DOP853 integrates it;
* MuJoCo (single runs and the batched engine): the law runs as a held, digital controller. At
  every update k (every ``controller.rate`` period, or every physics step without a rate) the
  torque is the law at the measured state and z_k, and z_{k+1} = z_k + dt dz_k (forward
  Euler, dt the update period). :class:`Memory` with ``dt`` does exactly that, once a call.
  The compiled callback does not run such a law (a held controller runs in Python).

The state lives per run (a fresh :class:`Memory` per run, from the declared initial values),
and in the batched engine each component is an array (N,): robots never share it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ScenarioError

if TYPE_CHECKING:  # law and answer import this module: no import back at run time
    from .law import Law

DECLARED = "__spherebot_law_state__"  # (names, initial) on a declared function (law.from_function)
NO_MOMENTUM = (0.0, 0.0, 0.0)  # a robot without wheels' momentum (law.py re-exports it)
_STATE = "state"  # the parameter, right after w (after wheel_momentum), that receives the state


def law_state(names: Sequence[str], *, initial: Sequence[float] | None = None
              ) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Declare the state of a law (a decorator): the names of its components, in order, and
    their initial values (default zeros). Records them on the function; the function is
    otherwise unchanged (callable as before, with ``state`` as an argument)."""
    if isinstance(names, str) or not all(isinstance(n, str) and n.isidentifier() for n in names) or not names:
        raise ScenarioError(f"law_state({names!r}): give a tuple of component names, e.g. (\"ix\", \"iy\")")
    if len(set(names)) != len(names):
        raise ScenarioError(f"law_state({names!r}): the component names repeat")
    z0 = (0.0,) * len(names) if initial is None else tuple(initial)
    if len(z0) != len(names) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in z0):
        raise ScenarioError(f"law_state({tuple(names)!r}, initial={initial!r}): give one finite number "
                            "per component")

    def declare(fn: Callable[..., Any]) -> Callable[..., Any]:
        setattr(fn, DECLARED, (tuple(names), tuple(float(v) for v in z0)))
        return fn

    return declare


def declaration(name: str, fn: Any, params: list[str], first: int,
                sig: Any) -> tuple[tuple[str, ...], tuple[float, ...]]:
    """The state a law declares (``@spherebot_mj.law_state``) and takes as ``state`` right after
    w (after wheel_momentum): (names, initial values), or ((), ()) for a pure law. A one-line
    ScenarioError when the declaration and the signature disagree."""
    declared = getattr(fn, DECLARED, None)
    where = "(x, y, R, w, wheel_momentum, state, p1, ...)" if first == 5 else "(x, y, R, w, state, p1, ...)"
    takes = len(params) > first and params[first] == _STATE
    if _STATE in params[first + (1 if takes else 0):] or (_STATE in params[:first]):
        raise ScenarioError(f"controller.law = '{name}': {_STATE} must come right after "
                            f"{'wheel_momentum' if first == 5 else 'w'} in the signature, {where}, got {sig}")
    if takes and declared is None:
        raise ScenarioError(f"controller.law = '{name}': it takes '{_STATE}' but declares none: decorate it "
                            "with @spherebot_mj.law_state((\"name\", ...)) naming the state's components "
                            "(see docs/laws.md)")
    if declared is not None and not takes:
        raise ScenarioError(f"controller.law = '{name}': it declares a state ({', '.join(declared[0])}) but "
                            f"takes no '{_STATE}' parameter: its signature must be {where}, got {sig}")
    if declared is None:
        return (), ()
    return tuple(declared[0]), tuple(float(v) for v in declared[1])


class Refused:
    """What a law with state answered when it is not three finite torques and n finite rates
    (or its state is no longer finite): the scalar paths' checks reject it (not three numbers),
    and ``failure_message`` says it in the usual words."""

    def __init__(self, out: Any, law: Law, z: Any = None):
        self.out, self.z = out, z
        n = len(law.state_names)
        self.expected = f"three finite torques and {n} finite rate{'s' if n > 1 else ''} of its state " \
                        f"({', '.join(law.state_names)})"
        if z is not None and not _finite_or_none(z):
            self.expected += f" (its state is {tuple(float(v) for v in z)!r})"

    def __repr__(self) -> str:
        out = self.out
        if isinstance(out, tuple) and all(isinstance(v, (int, float)) for v in out):
            return repr(tuple(float(v) for v in out))
        return repr(out)


def _finite(values: Any) -> bool:
    return all(math.isfinite(v) for v in values)


class Memory:
    """One run's state of a law with state, and the law called on it.

    ``memory(x, y, R, w, values, h)`` calls the law with the state ``z`` and returns its three
    torques (or a :class:`Refused`); the rate it gave is ``memory.rate``. With ``dt`` (s), each
    call then advances the state one forward-Euler update, z <- z + dt * rate (the held
    controllers); without, the caller sets ``z`` (the ODE's). ``used`` is the state the last
    call used (what a run records). Floats, or arrays (N,) per component for N robots.
    """

    def __init__(self, law: Law, *, dt: float | None = None, n: int | None = None):
        self.law, self.dt = law, dt
        self.z: tuple[Any, ...] = (law.state0 if n is None
                                   else tuple(np.full(n, v) for v in law.state0))
        self.used = self.z
        self.rate: tuple[Any, ...] = tuple(0.0 for _ in law.state_names)

    def answer(self, x: Any, y: Any, R: Any, w: Any, values: tuple[Any, ...], h: Any = NO_MOMENTUM,
               z: Any = None) -> Any:
        """The law's whole answer at state ``z`` (default: the memory's), unchecked."""
        z = self.z if z is None else z
        fn = self.law.function
        if self.law.uses_momentum:
            return fn(x, y, R, w, h, tuple(z), *values)
        return fn(x, y, R, w, tuple(z), *values)

    def __call__(self, x: Any, y: Any, R: Any, w: Any, values: tuple[Any, ...], h: Any = NO_MOMENTUM) -> Any:
        out = self.answer(x, y, R, w, values, h)
        n = len(self.law.state_names)
        try:
            *tau, = out[:3]
            rate = tuple(out[3:])
            ok = len(out) == 3 + n and _finite([*tau, *rate]) and _finite(self.z)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            return Refused(out, self.law, self.z)
        self.rate, self.used = rate, self.z
        if self.dt is not None:
            self.z = tuple(a + self.dt * b for a, b in zip(self.z, rate))
        return tuple(tau)


def _finite_or_none(z: Any) -> bool:
    try:
        return _finite(z)
    except TypeError:
        return True


class BatchMemory:
    """The held state of N robots of one batch (arrays (N,) per component), advanced once an
    update: :meth:`torques` gives the three torque arrays and, for each robot whose answer is
    refused, its :class:`Refused` (its torques NaN); robots never share a component's entry."""

    def __init__(self, law: Law, n: int, dt: float):
        self.law, self.n, self.dt = law, n, dt
        self.z = tuple(np.full(n, v) for v in law.state0)
        self.used = self.z
        self.refused: dict[int, Refused] = {}
        self.pending = np.full((len(law.state_names), n), np.nan)

    def torques(self, x: Any, y: Any, R: Any, w: Any, values: tuple[Any, ...], h: Any,
                active: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """An update: the law on every robot (at once where it takes arrays, else robot by robot,
        with the same numbers), then z <- z + dt * rate. A law that raises for a robot raises."""
        k = 3 + len(self.law.state_names)
        self.refused = {}
        if self.law.vectorized:
            got = Memory(self.law).answer(x, y, R, w, values, h, self.z)
            if isinstance(got, tuple) and len(got) == k:
                out = np.stack([np.broadcast_to(np.asarray(c, dtype=float), (self.n,)) for c in got])
                bad = ~np.isfinite(out).all(axis=0) | ~np.isfinite(np.array(self.z)).all(axis=0)
                for j in np.flatnonzero(bad & active):
                    self.refused[int(j)] = Refused(tuple(out[:, j].tolist()), self.law,
                                                   tuple(float(c[j]) for c in self.z))
                out[:3, list(self.refused)] = np.nan
                self.commit(out[3:], active)
                return out[0], out[1], out[2]
        # robot by robot: a user's law on floats, as the single run calls it
        tau = np.full((3, self.n), np.nan)
        self.begin()
        for j in np.flatnonzero(active):
            col = lambda v, j=j: float(np.atleast_1d(v)[j] if np.ndim(v) else v)  # noqa: E731
            got = self.one(int(j), col(x), col(y), tuple(col(r) for r in R), tuple(col(c) for c in w),
                           tuple(col(v) for v in values), tuple(col(c) for c in h))
            if isinstance(got, Refused):
                self.refused[int(j)] = got
            else:
                tau[:, j] = got
        self.commit(active=active)
        return tau[0], tau[1], tau[2]

    def one(self, j: int, x: float, y: float, R: Any, w: Any, values: tuple[float, ...], h: Any) -> Any:
        """Robot ``j``'s torques at its own state (or a :class:`Refused`), on floats; its rate is
        kept for :meth:`commit` (the engine's robot-by-robot path, after a law raised)."""
        mem = Memory(self.law)
        mem.z = tuple(float(c[j]) for c in self.z)
        got = mem(x, y, R, w, values, h)
        if not isinstance(got, Refused):
            self.pending[:, j] = mem.rate
        return got

    def begin(self) -> None:
        """Before robot-by-robot calls of :meth:`one`: no rates yet (NaN)."""
        self.pending = np.full((len(self.law.state_names), self.n), np.nan)

    def commit(self, rate: Any = None, active: Any = None) -> None:
        """z <- z + dt * rate for the ``active`` robots (default: the rates :meth:`one` kept)."""
        rate = self.pending if rate is None else rate
        ok = np.ones(self.n, bool) if active is None else active
        self.used = self.z
        self.z = tuple(np.where(ok, a + self.dt * b, a) for a, b in zip(self.z, rate))
