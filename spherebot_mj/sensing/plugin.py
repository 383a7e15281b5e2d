"""Which estimator a run's law reads: the built-in one, or a user's (``[sensing] estimator =
"path/to/file.py:function"`` or ``"package.module:function"``).

A user's estimator follows the contract of docs/sensing.md: one function
``update(state, params, t, gyro, accel, fix, nstate=N)`` updating its float64 ``state``
(N words, the default of ``nstate`` its declaration, at least 9) in place, plain arithmetic
so that numba compiles it into the control callback, whose first 9 words are its belief,
(x, y, qw, qx, qy, qz, w1, w2, w3), what the law reads. At the start they hold the robot's
true start (at rest), the rest of the state zeros. It is loaded, fingerprinted (the SHA-256 of
its file) and its relative path resolved as a user's law is (:mod:`spherebot_mj.control.registry`);
its gyro bias is not known to the package, and is recorded as NaN.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any

from ..errors import ScenarioError
from . import builtin

BUILTIN = "builtin"
NBELIEF = 9
ARGS = ("state", "params", "t", "gyro", "accel", "fix")


@dataclass(frozen=True)
class Code:
    """An estimator's functions: ``update`` and ``belief`` (see the module docstring)."""

    name: str
    update: Any
    belief: Any
    nstate: int | None  # None: the built-in's (sized by its history of late fixes)
    fingerprint: str


def first_nine(state):  # type: ignore[no-untyped-def]
    """A user's estimator's belief: the first 9 words of its state."""
    return (state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7], state[8])


BUILTIN_CODE = Code(BUILTIN, builtin.update, builtin.belief, None, "builtin")


def resolve(spec: str | None) -> Code:
    """The estimator named ``spec`` (None or "builtin": the built-in one); a one-line
    ScenarioError when it cannot be had or does not follow the contract."""
    if spec is None or spec == BUILTIN:
        return BUILTIN_CODE
    from ..control import registry

    if ":" not in spec:
        raise ScenarioError(f"sensing.estimator = '{spec}': 'builtin', or a function of your own, "
                            "'path/to/file.py:function' or 'package.module:function'")
    try:
        law = registry.resolve_function(spec)
    except ScenarioError as exc:  # the law loader's words, about this key
        raise ScenarioError(str(exc).replace("controller.law", "sensing.estimator")) from None
    sig = inspect.signature(law.function)
    names = tuple(sig.parameters)
    nstate = sig.parameters.get("nstate")
    size = nstate.default if nstate is not None else None
    if names[:6] != ARGS or names[6:] != ("nstate",) or not isinstance(size, int) or size < NBELIEF:
        raise ScenarioError(f"sensing.estimator = '{spec}': the signature must be (state, params, t, gyro, "
                            f"accel, fix, nstate=N), N a whole number of state words, at least {NBELIEF}; "
                            f"got {sig}")
    return Code(law.name, law.function, first_nine, size, law.fingerprint)


def failure_message(name: str, t: float) -> str:
    """What stops a run whose estimator raised or gave a belief that is not finite (both paths)."""
    return (f"estimator '{name}' failed at t = {t:.4f} s (it raised, or its belief is not finite): "
            "the run stops there, as for a failing law; fix the estimator")


def of(scenario: Any) -> Code:
    """The estimator of ``scenario`` (its [sensing])."""
    se = scenario.sensing
    return resolve(None if se is None else se.estimator)
