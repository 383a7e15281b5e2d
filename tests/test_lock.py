"""uv.lock, which `bash dev.sh` installs from (`uv sync --frozen`), matches pyproject.toml and
names nothing but PyPI, so every clone gets the same versions from the same place."""

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from spherebot_mj.sim.trajectory import lock_matches

ROOT = Path(__file__).resolve().parents[1]
PYPI = "https://pypi.org/simple"
# What uv says when it cannot reach the index (as opposed to a lock that is out of date).
UNREACHABLE = re.compile(r"failed to fetch|error sending request|dns error|connect|timed out|"
                         r"network|offline", re.IGNORECASE)


def _uv() -> str | None:
    try:  # the uv of the test extra, the version the lock pins
        from uv import find_uv_bin

        return find_uv_bin()
    except (ImportError, OSError):
        return shutil.which("uv")


def _lock_check(uv: str, *args: str, timeout: float) -> subprocess.CompletedProcess:
    env = dict(os.environ, UV_PYTHON_DOWNLOADS="never")
    return subprocess.run([uv, "lock", "--check", "--python", sys.executable, *args], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=timeout)


def test_uv_lock_is_up_to_date_with_pyproject():
    uv = _uv()
    if uv is None:
        pytest.skip("uv is not installed (it comes with the test extra, or `pip install uv`): "
                    "cannot check uv.lock")
    assert (ROOT / "uv.lock").is_file(), "uv.lock is missing: run `uv lock` and commit it"
    # A lock that matches is confirmed offline, from the lock alone, in a fraction of a second.
    res = _lock_check(uv, "--offline", timeout=60)
    if res.returncode == 0:
        return
    # Anything else needs the index: uv re-resolves, then says how the lock differs.
    res = _lock_check(uv, timeout=120)
    if res.returncode == 0:
        return
    if "needs to be updated" in res.stderr or not UNREACHABLE.search(res.stderr):
        pytest.fail("uv.lock is out of date with pyproject.toml: run `uv lock` and commit "
                    f"uv.lock\n{res.stderr[-3000:]}")
    pytest.skip("uv.lock differs from what pyproject.toml asks for offline, and the package index "
                f"cannot be reached to tell: {res.stderr.strip().splitlines()[-1][:300]}")


def test_uv_lock_names_only_pypi_and_the_project():
    lock = tomllib.loads((ROOT / "uv.lock").read_text(encoding="utf-8"))
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert lock["requires-python"] == project["requires-python"]
    elsewhere = [(p["name"], p["source"]) for p in lock["package"]
                 if p["source"] not in ({"registry": PYPI}, {"editable": "."})]
    assert not elsewhere, f"uv.lock installs from somewhere other than {PYPI}: {elsewhere[:5]}"
    urls = [f["url"] for p in lock["package"] for f in [*p.get("wheels", ()), p.get("sdist", {})]
            if "url" in f]
    local = [u for u in urls if not u.startswith("https://files.pythonhosted.org/")]
    assert not local, f"uv.lock has files outside PyPI: {local[:5]}"


def test_results_record_the_lock_they_were_installed_from():
    """versions() (in metrics.json, stored runs and sweep folders) names uv.lock by its hash,
    and says whether MuJoCo, numpy and scipy as they run are the lock's."""
    import hashlib

    import mujoco
    import numpy
    import scipy

    from spherebot_mj.sim.trajectory import versions

    v = versions()
    data = (ROOT / "uv.lock").read_bytes()
    assert v["uv_lock"] == hashlib.sha256(data).hexdigest()[:16]
    running = {"mujoco": mujoco.__version__, "numpy": numpy.__version__, "scipy": scipy.__version__}
    assert v["uv_lock_matches"] is lock_matches(data, running)
    stamp = Path(sys.prefix) / ".spherebot-sync"  # dev.sh synced this venv from the lock, --frozen
    if stamp.exists() and stamp.read_text().split("\n")[0]:
        assert v["uv_lock_matches"] is True, f"a venv synced from uv.lock runs {running}"


def test_a_lock_may_pin_several_versions_of_a_package():
    """uv.lock forks by Python version (numpy 2.4.6 for 3.11, 2.5.5 for 3.15 in this one): the
    running version matches if the lock pins it at all."""
    lock = b"""version = 1
[[package]]
name = "numpy"
version = "2.4.6"
resolution-markers = ["python_full_version < '3.12'"]
[[package]]
name = "numpy"
version = "2.5.5"
resolution-markers = ["python_full_version >= '3.15'"]
[[package]]
name = "mujoco"
version = "4.1.0"
"""
    assert lock_matches(lock, {"numpy": "2.4.6", "mujoco": "4.1.0"})
    assert lock_matches(lock, {"numpy": "2.5.5"})
    assert not lock_matches(lock, {"numpy": "2.5.0", "mujoco": "4.1.0"})
    assert not lock_matches(lock, {"scipy": "1.17.1"})  # not in the lock
    assert not lock_matches(b"not toml [", {"numpy": "2.4.6"})
