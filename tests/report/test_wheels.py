"""The wheels section: its verdict per model from the checks, and the end state it explains by law."""

from spherebot_mj.report import wheels


def _analysis(law, checks):
    w = {"peak_wheel_speed": 300.0, "peak_speed_fraction": 0.5, "saturated_fraction": 0.1,
         "saturated_tail_fraction": 0.0, "peak_motor_torque": 0.4, "checks": checks}
    book = {"final_up_axis": [0, 0, 1], "final_momentum": [0, 0, -0.1], "predicted_momentum": [0, 0, -0.1],
            "final_wheel_speed": [0, 0, -90.0], "bookkeeping_gap": 1e-6}
    return {"runs": {"s": {"mujoco": {"wheels": w}}}, "wheels": {"s": {"mujoco": book}}, "laws": {"s": law}}


SCEN = {"wheels": {"axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "inertia": [0.01], "max_torque": 0.5,
                   "max_speed": 600.0}}


def test_a_wheel_within_its_limits_but_saturated_too_long_is_not_within_limits():
    ok = wheels.html(_analysis("paper", {"within_limits": {"holds": True}}), "s", SCEN)
    assert '<td class="ok">✔</td>' in ok and "✘" not in ok
    sat = wheels.html(_analysis("paper", {"within_limits": {"holds": True}, "saturation": {"holds": False}}),
                      "s", SCEN)
    assert '<td class="bad">✘</td>' in sat
    fast = wheels.html(_analysis("paper", {"within_limits": {"holds": False}}), "s", SCEN)
    assert '<td class="bad">✘</td>' in fast


def test_the_end_state_is_explained_by_the_law():
    held = {"within_limits": {"holds": True}}
    assert "h = −I_c n" in wheels.html(_analysis("paper", held), "s", SCEN)
    assert "the z wheel alone" in wheels.html(_analysis("los-momentum", held), "s", SCEN)
    assert "what the shell does not" in wheels.html(_analysis("mine", held), "s", SCEN)
    assert "3 on the axes" in wheels.html(_analysis("paper", held), "s", SCEN)
