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


def test_validate_returns_verdicts_and_writes_a_report_only_when_asked(tmp_path, monkeypatch):
    import dataclasses

    from spherebot_mj.validation import study

    @dataclasses.dataclass(frozen=True)
    class Small(study.Options):  # the API's contract on the smallest studies (tests/validation/ tests them)
        masses: tuple[float, ...] = (0.1,)
        timesteps: tuple[float, ...] = (0.002,)
        integrators: tuple[str, ...] = ("rk4",)

    monkeypatch.setattr(study, "Options", Small)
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


# --- hostile input to the API: one-line package errors, never Python's own ---------------

@pytest.fixture(scope="module")
def short_run():
    return sb.simulate(sb.load_scenario("paper-a", simulation__duration=1.0), "paper")


@pytest.mark.parametrize("call, words", [
    (lambda tr: sb.metrics(None), "trajectory = None: must be a Trajectory"),
    (lambda tr: sb.metrics("paper-a"), "simulate it first"),
    (lambda tr: sb.render_frames("paper-a"), "simulate it first: sb.simulate('paper-a'"),
    (lambda tr: sb.render_frames(tr, ghost="bullet"), "ghost = 'bullet'"),
    (lambda tr: sb.validate(None), "scenarios = None"),
    (lambda tr: sb.validate([None]), "scenario = None"),
    (lambda tr: sb.load_scenario(3), "scenario = 3"),
    (lambda tr: sb.simulate("paper-a", None), "models are"),
    (lambda tr: sb.metrics(tr.truncated(0)), "has 0 samples"),
    (lambda tr: sb.render_frames(tr.truncated(0)), "has 0 samples"),
    (lambda tr: sb.render_frames(tr, ghost=tr.truncated(1)), "ghost has 1 sample"),
    (lambda tr: sb.render_frames(tr, overlays=3), "overlays = 3"),
    (lambda tr: sb.validate(["paper-a"], require=3), "require = 3"),
])
def test_wrong_arguments_are_one_line_usage_errors(short_run, call, words):
    """Each raised AttributeError, TypeError or IndexError from deep inside."""
    with pytest.raises(SpherebotError) as info:
        call(short_run)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_names_given_as_one_string_are_names_not_letters(short_run):
    """require="position" was checked letter by letter ('p'), overlays="axes,text" too (',')."""
    a = sb.render_frames(short_run, overlays="axes,text", width=64, height=48, fps=4, speed=1.0)
    b = sb.render_frames(short_run, overlays=["axes", "text"], width=64, height=48, fps=4, speed=1.0)
    assert np.array_equal(a, b)
    r = sb.validate([sb.load_scenario("paper-a", simulation__duration=3.0)], require="position, spin")
    always = {"law_answered", "contact_physical"}  # required whatever is asked
    assert {v.check for v in r.verdicts if v.required} == {"position", "spin", *always}


def test_api_errors_name_the_api_parameter_then_the_flag(tmp_path):
    """VideoOptions said '--width = 161' to a Python caller."""
    from spherebot_mj.video.render import RenderError, VideoOptions

    for kw, start in [({"width": 161}, "width = 161 (--width)"), ({"height": 10}, "height = 10 (--height)"),
                      ({"fps": 0}, "fps = 0 (--fps)"), ({"speed": -1.0}, "speed = -1.0 (--speed)"),
                      ({"camera": "side"}, "camera = 'side' (--camera)"),
                      ({"start": "0"}, "start = '0' (--start)")]:
        with pytest.raises(RenderError) as info:
            VideoOptions(**kw)
        assert str(info.value).startswith(start), info.value
    assert VideoOptions(width=np.int64(64), height=48).width == 64  # numpy's integers are integers
    with pytest.raises(UsageError, match=r"^precision = 'float16' \(--precision\): choose float32 or"):
        sb.sweep("robustness", tmp_path / "s", precision="float16")  # the C engine too
    assert not (tmp_path / "s").exists()  # refused before anything was written


