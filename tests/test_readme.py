"""The documented examples run as written: the README's Python, and the user-law example
of docs/laws.md end to end, as a user would."""

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
LAWS = (ROOT / "docs" / "laws.md").read_text(encoding="utf-8")


def block(lang, containing, text=LAWS):
    """The fenced ``lang`` block of ``text`` that contains ``containing``."""
    blocks = re.findall(rf"```{lang}\n(.*?)```", text, flags=re.S)
    found = [b for b in blocks if containing in b]
    assert len(found) == 1, f"one ```{lang} block with {containing!r}, found {len(found)}"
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


def test_the_readme_python_prints_what_simulate_prints(tmp_path):
    """A dozen lines of Python run paper-a on all three models; each final tilt, position
    and spin error is the one `spherebot-mj simulate` prints (same precision)."""
    code = block("python", "sb.simulate(s, model)", README)
    assert len(code.strip().splitlines()) <= 12
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    printed = {m: (float(t), float(p), float(w)) for m, t, p, w in re.findall(
        r"^(\w+)\s+final tilt\s+([\d.]+) deg, position error ([\d.e+-]+) m, spin error ([\d.e+-]+) rad/s",
        res.stdout, flags=re.M)}
    assert set(printed) == {"paper", "rolling", "mujoco"}, res.stdout
    for model, (tilt, pos, spin) in printed.items():
        out = cli("simulate", "paper-a", "--model", model, "--out", f"sim-{model}", cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        m = re.search(r"final position error ([\d.e+-]+) m, spin error ([\d.e+-]+) rad/s, "
                      r"line-of-sight tilt ([\d.]+) deg", out.stdout)
        assert m, out.stdout
        assert tilt == float(m.group(3)), (model, tilt, out.stdout)  # both print 2 decimals
        # simulate prints 3 significant digits, the README 2: the same number, rounded
        assert f"{float(m.group(1)):.1e}" == f"{pos:.1e}" or abs(float(m.group(1)) - pos) <= 0.05 * pos
        assert f"{float(m.group(2)):.1e}" == f"{spin:.1e}" or abs(float(m.group(2)) - spin) <= 0.05 * spin
        metrics = json.loads((tmp_path / f"sim-{model}" / "metrics.json").read_text())["final"]
        assert f"{metrics['los_tilt_deg']:.2f}" == f"{tilt:.2f}"
        assert f"{metrics['position_error']:.1e}" == f"{pos:.1e}"
        assert f"{metrics['spin_error']:.1e}" == f"{spin:.1e}"


def test_the_law_with_state_example_comes_home_on_a_slope(tmp_path):
    """docs/laws.md's law with state: on 5 degrees, in MuJoCo (the held Python controller), its
    integral brings the ball within 1 cm (0.67 mm in the rolling model), where the same law
    without it, ki = 0, stops 0.27 m off."""
    (tmp_path / "home_integral.py").write_text(block("python", "def home_integral"))
    (tmp_path / "home_slope.toml").write_text(block("toml", 'law = "home_integral.py:home_integral"'))
    assert "simulate home_slope.toml --model mujoco" in block("bash", "simulate home_slope.toml")
    res = cli("simulate", "home_slope.toml", "--model", "mujoco", "--out", "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["controller"]["path"] == "python"
    assert m["final"]["position_error"] < 1e-2
    import spherebot_mj as sb

    s = sb.load_scenario(tmp_path / "home_slope.toml", **{"controller.ki": 0.0})
    assert sb.metrics(sb.simulate(s, model="rolling")).position_error > 0.2
