"""Field-level validation shared by the scenario sections.

Each dataclass field carries metadata ``spec=FieldSpec(...)`` saying what it is;
:func:`check_section` coerces and checks every field of a section in place and
raises :class:`ScenarioError` with one line: the key, the value and what is
allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ScenarioError


@dataclass(frozen=True)
class FieldSpec:
    """What a scenario field may hold.

    kind: "float", "int", "str", "bool", "vector" (n floats), "matrix" (n x n floats),
    "list" (any number of floats), "vectors" (one or more vectors of n floats).
    positive / nonnegative: bounds on each number. choices: allowed values.
    optional: None is allowed (meaning "use the default rule" documented in help).
    help: the unit and meaning, quoted in error messages.
    """

    kind: str = "float"
    n: int = 0
    positive: bool = False
    nonnegative: bool = False
    choices: tuple[Any, ...] = ()
    optional: bool = False
    infinite: bool = False  # +inf allowed (a limit that is not there: "unlimited")
    empty: bool = False  # "vectors": an empty list allowed (none of them)
    help: str = ""


def field(default: Any, **spec: Any) -> Any:
    """A dataclass field with a :class:`FieldSpec`; defaults that are lists become tuples."""
    if isinstance(default, list):
        default = _freeze(default)
    return dataclasses.field(default=default, metadata={"spec": FieldSpec(**spec)})


def _freeze(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


def _plain(value: Any) -> Any:
    """A numpy array or scalar as the Python list or number it holds (``tolist``); a
    numpy boolean becomes a bool, which stays refused where a number is meant."""
    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    return value


def _is_number(value: Any) -> bool:
    """An int or float (numpy's included), not a bool (numpy's included)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _number(key: str, value: Any, spec: FieldSpec, want_int: bool = False) -> float | int:
    value = _plain(value)
    if not _is_number(value):
        kind = "an integer" if want_int else "a number"
        raise ScenarioError(f"{key} = {value!r}: must be {kind} ({spec.help})")
    if want_int and not float(value).is_integer():
        raise ScenarioError(f"{key} = {value!r}: must be an integer ({spec.help})")
    if not math.isfinite(value) and not (spec.infinite and value == math.inf):
        raise ScenarioError(f"{key} = {value!r}: must be finite ({spec.help})")
    if spec.positive and value <= 0:
        raise ScenarioError(f"{key} = {value!r}: must be > 0 ({spec.help})")
    if spec.nonnegative and value < 0:
        raise ScenarioError(f"{key} = {value!r}: must be >= 0 ({spec.help})")
    return int(value) if want_int else float(value)


def coerce(key: str, value: Any, spec: FieldSpec) -> Any:
    """Return ``value`` converted to the field's canonical type, or raise ScenarioError."""
    value = _plain(value)  # numpy scalars and arrays: the numbers and lists they hold
    if value is None:
        if spec.optional:
            return None
        raise ScenarioError(f"{key} is missing: give a value ({spec.help})")
    if spec.kind == "float":
        value = _number(key, value, spec)
    elif spec.kind == "int":
        value = _number(key, value, spec, want_int=True)
    elif spec.kind == "str":
        if not isinstance(value, str):
            raise ScenarioError(f"{key} = {value!r}: must be a string ({spec.help})")
    elif spec.kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise ScenarioError(f"{key} = {value!r}: must be true or false ({spec.help})")
        value = bool(value)
    elif spec.kind == "list":
        if not isinstance(value, (list, tuple)):
            raise ScenarioError(f"{key} = {value!r}: must be a list of numbers ({spec.help})")
        value = tuple(_number(f"{key}[{i}]", v, spec) for i, v in enumerate(value))
    elif spec.kind == "vectors":
        if isinstance(value, (list, tuple)):
            value = [_plain(r) for r in value]
        if isinstance(value, (list, tuple)) and not value and spec.empty:
            return ()
        if isinstance(value, (list, tuple)) and not value:
            raise ScenarioError(f"{key} = []: give one or more vectors of {spec.n} numbers ({spec.help})")
        ok = isinstance(value, (list, tuple))
        ok = ok and all(isinstance(r, (list, tuple)) and len(r) == spec.n for r in value)
        if not ok:
            raise ScenarioError(f"{key} = {value!r}: must be a list of vectors of {spec.n} numbers "
                                f"({spec.help})")
        value = tuple(tuple(_number(f"{key}[{i}][{j}]", v, spec) for j, v in enumerate(row))
                      for i, row in enumerate(value))
    elif spec.kind == "vector":
        if not isinstance(value, (list, tuple)) or len(value) != spec.n:
            raise ScenarioError(f"{key} = {value!r}: must be a list of {spec.n} numbers ({spec.help})")
        value = tuple(_number(f"{key}[{i}]", v, spec) for i, v in enumerate(value))
    elif spec.kind == "matrix":
        if isinstance(value, (list, tuple)):
            value = [_plain(r) for r in value]  # rows given as numpy arrays
        ok = isinstance(value, (list, tuple)) and len(value) == spec.n
        ok = ok and all(isinstance(r, (list, tuple)) and len(r) == spec.n for r in value)
        if not ok:
            raise ScenarioError(
                f"{key} = {value!r}: must be {spec.n} rows of {spec.n} numbers ({spec.help})"
            )
        value = tuple(
            tuple(_number(f"{key}[{i}][{j}]", v, spec) for j, v in enumerate(row))
            for i, row in enumerate(value)
        )
    else:  # pragma: no cover - programming error
        raise AssertionError(spec.kind)
    if spec.choices and value not in spec.choices:
        allowed = ", ".join(repr(c) for c in spec.choices)
        raise ScenarioError(f"{key} = {value!r}: must be one of {allowed}")
    return value


def check_section(obj: Any, section: str) -> None:
    """Coerce every field of the frozen dataclass ``obj`` in place (``section`` names it)."""
    for f in dataclasses.fields(obj):
        spec = f.metadata.get("spec")
        if spec is None:
            continue
        key = f"{section}.{f.name}" if section else f.name
        object.__setattr__(obj, f.name, coerce(key, getattr(obj, f.name), spec))


def unknown_key_error(key: str, where: str, valid: list[str]) -> ScenarioError:
    """The error for a key that does not exist, naming the nearest valid one."""
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    hint = f"did you mean '{close[0]}'?" if close else "valid keys: " + ", ".join(sorted(valid))
    place = f"[{where}]" if where else "the top level"
    return ScenarioError(f"unknown key '{key}' in {place}: {hint}")
