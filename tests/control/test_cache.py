"""The compiled callbacks' disk cache: a later process loads what an earlier one compiled, the
runs are bit for bit those of a callback compiled in memory, and an edited law is compiled anew.

Each case runs fresh interpreters (a process keeps its callbacks in memory, so only a new
process can show what the disk gives it), on a cache folder of its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from spherebot_mj.control import cache

# One short MuJoCo run in a new process: where its callback came from, and its trajectory.
_RUN = textwrap.dedent("""
    import json, sys, warnings
    import numpy as np
    warnings.simplefilter("ignore")
    from spherebot_mj import scenario
    from spherebot_mj.control import compiled
    from spherebot_mj.sim import closed_loop
    law, out = sys.argv[1], sys.argv[2]
    s = scenario.load(sys.argv[3]).replace(**{"controller.law": law, "simulation.duration": 0.3})
    tr = closed_loop.simulate(s)
    from spherebot_mj import actuation
    plan = actuation.of(s).plan(s)
    np.savez(out, position=tr.position, rotation=tr.rotation, angular_velocity=tr.angular_velocity,
             torque=tr.torque)
    print(json.dumps({"origin": compiled.origin(s.law, plan)}))
""")


def _run(tmp: Path, law: str, name: str, *, cache_dir: str, scen: str = "paper-a") -> tuple[str, dict]:
    env = {**os.environ, cache.ENV: cache_dir}
    done = subprocess.run([sys.executable, "-c", _RUN, law, str(tmp / f"{name}.npz"), scen],
                          env=env, capture_output=True, text=True, timeout=600, cwd=tmp)
    assert done.returncode == 0, done.stderr[-2000:]
    got = json.loads(done.stdout.strip().splitlines()[-1])["origin"]
    with np.load(tmp / f"{name}.npz") as f:
        return got, {k: f[k] for k in f.files}


@pytest.mark.parametrize("law, scen", [("paper", "paper-a"), ("los-budget", "wheels-los-a")])
def test_a_later_process_loads_the_callback_and_runs_bit_for_bit(tmp_path, law, scen):
    where = str(tmp_path / "cache")
    memory_origin, memory = _run(tmp_path, law, "memory", cache_dir="off", scen=scen)
    first_origin, first = _run(tmp_path, law, "first", cache_dir=where, scen=scen)
    later_origin, later = _run(tmp_path, law, "later", cache_dir=where, scen=scen)
    assert (memory_origin, first_origin, later_origin) == ("compiled", "compiled, cached", "disk cache")
    for key in memory:
        assert np.array_equal(memory[key], first[key]) and np.array_equal(memory[key], later[key]), key


def test_an_edited_law_is_compiled_anew(tmp_path):
    where = str(tmp_path / "cache")
    law_file = tmp_path / "my_law.py"
    law_file.write_text("def my_law(x, y, R, w):\n    return (0.5, 0.0, 0.0)\n")
    a_origin, a = _run(tmp_path, "my_law.py:my_law", "a", cache_dir=where)
    files = set(Path(where).glob("*/callback_*.py"))  # the law's, and the run's compiled diagnostics
    law_file.write_text("def my_law(x, y, R, w):\n    return (0.0, 0.5, 0.0)\n")
    b_origin, b = _run(tmp_path, "my_law.py:my_law", "b", cache_dir=where)
    assert (a_origin, b_origin) == ("compiled, cached", "compiled, cached")
    # a torque about body x rolls the ball along -y at first, about body y along +x: the edit ran
    da, db = a["position"][-1] - a["position"][0], b["position"][-1] - b["position"][0]
    assert da[1] < -1e-3 < 1e-3 < db[0], (da, db)
    assert len(set(Path(where).glob("*/callback_*.py")) - files) == 1  # the edited law's, anew


def test_no_cache_where_the_folder_cannot_be_written(tmp_path, monkeypatch):
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv(cache.ENV, str(blocked / "cache"))
    assert cache.folder() is None
    monkeypatch.setenv(cache.ENV, "off")
    assert cache.folder() is None
    monkeypatch.setenv(cache.ENV, str(tmp_path / "c"))
    assert cache.folder() is not None and cache.folder().is_dir()


def test_a_file_under_its_key_is_never_rewritten(tmp_path, monkeypatch):
    """numba's index checks the file's stamp: a file rewritten by a second process would throw
    away the first's machine code. Another text under the same key compiles in memory."""
    monkeypatch.setenv(cache.ENV, str(tmp_path))
    src = "def f():\n    return 1\n"
    fn, from_file = cache.function(src, {}, "f", cache_key="k1")
    path = next(tmp_path.glob("*/callback_k1.py"))
    stamp = path.stat().st_mtime_ns
    again, again_from_file = cache.function(src, {}, "f", cache_key="k1")
    other, other_from_file = cache.function("def f():\n    return 2\n", {}, "f", cache_key="k1")
    assert (fn(), again(), other()) == (1, 1, 2)
    assert (from_file, again_from_file, other_from_file) == (True, True, False)
    assert path.stat().st_mtime_ns == stamp and path.read_text() == src
