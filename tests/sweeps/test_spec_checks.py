"""from_dict's checks, one function each: every malformed spec is refused in one line that
names the problem and the fix, and a spec with two problems is refused for the first in the
order from_dict checks them (top keys, base, tables, [set], [grid], [random], name, seed,
keep_worst, keep, the runs, the kept runs)."""

import pytest

from spherebot_mj.errors import SpecError
from spherebot_mj.sweeps import spec as sp
from spherebot_mj.sweeps import spec_checks

B = {"name": "c", "base": "paper-a", "set": {"simulation.duration": 0.5}}
BAD = [  # (changes to B, words of the message), in the order from_dict checks
    ({"nme": "x"}, "unknown key 'nme' in the top level: did you mean 'name'?"),
    ({"grid": [1]}, "[grid] must be a table of dotted scenario keys"),
    ({"set": {"robot.mas": 1.0}}, "unknown key 'robot.mas' in [set]: did you mean 'robot.mass'?"),
    ({"grid": {"robot.mass": []}}, "[grid] robot.mass = []: must be a non-empty list of values"),
    ({"random": {"robot.mass": {"dist": "uniform", "low": 1, "high": 2}}}, "[random] needs n"),
    ({"random": {"n": 0}}, "[random] n = 0: must be a positive integer"),
    ({"random": {"n": 2, "robot.mass": {"dist": "uniform", "low": 1, "high": 2, "times": "robot.mas"}}},
     "times = 'robot.mas' is not a scenario key (did you mean 'robot.mass'?)"),
    ({"random": {"n": 2, "controller.noise_seed": {"dist": "randint", "low": 0, "high": 1,
                                                   "times": "robot.mass"}}}, "times needs a numeric dist"),
    ({"name": "a b"}, "name = 'a b': names become file names"),
    ({"seed": -1}, "seed = -1: must be a whole number >= 0"),
    ({"keep_worst": True}, "keep_worst = True: must be a whole number >= 0"),
    ({"keep": [0.0]}, "keep = [0.0]: must be a list of run indices"),
    ({"grid": {"robot.mass": [4.0, -1.0]}}, "run 1 is not a valid scenario"),
    ({"keep": [5]}, "keep = [5]: run indices go from 0 to 0"),
]


@pytest.mark.parametrize("changes, words", BAD)
def test_a_malformed_spec_is_refused_in_one_line_naming_it(changes, words):
    with pytest.raises(SpecError) as exc:
        sp.from_dict({**B, **changes}, source="S")
    assert str(exc.value).startswith("S: ") and words in str(exc.value) and "\n" not in str(exc.value)


PAIRS = [(a, b) for a, b in zip(BAD, BAD[1:]) if not set(a[0]) & set(b[0])]  # one key: the later replaces


@pytest.mark.parametrize("first, later", PAIRS)
def test_of_two_problems_the_first_checked_is_the_one_said(first, later):
    with pytest.raises(SpecError) as exc:
        sp.from_dict({**B, **later[0], **first[0]}, source="S")
    assert first[1] in str(exc.value)
    assert len(PAIRS) >= 8


def test_times_may_name_a_key_drawn_after_it_but_not_one_itself_drawn_with_times():
    ok = {"n": 2, "controller.mass": {"dist": "uniform", "low": 0.9, "high": 1.1, "times": "robot.mass"},
          "robot.mass": {"dist": "uniform", "low": 2.0, "high": 4.0}}
    spec = sp.from_dict({**B, "random": ok}, source="S")
    p = spec.parameters(1)
    assert 0.9 * p["robot.mass"] <= spec.scenario(1).controller.mass <= 1.1 * p["robot.mass"]
    chained = {**ok, "robot.mass": {**ok["robot.mass"], "times": "robot.radius"}}
    with pytest.raises(SpecError, match="is itself drawn with times; make both factors of one key"):
        sp.from_dict({**B, "random": chained}, source="S")


def test_past_full_check_runs_the_corners_and_the_kept_runs_are_still_built(monkeypatch):
    monkeypatch.setattr(spec_checks, "FULL_CHECK", 3)
    grid = {"robot.mass": [4.0, 4.0, 4.0, 4.0, 4.0, 4.0, -1.0]}  # the last run only is invalid
    with pytest.raises(SpecError, match="run 6 is not a valid scenario"):
        sp.from_dict({**B, "grid": grid}, source="S")
    grid = {"robot.mass": [4.0, 4.0, -1.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0]}  # run 2: between the probes
    spec = sp.from_dict({**B, "grid": grid}, source="S")
    assert spec.n_runs == 9
    with pytest.raises(SpecError, match="run 2 is not a valid scenario"):
        sp.from_dict({**B, "grid": grid, "keep": [2]}, source="S")
