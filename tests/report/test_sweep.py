"""report/sweep.py: the sweep's table as the report reads it."""

from __future__ import annotations

import numpy as np

from spherebot_mj.report.sweep import load_table


def test_a_true_false_column_with_blanks_reads_as_booleans(tmp_path):
    """A verdict some rows lack (no wheels: no saturation verdict; a refused row: no contact
    verdict) is blank there: it reads False, and "False" is never read as True, as a string
    column's astype(bool) would; numbers, blanks among them, stay numbers (NaN)."""
    path = tmp_path / "results.csv"
    path.write_text("run,saturation_holds,converged,settling_time,law\n"
                    "0,True,True,12.5,paper\n1,False,False,,los\n2,,True,3,paper\n")
    cols = load_table(path)
    assert cols["saturation_holds"].dtype == bool
    assert cols["saturation_holds"].tolist() == [True, False, False]
    assert cols["converged"].tolist() == [True, False, True]
    np.testing.assert_array_equal(cols["settling_time"], [12.5, np.nan, 3.0])
    assert cols["law"].tolist() == ["paper", "los", "paper"]
