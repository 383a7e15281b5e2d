"""Property-based: whatever document a user gives, the loaders return a valid object or the
package's one-line error, never another exception."""

import math
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spherebot_mj import scenario
from spherebot_mj import sweeps as sweep
from spherebot_mj.errors import ScenarioError, SpherebotWarning

SECTION_KEYS = {name: [f.name for f in __import__("dataclasses").fields(cls) if f.name != "params"]
                for name, cls in scenario.SECTIONS.items()}
LAW_KEYS = ["law", "kp", "kv", "s", "sigma", "kw", "u_max", "direction"]

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["paper", "los", "rk4", "euler", "elliptic", "up", "down", "newton", "x.py:f"]),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=6),
                            st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=12)


@st.composite
def documents(draw):
    doc = {}
    if draw(st.booleans()):
        doc["name"] = draw(st.one_of(st.text(max_size=10), values))
    for section in draw(st.lists(st.sampled_from([*SECTION_KEYS, "robots", "extra"]), max_size=5)):
        keys = SECTION_KEYS.get(section, []) + (LAW_KEYS if section == "controller" else []) + ["zz"]
        table = {k: draw(values) for k in draw(st.lists(st.sampled_from(keys), max_size=5))}
        doc[section] = table if draw(st.integers(0, 9)) else draw(values)
    return doc


def _load(doc):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        try:
            s = scenario.from_dict(doc, source="doc")
        except ScenarioError as exc:
            assert "\n" not in str(exc)
            return None
    assert isinstance(s, scenario.Scenario)
    assert all(math.isfinite(v) for v in s.law_values)
    return s


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents())
def test_any_scenario_document_loads_or_gives_one_line(doc):
    _load(doc)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(
    st.sampled_from(["robot.mass", "robot.radius", "contact.friction", "controller.kp",
                     "controller.law", "simulation.duration", "initial.position", "checks.required",
                     "simulation.integrator", "actuators.torque_limit", "nope.key"]),
    values, max_size=4))
def test_any_replacement_of_valid_scenario_loads_or_gives_one_line(changes):
    base = scenario.load("paper-a")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpherebotWarning)
            base.replace(**changes)
    except ScenarioError as exc:
        assert "\n" not in str(exc)


@st.composite
def specs(draw):
    keys = st.sampled_from(["robot.mass", "contact.friction", "controller.kp", "simulation.integrator",
                            "initial.position", "initial.rotation", "controller.law", "bad.key", "robot"])
    dist = st.one_of(values, st.fixed_dictionaries(
        {"dist": st.sampled_from(["uniform", "loguniform", "normal", "choice", "randint",
                                  "uniform_so3", "beta"])},
        optional={"low": values, "high": values, "mean": values, "std": values, "values": values,
                  "times": st.sampled_from(["robot.mass", "robot.inertia", "nope"])}))
    doc = {"name": draw(st.sampled_from(["s", "../x", "ok-1"])),
           "base": draw(st.sampled_from(["paper-a", "los-a", "nope"]))}
    doc["set"] = {"simulation.duration": 0.5}
    if draw(st.booleans()):
        doc["grid"] = draw(st.dictionaries(keys, values, max_size=2))
    if draw(st.booleans()):
        rnd = draw(st.dictionaries(keys, dist, max_size=2))
        if draw(st.booleans()):
            rnd["n"] = draw(values)
        doc["random"] = rnd
    for k in draw(st.lists(st.sampled_from(["seed", "keep", "keep_worst", "extra"]), max_size=2)):
        doc[k] = draw(values)
    return doc


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(specs())
def test_any_sweep_spec_loads_or_gives_one_line(doc):
    try:
        spec = sweep.spec.from_dict(doc, source="spec")
    except ScenarioError as exc:
        assert "\n" not in str(exc)
        return
    for i in range(min(spec.n_runs, 3)):
        spec.scenario(i)


NUMPY_FLOATS = (np.float64, np.float32, np.float16)
NUMPY_INTS = (np.int64, np.int32, np.int16, np.uint8)


def _as_numpy(value, kind):
    """``value`` (a Python number or list) as numpy would hand it over: a scalar or an array."""
    if kind == "array":
        return np.asarray(value)
    return kind(value)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mass=st.floats(1.0, 50.0), mass_kind=st.sampled_from(NUMPY_FLOATS + NUMPY_INTS),
       rate=st.sampled_from([10, 20, 25, 50, 100, 200]), rate_kind=st.sampled_from(NUMPY_INTS + NUMPY_FLOATS),
       xy=st.lists(st.floats(-8.0, 8.0), min_size=2, max_size=2),
       xy_kind=st.sampled_from(("array", "scalars")), yaw=st.floats(-3.0, 3.0))
def test_numpy_numbers_and_arrays_load_as_the_numbers_they_hold(mass, mass_kind, rate, rate_kind, xy,
                                                                 xy_kind, yaw):
    """np.int64(3) and np.float32(3.0) were 'not a number', np.array([1.0, 2.0]) 'not a list'."""
    m = mass_kind(mass)
    if not math.isfinite(float(m)) or float(m) <= 0:
        return  # np.uint8(300) wraps, np.float16 rounds: what numpy holds is what is meant
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    position = np.asarray(xy) if xy_kind == "array" else [np.float32(v) for v in xy]
    changes = {"robot.mass": m, "simulation.sample_rate": rate_kind(rate), "initial.position": position,
               "initial.rotation": R if xy_kind == "array" else list(R)}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        got = scenario.load("paper-a").replace(**changes)
        plain = scenario.load("paper-a").replace(**{
            "robot.mass": float(m), "simulation.sample_rate": float(rate_kind(rate)),
            "initial.position": [float(v) for v in position], "initial.rotation": R.tolist()})
    assert got == plain
    assert all(type(v) is float for v in (got.robot.mass, *got.initial.position, *got.initial.rotation[0]))


@given(flag=st.sampled_from([np.bool_(True), np.bool_(False), True, np.array(True), np.array([True, False])]))
def test_booleans_stay_refused_where_a_number_is_meant(flag):
    key = "initial.position" if np.ndim(flag) == 1 else "robot.mass"
    try:
        scenario.load("paper-a").replace(**{key: flag})
    except ScenarioError as exc:
        assert "must be a number" in str(exc) or "must be a list" in str(exc)
    else:
        raise AssertionError(f"{flag!r} accepted as a number")