def test_sizes_above_the_stated_maximum_are_refused_before_rendering(short_run):
    """width=20000 got to the GL set-up and failed there ("framebuffer is not complete")."""
    from spherebot_mj.video.render import MAX_SIZE, RenderError, VideoOptions

    assert VideoOptions(width=MAX_SIZE, height=MAX_SIZE).width == MAX_SIZE == 8192
    for kw in ({"width": 20000}, {"height": MAX_SIZE + 2}):
        with pytest.raises(RenderError, match="above 8192 px.*choose at most 8192"):
            sb.render_frames(short_run, **kw)


def test_render_frames_points_mediapy_at_an_ffmpeg_only_where_it_has_none(short_run, tmp_path, monkeypatch):
    """mediapy.show_video failed without a system ffmpeg: only write_video pointed mediapy at
    imageio-ffmpeg's. A user's own ffmpeg (set_ffmpeg, or PATH) is kept, by write_video too."""
    import os

    import imageio_ffmpeg
    import mediapy

    monkeypatch.setattr(mediapy._config, "ffmpeg_name_or_path", "no-such-ffmpeg-here")
    assert not mediapy.video_is_available()
    sb.render_frames(short_run, width=32, height=24, fps=2, speed=1.0)
    assert mediapy.video_is_available()
    assert mediapy._config.ffmpeg_name_or_path == imageio_ffmpeg.get_ffmpeg_exe()
    mine = tmp_path / "my-ffmpeg"
    os.symlink(imageio_ffmpeg.get_ffmpeg_exe(), mine)
    mediapy.set_ffmpeg(str(mine))
    sb.render_frames(short_run, width=32, height=24, fps=2, speed=1.0)
    sb.write_video(short_run, tmp_path / "a.mp4", width=32, height=24, fps=2, speed=1.0)
    assert mediapy._config.ffmpeg_name_or_path == str(mine) and (tmp_path / "a.mp4").stat().st_size > 0


