"""Scenario loading and validation: every error is one line naming the key and the fix."""

import math
import textwrap

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import ScenarioError, SpherebotWarning

ISSUE_TOML = textwrap.dedent("""\
    name = "my-run"
    [robot]
    radius = 0.4                  # m
    mass = 4.0                    # kg
    inertia = [0.3, 0.4, 0.5]     # kg m^2, principal moments about the centre, body axes
    [controller]
    kp = 5.0
    kv = 1.0
    [initial]
    position = [4.0, 3.0]         # m, centre (x, y)
    rotation = [[1, 0, 0], [0, 0.7071067811865476, -0.7071067811865476], [0, 0.7071067811865476, 0.7071067811865476]]   # R(0), rows, body-to-world
    angular_velocity = [0.0, 0.0, 0.0]   # rad/s, body frame
    [contact]
    friction = 1.0                # sliding friction coefficient
    [simulation]
    duration = 40.0               # s
    timestep = 0.001              # s, physics step
    """)


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_documented_keys_load_exactly(tmp_path):
    s = scenario.load(write(tmp_path, ISSUE_TOML))
    assert s.name == "my-run"
    assert s.robot.inertia == (0.3, 0.4, 0.5) and s.robot.mass == 4.0
    assert s.initial.rotation == scenario.load("paper-a").initial.rotation
    assert s.simulation.timestep == 0.001 and s.contact.friction == 1.0


def test_builtins_are_the_papers_scenarios():
    a, b = scenario.load("paper-a"), scenario.load("paper-b")
    for s in (a, b):
        assert s.robot.radius == 0.4 and s.robot.inertia == (0.3, 0.4, 0.5)
        assert (s.controller.kp, s.controller.kv) == (5.0, 1.0)
        assert s.initial.position == (4.0, 3.0) and s.initial.angular_velocity == (0, 0, 0)
        assert s.simulation.duration == 40.0 and s.robot.mass == 4.0
    c = math.cos(math.pi / 4)
    np.testing.assert_allclose(a.initial.rotation, [[1, 0, 0], [0, c, -c], [0, c, c]], atol=1e-16)
    assert b.initial.rotation == ((1, 0, 0), (0, -1, 0), (0, 0, -1))


def test_default_mass_is_just_above_the_realizability_bound():
    s = scenario.load("paper-a")
    assert s.robot.mass_bound == pytest.approx(1.2 / 0.32)  # 3.75 kg
    assert s.robot.mass >= s.robot.mass_bound


def test_toml_round_trip(tmp_path):
    s = scenario.load("paper-b").replace(**{"actuators.torque_limit": [1.0, 2.0, 3.0]})
    again = scenario.load(write(tmp_path, scenario.to_toml(s)))
    assert again == s


