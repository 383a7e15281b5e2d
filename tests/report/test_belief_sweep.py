"""The sweep report's "What the robot believes", on a table whose counts the test knows: the
false-confidence numbers (over all runs, and over the runs that believe they succeeded), per
cell and along each parameter, and the figure."""

import numpy as np

from spherebot_mj.report import belief_sweep
from spherebot_mj.report.table import wilson

STRIP = [[1.5, -4.0, 3.0, 4.0, 0.05]]
SPEC = {"grid": {"ground.patches": [[], STRIP], "sensing.fix_rate": [0.0, 10.0]}, "n_random": 3,
        "set": {}, "base": {"checks": {"position_tolerance": 0.01}}}


def table():
    """12 runs, 4 cells of 3 (run i is cell i // 3: plain/no fixes, plain/10 Hz, strip/no fixes,
    strip/10 Hz). Every run believes it met its claims; runs 2, 7 and 8 did not."""
    n = 12
    converged = np.array([1, 1, 0, 1, 1, 1, 1, 0, 0, 1, 1, 1], bool)
    believes = np.ones(n, bool)  # every run believes it met its claims
    true_d = np.where(converged, 0.002, 0.12)
    believed_d = np.full(n, 0.001)
    return {
        "run": np.arange(n, dtype=float), "converged": converged, "believes_converged": believes,
        "false_confidence": believes & ~converged, "position_holds": converged,
        "believes_position_holds": believes, "diverged": np.zeros(n, bool), "law_failed": np.zeros(n, bool),
        "belief_fixes": np.where((np.arange(n) // 3) % 2 == 1, 600.0, 0.0),
        "belief_final_gap": np.abs(true_d - believed_d), "belief_final_attitude_error_deg": np.full(n, 0.5),
        "final_position_error": true_d, "believed_final_position_error": believed_d,
    }


def test_the_section_counts_false_confidence_as_the_table_holds_it(tmp_path):
    cols = table()
    (tmp_path / "figures").mkdir()
    html = "".join(belief_sweep.section(cols, SPEC, tmp_path / "figures", tmp_path))
    # 3 false: runs 2, 7, 8; every run believes it succeeded
    lo, hi = wilson(3, 12)
    assert f"in 3 of 12 runs (25%, 95 % interval {lo:.0%} – {hi:.0%})" in html
    assert "3 of the 12 runs that believe they succeeded (25%): when this robot believes it is done, it is " \
           "wrong 25% of the time" in html
    assert "The claims hold on the truth in 9 of 12 runs (75%)" in html
    # the worst cell: the strip without fixes (runs 6-8), 2 of 3
    assert "The most false confidence: 1 patch (friction 0.05), no fixes, 2 of 3 runs." in html
    assert "<td>plain floor, no fixes</td><td>3</td><td>2 (67%)</td><td>3 (100%)</td>" in html
    # along the fix rate: no fixes 3 of 6 false, 10 Hz none
    assert "<td>no fixes</td><td>6</td><td>50%</td><td>100%</td><td><b>3</b> (50%)</td>" in html
    assert "<td>fixes 10 Hz</td><td>6</td><td>100%</td><td>100%</td><td><b>0</b> (0%)</td>" in html
    assert "ended a median 0.12 m from the target" in html
    assert (tmp_path / "figures" / "belief.png").stat().st_size > 10_000


def test_no_section_for_a_sweep_on_the_truth(tmp_path):
    cols = {k: v for k, v in table().items() if "belie" not in k and k != "false_confidence"}
    assert belief_sweep.section(cols, SPEC, tmp_path, tmp_path) == []


def test_labels_say_the_value_in_words():
    assert belief_sweep._label("ground.patches", []) == "plain floor"
    assert belief_sweep._label("sensing.gyro_bias", [0.0087, -0.0087, 0.0087]) == "gyro bias 0.5 deg/s"
    assert belief_sweep._label("sensing.gyro_bias", [0.0, 0.0, 0.0]) == "no gyro bias"
    assert belief_sweep._label("sensing.fix_rate", 1.0) == "fixes 1 Hz"


def test_cells_tied_for_the_most_false_confidence_are_all_named():
    rates = [("a", 2, 2), ("b", 1, 2), ("c", 3, 3), ("d", 0, 3)]
    assert belief_sweep._worst_sentence(rates) == ("The most false confidence, 100% of the runs, in 2 of "
                                                   "the 4 cells: a; c.")
    none = belief_sweep._worst_sentence([("a", 0, 2)])
    assert none == "No cell of the grid has a run with false confidence."
