"""The document form: every built-in survives TOML and back (with and without the comments),
the optional sections are written only when present, and a misplaced key names its table."""

import tomllib
import warnings

import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import ScenarioError, SpherebotWarning
from spherebot_mj.scenario import io


@pytest.mark.parametrize("name", sorted(scenario.BUILTIN))
def test_every_builtin_reads_back_from_its_toml(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        s = scenario.load(name)
        for comments in (False, True):
            data = tomllib.loads(io.to_toml(s, comments=comments))
            assert data == io.to_dict(s)
            assert scenario.from_dict(data, source=name) == s
    for key in io.OPTIONAL_SECTIONS:
        assert (key in data) == (getattr(s, key) is not None)


def test_the_controller_table_lists_the_law_then_its_parameters():
    s = scenario.load("los-a").replace(**{"controller.s": 2.0, "controller.radius": 0.41})
    table = io.to_dict(s)["controller"]
    keys = list(table)
    assert keys[0] == "law" and keys[1:1 + len(s.controller.law_params)] == list(s.controller.law_params)
    assert table["s"] == 2.0 and table["radius"] == 0.41


@pytest.mark.parametrize("data, words", [
    ({"robot": {"duration": 40.0}}, r"unknown key 'duration' in \[robot\]: it belongs in \[simulation\]"),
    ({"simulation": {"friction": 1.0}}, r"it belongs in \[contact\] \(contact.friction\)"),
    ({"controller": {"kpp": 1.0}}, r"did you mean 'kp'\? law 'paper' has the parameters kp, kv"),
    ({"ground": [1, 2]}, r"\[ground\] must be a table"),
])
def test_read_sections_names_the_table_a_key_belongs_in(data, words):
    with pytest.raises(ScenarioError, match=words):
        io.read_sections(data)
