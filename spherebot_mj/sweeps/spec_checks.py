"""The checks a sweep spec passes at load, one named function each (``check.grid``, ...), in the
order :func:`~spherebot_mj.sweeps.spec.from_dict` calls them (the first problem found is the one
reported). Each raises :class:`~spherebot_mj.errors.SpecError` (or the scenario's own
:class:`~spherebot_mj.errors.ScenarioError`) with the problem and the fix.
"""

from __future__ import annotations

import dataclasses
import difflib
from typing import Any

import numpy as np

from .. import scenario as sc
from ..control import registry
from ..errors import ScenarioError, SpecError
from ..scenario.fields import unknown_key_error
from . import distributions
from .plan import SweepSpec

TOP_KEYS = ("name", "base", "seed", "set", "grid", "random", "keep_worst", "keep")
FULL_CHECK = 20000  # runs of a spec checked one by one at load, at most


def _valid_keys(laws: set[str]) -> list[str]:
    """Every scenario key, with the parameters of the ``laws`` the sweep may run."""
    out = []
    for section, cls in sc.SECTIONS.items():
        out += [f"{section}.{f.name}" for f in dataclasses.fields(cls) if f.name != "params"]
    for law in sorted(laws):
        out += [f"controller.{p}" for p in registry.resolve(law).settable()
                if f"controller.{p}" not in out]
    return out


def _check_key(key: str, where: str, laws: set[str]) -> None:
    valid = _valid_keys(laws)
    if key not in valid:
        raise unknown_key_error(key, where, valid)


def top_keys(data: dict[str, Any]) -> None:
    """Only the spec's own top-level keys (:data:`TOP_KEYS`)."""
    for key in data:
        if key not in TOP_KEYS:
            raise unknown_key_error(key, "", list(TOP_KEYS))


def tables(data: dict[str, Any]) -> None:
    """[set], [grid] and [random], where given, are tables."""
    for table in ("set", "grid", "random"):
        if not isinstance(data.get(table, {}), dict):
            raise SpecError(f"[{table}] must be a table of dotted scenario keys")


def laws_named(data: dict[str, Any], base_law: str) -> set[str]:
    """The laws whose parameters are keys of this spec: the base's, and any [set] or [grid]
    chooses."""
    laws = {base_law}
    chosen = [t.get("controller.law") for t in (data.get("set"), data.get("grid")) if isinstance(t, dict)]
    for law in chosen:
        laws.update(x for x in (law if isinstance(law, list) else [law]) if isinstance(x, str))
    return laws


def set_keys(table: dict[str, Any], laws: set[str]) -> None:
    """Every [set] key is a scenario key."""
    for key in table:
        _check_key(key, "set", laws)


def grid(table: dict[str, Any], laws: set[str]) -> None:
    """Every [grid] key is a scenario key, with a non-empty list of values."""
    for key, values in table.items():
        _check_key(key, "grid", laws)
        if not isinstance(values, list) or not values:
            raise SpecError(f"[grid] {key} = {values!r}: must be a non-empty list of values")


def draws_per_point(n: Any) -> int:
    """[random]'s ``n`` (None where [random] has draws but no ``n``), checked."""
    if n is None:
        raise SpecError("[random] needs n, the number of draws (per grid point)")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SpecError(f"[random] n = {n!r}: must be a positive integer")
    return n


def draws(table: dict[str, Any], laws: set[str]) -> None:
    """Every [random] draw (``n`` taken out): a scenario key, a distribution, and its ``times``,
    key by key."""
    for key, dist in table.items():
        _check_key(key, "random", laws)
        distributions.check(key, dist)
        if "times" in dist:
            _check_times(key, dist, table, laws)


def _check_times(key: str, dist: dict[str, Any], table: dict[str, Any], laws: set[str]) -> None:
    """``times`` names a scenario key that is not itself drawn with times, on a numeric dist."""
    ref = table.get(str(dist["times"]))
    if isinstance(ref, dict) and "times" in ref:
        raise SpecError(f"[random] {key}: times = {dist['times']!r} is itself drawn with "
                        "times; make both factors of one key")
    if dist["times"] not in _valid_keys(laws):
        close = difflib.get_close_matches(str(dist["times"]), _valid_keys(laws), n=1)
        raise SpecError(f"[random] {key}: times = {dist['times']!r} is not a scenario key"
                        + (f" (did you mean '{close[0]}'?)" if close else ""))
    if dist["dist"] in ("uniform_so3", "choice", "randint"):
        raise SpecError(f"[random] {key}: times needs a numeric dist (uniform, loguniform, "
                        "normal)")


def whole_number(data: dict[str, Any], key: str, default: int) -> int:
    """``data[key]`` (``seed``, ``keep_worst``), else ``default``: a whole number >= 0."""
    v = data.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise SpecError(f"{key} = {v!r}: must be a whole number >= 0")
    return v


def run_indices(keep: Any) -> list[int]:
    """``keep``: a list of run indices (whether each is a run of the sweep: :func:`kept`)."""
    if not isinstance(keep, list) or not all(type(i) is int for i in keep):
        raise SpecError(f"keep = {keep!r}: must be a list of run indices")
    return keep


def runs(spec: SweepSpec) -> None:
    """Every run must be a valid scenario: checked now (about 1 ms a run), not an hour in; past
    :data:`FULL_CHECK` runs the corners, the kept runs and FULL_CHECK runs spread evenly (a run that
    still turns out invalid becomes a row that says so, and the sweep goes on)."""
    n = spec.n_runs
    probe = range(n) if n <= FULL_CHECK else sorted(
        {0, n - 1, *spec.keep, *np.linspace(0, n - 1, FULL_CHECK).astype(int).tolist()})
    for i in probe:
        if not 0 <= i < n:
            continue
        try:
            spec.scenario(i)
        except ScenarioError as exc:
            raise SpecError(f"run {i} is not a valid scenario ({exc}): narrow the draws that "
                            "make it") from None
        except (TypeError, ValueError, IndexError) as exc:  # a draw that cannot be made
            raise SpecError(f"run {i} cannot be drawn ({type(exc).__name__}: {exc}): "
                            "check [random]") from None


def kept(spec: SweepSpec) -> None:
    """Every kept run is a run of the sweep."""
    bad_keep = [i for i in spec.keep if not 0 <= i < spec.n_runs]
    if bad_keep:
        raise SpecError(f"keep = {list(spec.keep)}: run indices go from 0 to {spec.n_runs - 1}")
