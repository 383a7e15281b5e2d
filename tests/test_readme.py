"""The README's examples run as written: the user-law example, end to end, as a user would."""

import json
import re
import subprocess
import sys
from pathlib import Path

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


def block(lang, containing):
    """The README's fenced ``lang`` block that contains ``containing``."""
    blocks = re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)
    found = [b for b in blocks if containing in b]
    assert len(found) == 1, f"README: one ```{lang} block with {containing!r}, found {len(found)}"
    return found[0]


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "spherebot_mj.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def test_the_user_law_example_runs_compiled_and_brings_the_ball_home(tmp_path):
    (tmp_path / "damped_home.py").write_text(block("python", "def damped_home"))
    (tmp_path / "home.toml").write_text(block("toml", 'law = "damped_home.py:damped_home"'))
    commands = block("bash", "simulate home.toml")
    assert "laws damped_home.py:damped_home" in commands
    res = cli("laws", "damped_home.py:damped_home", cwd=tmp_path)
    assert res.returncode == 0 and "k " in res.stdout and "radius     believed" in res.stdout
    res = cli("simulate", "home.toml", "--model", "mujoco", "--out", "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "law " in res.stdout and "(compiled)" in res.stdout
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["controller"]["path"] == "compiled" and m["controller"]["params"] == {"k": 0.5, "c": 4.0}
    # x' = -k x from 5 m: e^(-0.5 * 40) * 5 m = 1e-8 m, the rolling lag aside
    assert m["final"]["position_error"] < 1e-3
