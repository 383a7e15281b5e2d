"""One definition of divergence, for the single run and the batched engine alike.

A run has diverged when, after a call that stepped it,

* MuJoCo reset it (its clock is not where the steps took it: MuJoCo resets the data on a
  NaN or huge qpos, qvel or qacc, which restarts time and clears the warning counters), or
* its state is not finite, or
* any MuJoCo warning counter rose (a bad control from the law, a full contact or
  constraint buffer, an unstable state: each means the run is not to be trusted).

The idealized models (:mod:`.ideal`) apply the same rule to their ODE: a state beyond
:data:`MAX_VALUE` (MuJoCo's bound) or not finite, and, for the adaptive solver, more than
:data:`MAX_STEPS_PER_SECOND` steps per simulated second.

:mod:`.closed_loop` checks after every call (a whole sample interval); :mod:`.engine` checks
time and finiteness at every sample and the warning counters every :data:`WARNING_EVERY`
simulated seconds and at the end (reading them copies each robot's MjData).
"""

from __future__ import annotations

import mujoco
import numpy as np

WARNING_EVERY = 1.0  # s of simulated time between the engine's reads of the warning counters
# MuJoCo's mjMAXVAL: a qpos, qvel or qacc beyond it is a divergence (MuJoCo warns and resets);
# the idealized models apply the same bound to their state and acceleration
MAX_VALUE = 1e10
# The idealized models' bound on work: an adaptive solver that needs more steps than this
# per simulated second (a mean step of 0.5 ms, half MuJoCo's) is following dynamics too fast
# or too stiff for the run to mean anything: the run stops there, as a divergence
MAX_STEPS_PER_SECOND = 2000


def raised(counts: np.ndarray) -> list[str]:
    """Names of the MuJoCo warnings whose counters (``data.warning.number``) are non-zero."""
    return [mujoco.mjtWarning(i).name for i in range(len(counts)) if counts[i]]


def reset_reason(time: float) -> str:
    return f"MuJoCo reset the simulation (time jumped to {time:g} s)"


def warning_reason(names: list[str]) -> str:
    return "MuJoCo warning " + ", ".join(names)
