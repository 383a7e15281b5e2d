"""The public face: ``import spherebot_mj as sb`` and the functions the CLI is built on."""

import inspect
import subprocess
import sys

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj.errors import ScenarioError, SpherebotError, UsageError
from spherebot_mj.sim import run
from spherebot_mj.sweeps import SpecError

SHORT = {"simulation.duration": 3.0}


def test_import_is_light_and_every_public_name_resolves():
    code = "import sys, spherebot_mj; assert 'mujoco' not in sys.modules, 'imported mujoco'"
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
    assert set(sb.__all__) == set(sb._WHERE) | {"__version__"}
    for name in sb.__all__:
        obj = getattr(sb, name)
        if callable(obj):
            assert inspect.getdoc(obj), f"{name} has no docstring"
    with pytest.raises(AttributeError, match="it offers .*load_scenario"):
        sb.no_such_thing  # noqa: B018


def test_public_functions_take_their_options_by_keyword():
    allowed = {"load_scenario": ["name_or_path"], "simulate": ["scenario", "model"],
               "metrics": ["trajectory"], "validate": ["scenarios"], "render_frames": ["trajectory"],
               "write_video": ["trajectory", "path"], "sweep": ["spec", "out"], "load_sweep": ["spec"],
               "view": ["source"]}
    for name, positional in allowed.items():
        params = list(inspect.signature(getattr(sb, name)).parameters.values())
        got = [p.name for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        assert got == positional, (name, got)
        rest = [p for p in params if p.name not in positional]
        assert all(p.kind in (p.KEYWORD_ONLY, p.VAR_KEYWORD) for p in rest), name


def test_load_scenario_overrides_by_dotted_key_or_double_underscore():
    a = sb.load_scenario("paper-a", controller__kp=3.0, **{"robot.mass": 5.0})
    assert a.controller.law_params["kp"] == 3.0 and a.robot.mass == 5.0
    assert sb.load_scenario(a) is a
    with pytest.raises(ScenarioError, match="mas"):
        sb.load_scenario("paper-a", robot__mas=1.0)
    with pytest.raises(ScenarioError):
        sb.load_scenario("paper-a", robot__mass=-1.0)
    with pytest.raises(SpherebotError):
        sb.load_scenario("no-such-scenario")


def test_simulate_is_the_engine_run_and_refuses_unknown_models():
    s = sb.load_scenario("paper-b", **SHORT)
    ours, direct = sb.simulate(s, "rolling"), run.simulate(s, "rolling")
    for key in ("t", "position", "rotation", "angular_velocity", "torque"):
        assert np.array_equal(getattr(ours, key), getattr(direct, key))
    with pytest.raises(UsageError, match="models are paper, rolling, mujoco"):
        sb.simulate(s, "bullet")


def test_trajectory_table_and_metrics_agree():
    tr = sb.simulate(sb.load_scenario("paper-a", **SHORT), "mujoco")
    df = tr.to_pandas()
    assert df.index.name == "t" and len(df) == len(tr)
    m = sb.metrics(tr)
    assert df["los_tilt_deg"].iloc[-1] == pytest.approx(m.los_tilt_deg, rel=1e-12)
    assert df["position_error"].iloc[-1] == pytest.approx(m.position_error, rel=1e-12)
    d = m.to_dict()
    assert d["final"]["los_tilt_deg"] == m.los_tilt_deg and d["law"] == "paper"
    assert {"qw", "qx", "qy", "qz", "normal_force", "slip_speed"} <= set(df.columns)


def test_missing_pandas_is_one_line(monkeypatch):
    tr = sb.simulate(sb.load_scenario("paper-a", **SHORT), "paper")
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(UsageError, match=r"pip install 'spherebot-mj\[analysis\]'"):
        tr.to_pandas()


def test_validate_returns_verdicts_and_writes_a_report_only_when_asked(tmp_path):
    s = sb.load_scenario("los-a", simulation__duration=50.0)
    r = sb.validate([s])
    assert r.out is None and r.report is None
    assert r.passed == all(v.holds for v in r.verdicts if v.required) and not r.failed()
    checks = {(v.model, v.check) for v in r.verdicts}
    assert ("mujoco", "line_of_sight") in checks and ("rolling", "no_warnings") in checks
    assert r.metrics["los-a"]["mujoco"]["final"]["los_tilt_deg"] < 1.0
    frame = r.to_pandas()
    assert len(frame) == len(r.verdicts)
    paper = sb.validate([sb.load_scenario("paper-a", **SHORT)], out=tmp_path / "v",
                        require=["line_of_sight"])
    assert paper.report is not None and paper.report.exists() and not paper.passed
    assert {v.check for v in paper.failed()} == {"line_of_sight"}
    with pytest.raises(UsageError, match="valid checks are"):
        sb.validate(["paper-a"], require=["speed"])


def test_sweep_from_a_dict_gives_a_table(tmp_path):
    spec = {"name": "api", "base": "paper-a", "set": {"simulation.duration": 2.0},
            "grid": {"contact.friction": [0.5, 1.0]}}
    table = sb.sweep(spec, tmp_path / "s", keep=False)
    assert table.runs == 2 and table.report is not None and table.report.exists()
    rows, df = table.rows(), table.to_pandas()
    assert len(rows) == len(df) == 2
    assert list(df["contact.friction"]) == [0.5, 1.0]
    with pytest.raises(SpecError, match="robot.mas"):
        sb.sweep({"name": "bad", "base": "paper-a", "grid": {"robot.mas": [1.0]}}, tmp_path / "b")


def test_render_frames_shape(monkeypatch):
    tr = sb.simulate(sb.load_scenario("paper-a", simulation__duration=1.0), "paper")
    frames = sb.render_frames(tr, width=64, height=48, fps=4, speed=1.0)
    assert frames.shape == (5, 48, 64, 3) and frames.dtype == np.uint8
    both = sb.render_frames(tr, ghost="rolling", side_by_side=True, width=64, height=48, fps=4)
    assert both.shape[2] == 128
    with pytest.raises(UsageError, match="give a ghost"):
        sb.render_frames(tr, side_by_side=True)
