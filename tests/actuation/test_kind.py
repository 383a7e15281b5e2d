"""The actuation kinds' interface (actuation/kind.py): each kind's plan, sizes and data agree
with the model it builds and with what the compiled callback expects of it."""

import dataclasses

import pytest

from spherebot_mj import actuation
from spherebot_mj.actuation.kind import BODY, Plan
from spherebot_mj.control import words
from spherebot_mj.sim.model import compile_model

from ..conftest import quiet


@pytest.mark.parametrize("kind", sorted(actuation.KINDS))
def test_each_kind_builds_the_model_its_plan_says(kind):
    s = quiet("paper-a", **{"actuators.kind": kind})
    act = actuation.of(s)
    plan = act.plan(s)
    model = compile_model(s)
    assert (model.nq, model.nv, model.nu) == act.sizes(s) == words.sizes(plan)
    assert model.nuserdata == words.nuserdata(plan)
    assert plan.wheels == (model.nu if kind == "wheels" else 0)
    q, v = act.initial(s)
    assert len(q) == model.nq - 7 and len(v) == model.nv - 6  # its own joints, after the free joint


def test_a_plan_is_a_frozen_value():
    kind, motors = Plan("wheels", 4)  # unpacks as the tuple it replaced
    assert (kind, motors) == ("wheels", 4)
    assert Plan("body", 3) == BODY and hash(Plan("body", 3)) == hash(BODY)
    with pytest.raises(dataclasses.FrozenInstanceError):
        BODY.motors = 4  # type: ignore[misc]
