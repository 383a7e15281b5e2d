"""Shared fixtures. Short scenarios keep the suite fast; full paper runs are cached per session."""

from __future__ import annotations

import os
import warnings

# Tests render headless; the library itself never sets MUJOCO_GL. Must precede importing mujoco.
os.environ.setdefault("MUJOCO_GL", "egl")
# The suite runs on every core already (pytest -n auto): validate inside a test makes its runs
# one at a time unless the test asks for more (tests/validation/test_study.py does).
os.environ.setdefault("SPHEREBOT_JOBS", "1")
# One compiled-callback cache for the whole run (control/cache.py), made here in the controlling
# process before pytest-xdist starts its workers, which inherit it (and so do the CLI's and
# validate's processes): each law is compiled once per run, and never read from a cache that
# an earlier run, or the user, left behind.
if "PYTEST_XDIST_WORKER" not in os.environ and "SPHEREBOT_CACHE_DIR" not in os.environ:
    import atexit
    import shutil
    import tempfile

    _cache = tempfile.mkdtemp(prefix="spherebot-test-cache-")
    os.environ["SPHEREBOT_CACHE_DIR"] = _cache
    atexit.register(shutil.rmtree, _cache, True)

import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import SpherebotWarning
from spherebot_mj.sim import closed_loop, ideal


@pytest.fixture(scope="session")
def paper_runs():
    """paper-a and paper-b on all three models (about 4 s in all), computed once."""
    runs = {}
    for name in ("paper-a", "paper-b"):
        s = scenario.load(name)
        runs[name] = {
            "mujoco": closed_loop.simulate(s),
            "rolling": ideal.simulate(s, "rolling"),
            "paper": ideal.simulate(s, "paper"),
        }
    return runs


def quiet(name: str, **changes):
    """A built-in scenario with changes, without the small-mass/assumption warnings."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        return scenario.load(name).replace(**changes)


# Property-based tests explore new examples on every local run (how they find bugs); CI runs
# a fixed, derandomized set, so a submission's verdict does not depend on luck.
from hypothesis import settings as _hypothesis_settings  # noqa: E402

_hypothesis_settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    _hypothesis_settings.load_profile("ci")
