"""control/builtin.py: each built-in law's declaration agrees with its function."""

from __future__ import annotations

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.control import builtin, law
from spherebot_mj.control.law import BELIEFS
from spherebot_mj.scenario import CLAIMS

LAWS = sorted(builtin.BUILTIN)


@pytest.mark.parametrize("name", LAWS)
def test_the_declaration_is_the_functions_signature(name):
    """What the contract reads from the function (its parameters, in order, whether it takes
    the wheels' momentum, its state) is what the table declares; a default the function gives
    is the declared one, and every declared default passes its own check."""
    declared = builtin.BUILTIN[name]
    read = law.from_function(name, declared.function)
    assert [p.name for p in read.params] == [p.name for p in declared.params]
    assert (read.uses_momentum, read.state_names, read.state0) == (
        declared.uses_momentum, declared.state_names, declared.state0)
    for mine, theirs in zip(declared.params, read.params):
        if theirs.default is not None:
            assert mine.default == theirs.default, mine.name
        if mine.default is not None:
            assert mine.check(mine.default, law=name) == mine.default
        else:
            assert mine.name in BELIEFS  # no default: a belief the scenario gives


@pytest.mark.parametrize("name", [n for n in LAWS if not builtin.BUILTIN[n].stateful])
def test_each_answers_three_finite_torques_at_a_wheeled_start(name):
    s = scenario.load("wheels-los-a").replace(**{"controller.law": name})
    i = s.initial
    out = s.law(*i.position, tuple(np.ravel(i.rotation)), tuple(i.angular_velocity), s.law_values,
                s.initial_momentum)
    assert len(out) == 3 and np.all(np.isfinite(out)) and np.linalg.norm(out) > 0


def test_the_line_of_sight_laws_claim_it_and_the_papers_does_not():
    assert "line_of_sight" not in builtin.BUILTIN["paper"].guarantees
    assert all("line_of_sight" in builtin.BUILTIN[n].guarantees for n in LAWS if n != "paper")
    assert set(CLAIMS) >= {c for n in LAWS for c in builtin.BUILTIN[n].guarantees}


def test_a_builtin_law_pickles_by_name_whatever_was_imported_first():
    """A process that imports only the table pickles a built-in law by its name, and unpickles
    the very object: the compiled callback's cache, keyed by the Law, hits."""
    import subprocess
    import sys

    code = ("import pickle\nfrom spherebot_mj.control import builtin\n"
            "law = builtin.BUILTIN['los']\nblob = pickle.dumps(law)\n"
            "assert pickle.loads(blob) is law and b'rebuild' in blob and len(blob) < 100\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
