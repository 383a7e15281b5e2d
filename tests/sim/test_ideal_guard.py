"""The idealized solver's guards: a law failing where the state blew up is a divergence, and
the samples a failed step reached are recovered."""

import math

import numpy as np
import pytest

from spherebot_mj.errors import LawError
from spherebot_mj.sim import ideal_guard


def _law_fed(y):
    if not np.isfinite(y).all() or y[0] > 2.0:
        raise LawError("the law failed")
    return -y


def test_a_law_failing_at_a_state_that_blew_up_is_a_divergence():
    rhs = ideal_guard.Guarded(lambda t, y: _law_fed(y))
    with pytest.raises(ideal_guard.Diverged) as err:
        rhs(0.25, np.array([math.nan, 0.0]))
    assert err.value.t == 0.25
    with pytest.raises(ideal_guard.Diverged):
        rhs(0.5, np.array([1e11, 0.0]))  # beyond MuJoCo's bound
    with pytest.raises(LawError):  # at a sane state the law's failure is the law's
        rhs(0.75, np.array([3.0, 0.0]))
    assert rhs.last_t == 0.75


def test_samples_up_to_the_failure_follow_the_exact_solution():
    """y' = y (the law refuses y > 2): from y(0) = 1 the samples 0.1 ... 0.6 s are e^t (the
    tolerances' size), and the one at 0.7 s (e^0.7 > 2) is not reached."""
    times = np.round(np.arange(1, 10) * 0.1, 12)
    got = ideal_guard.samples_up_to(lambda t, y: -_law_fed(y), 0.0, np.array([1.0, 0.0]), times,
                                    rtol=1e-10, atol=1e-10)
    assert len(got) == 6
    assert np.allclose([g[0] for g in got], np.exp(times[:6]), rtol=1e-8)