def test_a_poster_is_true_a_png_path_or_refused(short_run, tmp_path):
    """poster=True was taken as file descriptor 1: a PNG written to stdout, and stdout closed."""
    import os

    code = ("import os, spherebot_mj as sb\n"
            "tr = sb.simulate(sb.load_scenario('paper-a', simulation__duration=1.0), 'paper')\n"
            f"sb.write_video(tr, {str(tmp_path / 'v.mp4')!r}, width=32, height=24, fps=2, speed=1.0, "
            "poster=True)\nprint('stdout still open')\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=300,
                         env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout == b"stdout still open\n"
    assert (tmp_path / "v.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    sb.write_video(short_run, tmp_path / "w.gif", width=32, height=24, fps=2, speed=1.0,
                   poster=tmp_path / "p" / "cover.png")
    assert (tmp_path / "p" / "cover.png").exists()
    for bad, words in [(5, "poster = 5: give True"), (tmp_path / "c.jpg", "ending in .png"),
                       (b"x.png", "not a bytes")]:
        with pytest.raises(SpherebotError, match=words):
            sb.write_video(short_run, tmp_path / "x.mp4", width=32, height=24, poster=bad)
    assert not (tmp_path / "x.mp4").exists()


def test_numpy_numbers_and_arrays_are_numbers_and_lists():
    """np.int64(3), np.float32(3.0) were 'not a number', np.array([1.0, 2.0]) 'not a list'."""
    s = sb.load_scenario("paper-a", initial__position=np.array([1.0, 2.0]), robot__mass=np.float32(3.5),
                         simulation__sample_rate=np.int64(50), controller__kp=np.float64(2.0),
                         initial__rotation=np.eye(3), robot__inertia=[np.float32(0.25), 0.4, np.int8(1) / 2],
                         robot__radius=np.float16(0.5))
    assert s.initial.position == (1.0, 2.0) and s.robot.mass == 3.5 and s.simulation.sample_rate == 50.0
    assert s.controller.kp == 2.0 and s.initial.rotation[1] == (0.0, 1.0, 0.0)
    assert s.robot.inertia == (0.25, 0.4, 0.5) and all(type(v) is float for v in s.robot.inertia)
    spec = sb.load_sweep({"name": "np", "base": "paper-a", "grid": {"contact.friction": np.array([0.5, 1.0])},
                          "random": {"n": np.int64(2), "robot.mass": {"dist": "uniform", "low": np.float32(3),
                                                                      "high": 5.0}}})
    assert spec.n_runs == 4 and spec.grid["contact.friction"] == [0.5, 1.0]
    for bad in ({"robot__mass": np.bool_(True)}, {"initial__position": np.array([1.0, 2.0, 3.0])},
                {"initial__rotation": np.eye(2)}):
        with pytest.raises(ScenarioError):
            sb.load_scenario("paper-a", **bad)


@pytest.mark.parametrize("radius", [1e-300, 1e-7, 2e6, 1e200])
def test_a_radius_no_robot_has_is_one_line(radius):
    """1e-300 m: r**2 underflowed to 0 and mass_bound raised ZeroDivisionError; 1e200 m: r**2
    overflowed (OverflowError)."""
    with pytest.raises(ScenarioError, match=r"robot.radius = .*: must be between 1e-06 and 1e\+06 m"):
        sb.load_scenario("paper-a", robot__radius=radius)


@pytest.mark.parametrize("radius", [1e-6, 1e6])
def test_the_extreme_radii_allowed_run_or_fail_in_one_line(radius):
    import warnings

    from spherebot_mj.errors import SimulationError, SpherebotWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)  # far below or above the mass bound
        s = sb.load_scenario("paper-a", robot__radius=radius, simulation__duration=0.1)
        assert s.robot.mass_bound > 0
        for model in ("mujoco", "rolling", "paper"):
            try:
                assert len(sb.simulate(s, model)) == 11
            except SimulationError as exc:  # e.g. the idealized models at 1000 km: too stiff
                assert "\n" not in str(exc)


def test_saving_to_a_folder_writes_trajectory_npz_inside_it(short_run, tmp_path):
    """tr.save(folder) wrote a sibling 'folder.npz'."""
    folder = tmp_path / "run"
    folder.mkdir()
    path = short_run.save(folder)
    assert path == folder / "trajectory.npz" and (folder / "trajectory.json").exists()
    assert not (tmp_path / "run.npz").exists()
    assert np.array_equal(sb.Trajectory.load(path).position, short_run.position)
    assert short_run.save(tmp_path / "b").name == "b.npz"  # a name that is no folder: as before