@pytest.mark.parametrize(
    "text, pattern",
    [
        ("[robot]\nradious = 0.4", r"unknown key 'radious' in \[robot\]: did you mean 'radius'"),
        ("[robott]\nradius = 0.4", r"unknown key 'robott' .* did you mean 'robot'"),
        ("[contact]\nfriction = 1.0\nfricton = 2", r"did you mean 'friction'"),
        ("[robot]\nradius = -0.4", r"robot.radius = -0.4: must be > 0"),
        ("[robot]\nmass = 0", r"robot.mass = 0: must be > 0"),
        ("[robot]\nradius = \"big\"", r"robot.radius = 'big': must be a number"),
        ("[robot]\nradius = true", r"robot.radius = True: must be a number"),
        ("[robot]\nradius = nan", r"robot.radius = nan: must be finite"),
        ("[robot]\ninertia = [0.3, 0.4]", r"robot.inertia = \[0.3, 0.4\]: must be a list of 3"),
        ("[robot]\ninertia = [0.3, -0.4, 0.5]", r"robot.inertia\[1\] = -0.4: must be > 0"),
        ("[robot]\ninertia = [0.1, 0.1, 0.5]", r"robot.inertia .* triangle inequality"),
        ("[simulation]\ntimestep = 0", r"simulation.timestep = 0: must be > 0"),
        ("[simulation]\nduration = -1.0", r"simulation.duration = -1.0: must be > 0"),
        ("[simulation]\nduration = inf", r"simulation.duration = inf: must be finite"),
        ("[simulation]\nintegrator = \"rk5\"", r"simulation.integrator = 'rk5': must be one of"),
        ("[simulation]\ntimestep = 0.003", r"sample_rate .* does not divide"),
        ("[initial]\nrotation = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]", r"not a rotation matrix .*det R = -1"),
        ("[initial]\nrotation = [[1, 0, 0], [0, 1.001, 0], [0, 0, 1]]", r"not a rotation matrix"),
        ("[initial]\nrotation = [[1, 0], [0, 1]]", r"initial.rotation .* 3 rows of 3 numbers"),
        ("[initial]\nposition = [1.0, 2.0, 3.0]", r"initial.position .* list of 2 numbers"),
        ("[contact]\ncondim = 5", r"contact.condim = 5: must be one of 1, 3, 4, 6"),
        ("[contact]\ntorsional_friction = 0.01", r"set contact.condim = 4"),
        ("[contact]\nrolling_friction = 0.01\ncondim = 4", r"set contact.condim = 6"),
        ("[contact]\nfriction = 0", r"contact.friction = 0: must be > 0"),
        ("[checks]\nrequired = [\"position\", \"spinn\"]", r"checks.required has 'spinn'"),
        ("robot = 3", r"\[robot\] must be a table"),
        ("[robot\nradius = 1", r"not valid TOML"),
    ],
)
def test_bad_scenarios_give_one_line_errors(tmp_path, text, pattern):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError, match=pattern) as info:
        scenario.load(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))


def test_missing_file_and_unknown_builtin():
    with pytest.raises(ScenarioError, match="built-ins are paper-a, paper-b"):
        scenario.load("paper-c")
    with pytest.raises(ScenarioError, match="does not exist"):
        scenario.load("no/such/file.toml")


def test_python_api_validates_the_same_way():
    with pytest.raises(ScenarioError, match="robot.radius = -1: must be > 0"):
        scenario.Robot(radius=-1)
    with pytest.raises(ScenarioError, match="did you mean 'mass'"):
        scenario.from_dict({"robot": {"mas": 1.0}})
    with pytest.raises(ScenarioError, match="robot.mass"):
        scenario.load("paper-a").replace(**{"robot.mass": -2.0})


def test_assumption_one_violated_is_a_warning():
    with pytest.warns(SpherebotWarning, match="Assumption 1"):
        s = scenario.from_dict({"robot": {"inertia": [0.5, 0.4, 0.3]}})
    assert s.robot.inertia == (0.5, 0.4, 0.3)


def test_mass_below_realizability_bound_is_a_warning():
    with pytest.warns(SpherebotWarning, match="below 3.75 kg"):
        s = scenario.from_dict({"robot": {"mass": 0.01}})
    assert s.robot.mass == 0.01


def test_paper_scenarios_give_no_warning(recwarn):
    scenario.load("paper-a")
    scenario.load("paper-b")
    assert not [w for w in recwarn if issubclass(w.category, SpherebotWarning)]


def test_sample_grid():
    s = scenario.load("paper-a")
    assert s.n_samples == 4001 and s.simulation.steps_per_sample == 10
    assert s.sample_times[-1] == 40.0


def test_controller_beliefs_default_to_the_plant():
    s = scenario.load("paper-a")
    assert s.controller_inertia == s.robot.inertia and s.controller_radius == s.robot.radius
    m = s.replace(**{"controller.inertia": [0.31, 0.4, 0.5], "controller.radius": 0.41})
    assert m.controller_inertia == (0.31, 0.4, 0.5) and m.controller_radius == 0.41
