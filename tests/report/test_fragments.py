"""The report's small fragments: the numerics verdict, and a video only where one was made."""

import json

from spherebot_mj.report import fragments


def _row(integrator, dt, same=True, status="ok"):
    return {"integrator": integrator, "timestep": dt, "status": status, "final_position_error": 1e-3,
            "final_los_tilt_deg": 1.0, "max_position_diff": 1e-6, "final_attitude_diff_deg": 0.01,
            "claims": {"position": True}, "verdicts_match_reference": same}


def test_the_numerics_say_which_verdicts_depend_on_the_integrator():
    ref = {"integrator": "rk4", "timestep": 0.0005}
    same = fragments.numerics({"reference": ref, "verdicts_independent": True, "rows": [_row("rk4", 0.001)]})
    assert "do not depend" in same and "(differs!)" not in same and "0.5 ms" in same
    differs = fragments.numerics({"reference": ref, "verdicts_independent": False,
                                  "rows": [_row("euler", 0.004, same=False), _row("rk4", 0.002, status="x")]})
    assert "Some verdicts change" in differs and "(differs!)" in differs and "<td>failed</td>" in differs
    none = fragments.numerics({"reference": None, "verdicts_independent": False, "rows": []})
    assert "Every run of the study failed" in none


def test_a_video_is_shown_only_where_validate_made_one_with_the_ghost_it_has(tmp_path):
    assert fragments.video(tmp_path, "s") == ""
    (tmp_path / "videos").mkdir()
    (tmp_path / "videos" / "s.mp4").write_bytes(b"")
    plain = fragments.video(tmp_path, "s")
    assert 'src="videos/s.mp4"' in plain and "poster" not in plain
    assert fragments.video_caption() in plain.replace("&#x27;", "'")
    (tmp_path / "videos" / "s.png").write_bytes(b"")
    meta = tmp_path / "runs" / "s" / "main" / "mujoco.json"
    meta.parent.mkdir(parents=True)
    meta.write_text(json.dumps({"units": {"belief_position": "m"}}))
    believed = fragments.video(tmp_path, "s")
    assert 'poster="videos/s.png"' in believed and "belief" in believed
    assert fragments.video_caption(belief=True) != fragments.video_caption()
