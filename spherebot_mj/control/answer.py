"""What a law answered: three finite torques, or a failure said in one line, the same words on
every path (the idealized models, MuJoCo's Python and compiled callbacks, the batched
engines); and the probe of a user's law at the scenario's start, before any run (it must
answer, and be a pure function of its arguments)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from .law import Law
from .state import Memory


def three_torques(out: Any) -> tuple[float, float, float] | None:
    """``out`` as three finite torques, or None when a law returned anything else (NaN, inf,
    the wrong count, not numbers): the one check of a law's output on the scalar paths."""
    try:
        t1, t2, t3 = out
        if math.isfinite(t1) and math.isfinite(t2) and math.isfinite(t3):
            return t1, t2, t3
    except (TypeError, ValueError):
        pass
    return None


def failure_message(name: str, t: float, x: float, y: float, w: Any, *, exc: BaseException | None = None,
                    out: Any = None, note: str = "") -> str:
    """One line for a law that failed at time ``t`` (s) on the state (x, y, w): it raised
    ``exc``, or returned ``out`` (not three finite torques). The same words on every path
    (the idealized models, MuJoCo's Python and compiled callbacks, the batched engines)."""
    try:
        where = f"x = {x:.4g}, y = {y:.4g}, w = [{', '.join(f'{c:.4g}' for c in w)}]"
    except (TypeError, ValueError):
        where = f"x = {x!r}, y = {y!r}, w = {w!r}"
    if exc is not None:
        what = f"raised {type(exc).__name__}: {_short(str(exc))}"
    elif note:
        what = note
    elif hasattr(out, "expected"):  # a law with state's answer (control.state.Refused)
        what = f"returned {_short(repr(out))}, not {out.expected},"
    else:
        shown = tuple(float(v) for v in out) if isinstance(out, tuple) and all(
            isinstance(v, (int, float)) for v in out) else out
        what = f"returned {_short(repr(shown))}, not three finite torques,"
    return f"law '{name}' {what} at t = {t:.4f} s ({where})"


def _short(text: str, limit: int = 200) -> str:
    """``text`` on one line, at most ``limit`` characters (an exception's text, a numpy repr)."""
    one = " ".join(text.split())
    return one if len(one) <= limit else one[: limit - 4] + " ..."


def answered(name: str, fn: Callable[..., Any], t: float, x: float, y: float, R: Any, w: Any,
             *extra: Any, strict: bool = True) -> tuple[float, float, float] | None:
    """``fn(x, y, R, w, *extra)`` (the law at time t) as three finite torques; a failure (it
    raises, or answers otherwise) is a ``LawError`` in the words of :func:`failure_message`,
    or, with ``strict`` False, None. Every path but the compiled callback calls laws
    through this."""
    from ..errors import LawError

    try:
        out = fn(x, y, R, w, *extra)
    except Exception as exc:  # noqa: BLE001 - the law's failure, said as every path says it
        if strict:
            raise LawError(failure_message(name, t, x, y, w, exc=exc)) from exc
        return None
    tau = three_torques(out)
    if tau is None and strict:
        raise LawError(failure_message(name, t, x, y, w, out=out))
    return tau


def check_start(law: Law, scenario: Any) -> None:
    """Call a user's law twice on the scenario's initial state, before a run starts: it must
    answer with three finite torques, the same both times (a law with state: on its initial
    state, torques and rates the same both times). A law is a pure function of its
    arguments (every model calls it at states of its own choosing: the ODE solver's trial
    stages, RK4's four stages a step, the compiled callback on the batch's threads), so a
    law that keeps state is refused here, in one line, rather than run on every path
    differently. Built-in laws are pure by construction and not probed."""
    from ..errors import LawError

    if law.builtin:
        return
    i = scenario.initial
    R = tuple(float(v) for row in i.rotation for v in row)
    w = tuple(float(v) for v in i.angular_velocity)
    x, y = (float(v) for v in i.position)
    values = scenario.law_values
    import numpy as np

    if law.stateful:  # the same state twice: the same torques and the same rates
        memory, h = Memory(law), scenario.initial_momentum
        fn = lambda x, y, R, w, *v: memory(x, y, R, w, v, h)  # noqa: E731
    else:
        fn = law.bound(scenario.initial_momentum)
    with np.errstate(all="ignore"):
        first = answered(law.name, fn, 0.0, x, y, R, w, *values)
        if law.stateful:
            first = (*first, *memory.rate) if first is not None else None
        second = answered(law.name, fn, 0.0, x, y, R, w, *values)
        if law.stateful:
            second = (*second, *memory.rate) if second is not None else None
    assert first is not None and second is not None  # strict: a failure raised
    same = all(a == b or (a != a and b != b) for a, b in zip(first, second))
    if not same:
        raise LawError(f"law '{law.name}' is not a pure function of its arguments: called twice on the "
                       f"initial state it returned {first!r}, then {second!r}; a law must compute its "
                       "torque from (x, y, R, w) and its parameters alone, since every model calls it at "
                       "states of its own choosing (see docs/laws.md)")


__all__ = ["answered", "check_start", "failure_message", "three_torques"]