def test_a_sweep_without_out_leaves_no_folder_and_keeps_its_rows(tmp_path, monkeypatch):
    """out=None left spherebot-sweep-* behind in the temporary folder."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    spec = {"name": "mem", "base": "paper-a", "set": {"simulation.duration": 1.0},
            "grid": {"contact.friction": [0.5, 1.0]}}
    table = sb.sweep(spec)
    assert list(tmp_path.iterdir()) == []
    assert table.path is None and table.out is None and table.report is None and table.kept == []
    rows, df = table.rows(), table.to_pandas()
    assert len(rows) == len(df) == table.runs == 2
    assert [float(r["contact.friction"]) for r in rows] == list(df["contact.friction"]) == [0.5, 1.0]
    kept = sb.sweep(spec, tmp_path / "s", keep=False)  # with a folder: the file, as before
    assert kept.path == tmp_path / "s" / "results.csv"
    same = ("run", "contact.friction", "final_position_error", "converged")
    assert [[r[k] for k in same] for r in kept.rows()] == [[r[k] for k in same] for r in rows]


def test_numpy_integers_are_whole_numbers_for_jobs_threads_and_chunk_size(monkeypatch, tmp_path):
    """They were refused ("must be a whole number") while numpy floats and arrays were taken."""
    from spherebot_mj.api import sweeps as api_sweeps
    from spherebot_mj.api import validation as api_validation

    got = {}
    monkeypatch.setattr(api_validation, "_validate", lambda *a, **kw: got.update(jobs=kw["jobs"]))
    monkeypatch.setattr(api_sweeps, "_sweep", lambda *a, **kw: got.update(kw))
    sb.validate(["paper-a"], jobs=np.int64(2))
    assert got["jobs"] == 2 and type(got["jobs"]) is int
    sb.sweep("robustness", tmp_path, threads=np.int32(0), chunk_size=np.uint8(4))
    assert (got["threads"], got["chunk_size"]) == (0, 4) and type(got["chunk_size"]) is int
    for bad in (np.float64(2.0), True, np.int64(0)):
        with pytest.raises(UsageError, match=r"jobs = .* \(--jobs\): must be a whole number >= 1"):
            sb.validate(["paper-a"], jobs=bad)
        with pytest.raises(UsageError, match=r"chunk_size = .* \(--chunk-size\)"):
            sb.sweep("robustness", None, chunk_size=bad)
    with pytest.raises(UsageError, match=r"threads = -1 \(--threads\): must be a whole number >= 0"):
        sb.sweep("robustness", None, threads=np.int64(-1))


@pytest.mark.parametrize("require", ["", " , ", ","])
def test_a_require_that_names_no_check_is_refused(require):
    with pytest.raises(UsageError, match=r"\(--require\) names no check: give some of position"):
        sb.validate(["paper-a"], require=require)


def test_a_scenario_built_before_its_law_file_was_edited_says_it_runs_the_old_code(tmp_path):
    """docs/laws.md: an edited file runs as edited in a scenario loaded after the edit; one built
    before runs the code it was built with, and says so."""
    import warnings

    from spherebot_mj.errors import SpherebotWarning

    law = tmp_path / "k.py"
    law.write_text("def f(x, y, R, w):\n    return 0.5 * R[3], 0.5 * R[4], 0.5 * R[5]\n")
    old = sb.load_scenario("paper-a", controller__law=f"{law}:f", simulation__duration=0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SpherebotWarning)  # unchanged: nothing to say
        before = sb.simulate(old, "paper")
    law.write_text("def f(x, y, R, w):\n    return 0.1 * R[3], 0.1 * R[4], 0.1 * R[5]\n")
    with pytest.warns(SpherebotWarning, match=rf"its law file {law} was edited after the scenario was "
                                              "built; it runs the code it was built with: load the "
                                              "scenario again"):
        stale = sb.simulate(old, "paper")
    assert np.array_equal(stale.torque, before.torque)  # the code it was built with ...
    fresh = sb.simulate(sb.load_scenario("paper-a", controller__law=f"{law}:f",
                                         simulation__duration=0.5), "paper")
    assert np.allclose(fresh.torque[0], 0.2 * before.torque[0])  # ... and the edited code, reloaded


def test_ghost_none_is_no_ghost_as_on_the_command_line():
    from spherebot_mj.api import media

    tr = sb.simulate(sb.load_scenario("paper-a", simulation__duration=0.1), "paper")
    assert media._prepare(tr, "none", False, None)[1] is None
    with pytest.raises(UsageError) as err:
        media._prepare(tr, "nobody", False, None)
    assert "--ghost" not in str(err.value) and 'or None (or "none") for no ghost' in str(err.value)


def test_a_sweep_into_a_folder_another_process_writes_is_refused(tmp_path):
    from .test_paths import _holder

    p = _holder(tmp_path)
    try:
        with pytest.raises(UsageError, match=rf"out = {tmp_path} \(--out\): validate \(pid {p.pid} on "):
            sb.sweep({"name": "api", "base": "paper-a", "grid": {"contact.friction": [0.5]}}, tmp_path)
        assert not (tmp_path / "spec.json").exists()  # refused before writing anything
    finally:
        p.kill()
        p.wait()
