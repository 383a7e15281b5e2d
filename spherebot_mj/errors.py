"""The package's exceptions and warnings.

Every error a user can cause derives from ``SpherebotError``; the CLI prints
its message as one line and exits with status 2. Messages name the problem, the
offending value and the fix.
"""

from __future__ import annotations

from typing import Any

_CONTROL = {c: f"\\x{c:02x}" for c in range(32)} | {10: "\\n", 13: "\\r", 9: "\\t"}


class SpherebotError(Exception):
    """Base class of all errors raised by spherebot-mj on bad input or bad runs.

    The message is always one line: control characters (a key or value from a file that
    holds a newline, an embedded multi-line error) are shown escaped, as ``\\n``.
    """

    def __init__(self, message: Any = "", *args: Any):
        super().__init__(str(message).translate(_CONTROL), *args)


class ScenarioError(SpherebotError, ValueError):
    """A scenario (file, dict or object) is malformed or non-physical."""


class SpecError(ScenarioError):
    """A malformed sweep specification."""


class SimulationError(SpherebotError, RuntimeError):
    """A simulation could not run to the end.

    Attributes:
      partial: what was computed before the failure (a ``Trajectory``), or None.
    """

    def __init__(self, message: str, *, partial: Any = None):
        super().__init__(message)
        self.partial = partial


class DivergenceError(SimulationError):
    """The simulation blew up: non-finite state, a MuJoCo warning, or a reset."""


class CallbackError(SimulationError):
    """The process-global ``mjcb_control`` hook is busy or the controller raised."""


class LawError(CallbackError):
    """The control law raised, or returned other than three finite torques: the run stops
    there (``partial`` holds it up to then), on every path, in the same words."""


class EngineError(SpherebotError):
    """An engine cannot run what was asked: MJX not installed, a law JAX cannot trace, or a
    scenario an engine does not model (e.g. obstacles in the batched engine)."""


class UsageError(SpherebotError):
    """Bad command-line use (an unknown option, an invalid argument)."""


class SpherebotWarning(UserWarning):
    """A scenario is legal but unusual (e.g. it violates the paper's Assumption 1)."""
