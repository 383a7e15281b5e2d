"""``spherebot-mj view``: MuJoCo's viewer opens, advances and closes under Xvfb, live and
replaying; without a display it says so in one line."""

import os
import re
import shutil
import subprocess
import sys

import pytest

from spherebot_mj import scenario
from spherebot_mj.sim import ideal

from .. import laws

needs_xvfb = pytest.mark.skipif(shutil.which("xvfb-run") is None and not os.environ.get("CI"),
                                reason="Debian's xvfb is not installed (CI installs it)")


def view(*args, display=True, timeout=120):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    cmd = [sys.executable, "-m", "spherebot_mj.cli", "view", *args]
    if display:
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", *cmd]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


def summary(res):
    m = re.search(r"viewer closed: (\d+) frames drawn, t = ([\d.]+) s", res.stdout)
    assert m, res.stdout + res.stderr
    return int(m.group(1)), float(m.group(2))


def test_without_a_display_it_says_so_in_one_line():
    res = view("paper-a", display=False)
    assert res.returncode == 2
    assert res.stderr.strip().count("\n") == 0 and "Traceback" not in res.stderr
    assert "no display" in res.stderr and "spherebot-mj render" in res.stderr


@needs_xvfb
def test_live_viewer_opens_advances_and_closes_cleanly():
    """It stepped to wall time x speed and overshot --close-after on a loaded machine (1.63 s
    for 1.5): it stops at close_after, within one physics step, whatever the machine's speed."""
    res = view("paper-a", "--close-after", "1.5", "--speed", "3")
    assert res.returncode == 0, res.stderr[-2000:]  # closing used to crash in GLFW's exit handler
    frames, shown = summary(res)
    dt = scenario.load("paper-a").simulation.timestep
    assert frames >= 1 and shown == pytest.approx(1.5, abs=dt)  # how many frames: the machine's speed
    assert "live (MuJoCo, law paper)" in res.stderr


@needs_xvfb
def test_replay_of_a_stored_run(tmp_path):
    s = scenario.load("paper-b").replace(**{"simulation.duration": 3.0})
    path = ideal.simulate(s, "rolling").save(tmp_path / "rolling.npz")
    res = view(str(path), "--close-after", "2", "--speed", "4")
    assert res.returncode == 0, res.stderr[-2000:]
    frames, shown = summary(res)
    assert frames >= 1 and shown == pytest.approx(2.0, abs=1 / 60)  # within one replayed frame
    assert "replaying the stored rolling run of paper-b" in res.stderr


@needs_xvfb
@pytest.mark.parametrize("law, words", [("broken", "raised ZeroDivisionError: controller bug"),
                                        ("nan_after", "not three finite torques")])
def test_a_law_that_fails_in_the_viewer_is_the_laws_failure_not_the_viewers(tmp_path, law, words):
    """Every exception in the window's loop was 'the viewer could not run' (exit 2)."""
    f = tmp_path / "law.toml"
    f.write_text(f'[controller]\nlaw = "{laws.spec(law)}"\n[simulation]\nduration = 4.0\n')
    res = view(str(f), "--close-after", "3", "--speed", "4")
    assert res.returncode == 1, res.stderr  # a simulation failure, as simulate says it
    assert "Traceback" not in res.stderr and "could not run" not in res.stderr
    errors = [line for line in res.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and words in errors[0] and law in errors[0], res.stderr


def test_an_unknown_scenario_is_said_before_the_missing_display():
    """Without a display, 'view nope' said 'no display' instead of 'no such scenario'."""
    res = view("nope", display=False)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0
    assert "no built-in scenario 'nope'" in res.stderr and "display" not in res.stderr
    import spherebot_mj as sb
    from spherebot_mj.errors import ScenarioError

    with pytest.raises(ScenarioError, match="no built-in scenario 'nope'"):
        sb.view("nope")  # the API too: the source first, then the display


def test_a_display_glfw_cannot_reach_is_one_line_not_a_dead_process():
    """With DISPLAY set to nothing that answers, MuJoCo's viewer called exit() itself."""
    env = {k: v for k, v in os.environ.items() if k not in ("WAYLAND_DISPLAY", "MUJOCO_GL")}
    env["DISPLAY"] = ":987"
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "view", "paper-a"], env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip().count("\n") == 0 and "cannot open a window" in res.stderr


def test_a_file_that_is_not_a_stored_run_is_one_line(tmp_path):
    """view and render both read runs through Trajectory.load, which raised numpy's error."""
    from spherebot_mj.errors import UsageError
    from spherebot_mj.sim.trajectory import Trajectory

    bad = tmp_path / "bad.npz"
    bad.write_text("not a run")
    with pytest.raises(UsageError, match="not a stored run of spherebot-mj"):
        Trajectory.load(bad)
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "render", str(bad), "--out",
                          str(tmp_path / "a.mp4")], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "not a stored run" in res.stderr and "Traceback" not in res.stderr
