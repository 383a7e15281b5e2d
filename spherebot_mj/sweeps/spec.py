"""Sweep specifications: a base scenario, fixed changes, a grid and Monte Carlo draws.

A spec (TOML, or a built-in name) looks like::

    name = "robustness"
    base = "paper-a"              # built-in scenario or a .toml path
    seed = 0
    [set]                         # applied to every run
    "simulation.duration" = 20.0
    [grid]                        # cartesian product of the listed values
    "contact.friction" = [0.2, 0.5, 1.0]
    "robot.mass" = [1.0, 4.0, 10.0]
    [random]                      # Monte Carlo: n draws for each grid point
    n = 8
    "initial.position" = { dist = "uniform", low = [-5, -5], high = [5, 5] }
    "initial.rotation" = { dist = "uniform_so3" }
    "controller.kp" = { dist = "loguniform", low = 1.0, high = 20.0 }

Keys are dotted scenario keys (any field); values are checked by the scenario's own
validation. Distributions: ``uniform`` (low, high), ``loguniform`` (low, high > 0),
``normal`` (mean, std), ``choice`` (values), ``randint`` (low, high, inclusive),
``uniform_so3`` (rotations, uniform on SO(3)). ``times = "other.key"`` makes a draw a
factor on that key's value in the same run (e.g. a believed mass within 10 % of the
robot's, whatever the grid's mass). Run i's draws come from
``default_rng([seed, i])``, so a run's parameters do not depend on how the sweep is
split among workers.

This module reads a spec (:func:`load`, :func:`from_dict`) and writes one back as TOML
(:func:`spec_toml`). The spec itself and its runs are :class:`~spherebot_mj.sweeps.plan.SweepSpec`;
the checks are in :mod:`~spherebot_mj.sweeps.spec_checks`, the distributions in
:mod:`~spherebot_mj.sweeps.distributions`, the built-in sweeps in :mod:`~spherebot_mj.sweeps.builtin`.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

from .. import scenario as sc
from ..control import registry
from ..errors import ScenarioError, SpecError
from . import spec_checks as check
from .builtin import BUILTIN
from .distributions import DISTRIBUTIONS
from .plan import SweepSpec
from .spec_checks import FULL_CHECK, TOP_KEYS

__all__ = ["BUILTIN", "DISTRIBUTIONS", "FULL_CHECK", "TOP_KEYS", "SpecError", "SweepSpec", "from_dict",
           "load", "spec_toml"]


def load(spec: str | Path) -> SweepSpec:
    """A built-in sweep name or a TOML path."""
    text = str(spec)
    if text in BUILTIN:
        return from_dict(BUILTIN[text], source=text)
    path = Path(text)
    if not path.exists():
        raise SpecError(f"no built-in sweep '{text}' and no such file: built-ins are "
                        f"{', '.join(BUILTIN)}, or give a .toml path")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{text}: not valid TOML ({exc})") from None
    data.setdefault("name", sc.slug(path.stem))
    base = data.get("base")
    if isinstance(base, str) and base.endswith(".toml") and not Path(base).is_absolute():
        # a base scenario file named in the spec: from the spec's folder, wherever it is run from
        data["base"] = str((path.parent / base).resolve())
    return from_dict(data, source=text, folder=path.parent)


def from_dict(data: dict[str, Any], *, source: str, folder: Path | None = None) -> SweepSpec:
    """A validated spec from its tables (as TOML reads them); law files named relative to
    ``folder`` (the spec file's), else the working directory."""
    if not isinstance(data, dict):
        raise SpecError(f"{source}: a sweep spec must be a table, got {data!r}")
    data = _law_paths(data, folder)
    try:
        check.top_keys(data)
        base = sc.load(data.get("base", "paper-a"))
        check.tables(data)
        laws = check.laws_named(data, base.controller.law)
        check.set_keys(data.get("set", {}), laws)
        check.grid(data.get("grid", {}), laws)
        rnd = dict(data.get("random", {}))
        n = check.draws_per_point(rnd.pop("n", 1 if not rnd else None))
        check.draws(rnd, laws)
        sc.check_name(data.get("name", "sweep"), "name")
        seed, keep_worst = check.whole_number(data, "seed", 0), check.whole_number(data, "keep_worst", 5)
        keep = check.run_indices(data.get("keep", []))
        spec = SweepSpec(
            name=str(data.get("name", "sweep")), base=sc.to_dict(base), seed=seed,
            set=dict(data.get("set", {})), grid={k: list(v) for k, v in data.get("grid", {}).items()},
            random=rnd, n_random=n, keep_worst=keep_worst, keep=tuple(keep),
        )
        check.runs(spec)
        check.kept(spec)
    except ScenarioError as exc:
        raise SpecError(f"{source}: {exc}") from None
    return spec


def _law_paths(data: dict[str, Any], base: Path | None) -> dict[str, Any]:
    """``data`` with every law file that [set], [grid] or a [random] choice names made absolute:
    relative to ``base`` (the spec file's folder), else the working directory. The base
    scenario's own law follows the scenario file's rule (its folder)."""
    data = dict(data)
    for table in ("set", "grid", "random"):
        t = data.get(table)
        if not isinstance(t, dict) or "controller.law" not in t:
            continue
        t = dict(t)
        v = t["controller.law"]
        if isinstance(v, str):
            t["controller.law"] = registry.canonical(v, base=base)
        elif isinstance(v, list):
            t["controller.law"] = [registry.canonical(x, base=base) for x in v]
        elif isinstance(v, dict) and isinstance(v.get("values"), list):
            t["controller.law"] = {**v, "values": [registry.canonical(x, base=base) for x in v["values"]]}
        data[table] = t
    return data


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v) if isinstance(v, float) else str(v)


def spec_toml(spec: dict[str, Any]) -> str:
    """A spec (``dataclasses.asdict`` of a :class:`SweepSpec`) as the TOML a user writes; the
    base scenario by its name."""
    lines = [f"name = {_toml_value(spec['name'])}", f"base = {_toml_value(spec['base']['name'])}",
             f"seed = {spec['seed']}", f"keep_worst = {spec['keep_worst']}"]
    if spec.get("keep"):
        lines.append(f"keep = {_toml_value(list(spec['keep']))}")
    for table, items in (("set", spec["set"]), ("grid", spec["grid"]),
                         ("random", {"n": spec["n_random"], **spec["random"]})):
        if items:
            lines += ["", f"[{table}]"] + [f"{json.dumps(k) if '.' in k else k} = {_toml_value(v)}"
                                           for k, v in items.items()]
    return "\n".join(lines) + "\n"
