"""validate's "What the robot believes": the belief's claims beside the truth's, in a sentence,
from the stored run; the idealized models read the truth."""

from spherebot_mj import report, scenario
from spherebot_mj.checks import belief
from spherebot_mj.report.page import esc
from spherebot_mj.sim.trajectory import Trajectory
from spherebot_mj.validation import study


def test_the_report_says_what_the_robot_believes(tmp_path):
    s = scenario.load("imu-fix-los-a").replace(**{"simulation.duration": 8.0})
    study.execute([s], tmp_path, study.Options(masses=(), timesteps=(), integrators=()),
                  log=lambda _s: None, jobs=1)
    a = report.build(tmp_path)
    page = (tmp_path / "report.html").read_text()
    tr = Trajectory.load(tmp_path / "runs" / s.name / "main" / "mujoco.npz")
    from spherebot_mj.checks.metrics import final_state

    b = belief.summary(tr, final_state(tr))
    assert "What the robot believes" in page and esc(belief.sentence(b)) in page
    assert (tmp_path / "figures" / f"{s.name}-belief.png").stat().st_size > 10_000
    assert b["fixes"] == 8 * 10 + 1  # 10 Hz from t = 0 over 8 s
    assert 0 < b["final_gap"] < 0.05  # fixes keep the belief within centimetres
    for m in ("paper", "rolling"):  # the reference models read the truth
        assert "belief" not in a["runs"][s.name][m]
        stored = Trajectory.load(tmp_path / "runs" / s.name / "main" / f"{m}.npz")
        assert "belief_position" not in stored.extras
