"""Names that become file names: what check_name refuses, and slug making an accepted name of
any text."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spherebot_mj.errors import ScenarioError
from spherebot_mj.scenario import names


@pytest.mark.parametrize("bad, words", [
    ("", "non-empty string"), (3, "non-empty string"), (".hidden", "not starting with '.'"),
    ("a b", "use at most 100"), ("x" * 101, "use at most 100"), ("é", "use at most 100"),
    ("a/b", "use at most 100"),
])
def test_check_name_refuses_what_is_not_a_safe_file_name(bad, words):
    with pytest.raises(ScenarioError, match=words) as info:
        names.check_name(bad, "sweep.name")
    assert str(info.value).startswith("sweep.name = ") and "\n" not in str(info.value)


def test_check_name_accepts_the_allowed_characters():
    names.check_name("Run_2.b-3", "name")
    names.check_name("x" * 100, "name")


@given(st.text(max_size=300))
def test_slug_of_any_text_is_a_name_check_name_accepts(text):
    out = names.slug(text)
    names.check_name(out, "name")
    assert names.slug(out) == out


def test_slug_keeps_a_valid_name_and_replaces_the_rest():
    assert names.slug("paper-a_2.toml") == "paper-a_2.toml"
    assert names.slug("my run/é") == "my-run--"
    assert names.slug("...") == "scenario" and names.slug(".x") == "x"
