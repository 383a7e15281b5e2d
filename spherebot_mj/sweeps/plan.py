"""A validated sweep (:class:`SweepSpec`) and the runs it stands for.

A sweep's runs are its grid points (the cartesian product of ``grid``, in key order), each drawn
``n_random`` times: run ``i`` is grid point ``i // n_random``, and its draws come from
``default_rng([seed, i])``, so a run's parameters do not depend on how the sweep is split among
workers. A draw with ``times = "other.key"`` is a factor on that key's value in the same run.
:meth:`SweepSpec.digest` decides whether a finished sweep folder is resumed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import heightfield
from .. import scenario as sc
from ..control import registry
from ..errors import ScenarioError, SpherebotWarning
from .distributions import draw


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep (build one with :func:`~spherebot_mj.sweeps.spec.load` or
    :func:`~spherebot_mj.sweeps.spec.from_dict`): the spec's tables, the base scenario as a dict,
    and ``n_random``, the draws per grid point ([random]'s ``n``)."""

    name: str
    base: dict[str, Any]  # the base scenario, as a dict
    seed: int = 0
    set: dict[str, Any] = dataclasses.field(default_factory=dict)
    grid: dict[str, list[Any]] = dataclasses.field(default_factory=dict)
    random: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)
    n_random: int = 1
    keep_worst: int = 5
    keep: tuple[int, ...] = ()

    @property
    def grid_points(self) -> list[dict[str, Any]]:
        keys = list(self.grid)
        return [dict(zip(keys, values)) for values in itertools.product(*self.grid.values())]

    @property
    def n_runs(self) -> int:
        return len(self.grid_points) * self.n_random

    def digest(self) -> str:
        """A hash of everything that decides the rows: the spec but the runs it keeps
        (``keep``, ``keep_worst`` only choose which runs are re-simulated afterwards), and the
        versions of what computes them (mixing two specs' or two MuJoCos' rows is refused)."""
        from ..sim.trajectory import versions

        spec = {k: v for k, v in dataclasses.asdict(self).items() if k not in ("keep", "keep_worst")}
        v = versions()
        pinned = {k: v[k] for k in ("spherebot_mj", "spherebot_mj_source", "mujoco", "numpy", "scipy")}
        code = {law.name: law.fingerprint for law in self.laws()}  # a user's edited law file
        code.update(self.estimators())  # and estimator file
        files = {path: heightfield.file_digest(path) for path in self.files()}  # an edited height field
        data = json.dumps({"spec": spec, "versions": pinned, "laws": code, "files": files}, sort_keys=True,
                          default=str)
        return hashlib.sha256(data.encode()).hexdigest()[:16]

    def files(self) -> list[str]:
        """The data files this sweep's runs may read (the base's height field, and those [set],
        [grid] or a [random] choice name), sorted."""
        key = "ground.heightfield"
        drawn = self.random.get(key, {})
        names = {self.base.get("ground", {}).get("heightfield"), self.set.get(key), *self.grid.get(key, []),
                 *(drawn.get("values", []) if drawn.get("dist") == "choice" else [])}
        return sorted(x for x in names if isinstance(x, str))

    def estimators(self) -> dict[str, str]:
        """The user estimators this sweep may run (``sensing.estimator`` of the base, [set] or
        [grid]), each by name with the fingerprint of its code now."""
        from ..sensing import plugin

        key = "sensing.estimator"
        base = (self.base.get("sensing") or {}).get("estimator")
        names = {base, self.set.get(key), *self.grid.get(key, [])}
        out = {}
        for n in sorted(x for x in names if isinstance(x, str)):
            try:
                out[f"estimator {n}"] = plugin.resolve(n).fingerprint
            except ScenarioError:  # the runs say what is wrong with it, in their rows
                out[f"estimator {n}"] = "unreadable"
        return out

    def laws(self) -> list[Any]:
        """The laws this sweep may run (the base's, and those [set] or [grid] choose), resolved
        as they are now (``Law`` objects, sorted by name)."""
        names = {self.base["controller"].get("law", "paper")}
        drawn = self.random.get("controller.law", {})
        names.update(x for x in (self.set.get("controller.law"), *self.grid.get("controller.law", []),
                                 *(drawn.get("values", []) if drawn.get("dist") == "choice" else []))
                     if isinstance(x, str))
        return sorted((registry.resolve(n) for n in names), key=lambda law: law.name)

    def parameters(self, index: int) -> dict[str, Any]:
        """The dotted-key changes of run ``index`` (grid point, then its draws)."""
        point = self.grid_points[index // self.n_random]
        rng = np.random.default_rng([self.seed, index])
        params = dict(point)
        for key, dist in self.random.items():
            params[key] = draw(rng, dist)
        for key, dist in self.random.items():  # then, relative to another key of this run
            if "times" in dist:  # (whatever the order of the keys: every draw is made by now)
                ref = np.asarray(self._value(dist["times"], params), dtype=float)
                params[key] = (np.asarray(params[key], dtype=float) * ref).tolist()
        return params

    def _value(self, dotted: str, params: dict[str, Any]) -> Any:
        """The value of ``dotted`` in a run: its grid point, else [set], else the base."""
        if dotted in params:
            return params[dotted]
        if dotted in self.set:
            return self.set[dotted]
        section, key = dotted.split(".", 1)
        return self.base.get(section, {}).get(key)

    def scenario(self, index: int) -> sc.Scenario:
        """The full scenario of run ``index``; its name says which run it is."""
        data = json.loads(json.dumps(self.base))
        changes = {**self.set, **self.parameters(index)}
        law = changes.get("controller.law", data["controller"].get("law", "paper"))
        if law != data["controller"].get("law", "paper"):  # as Scenario.replace: drop the old law's
            for key in registry.resolve(data["controller"].get("law", "paper")).settable():
                data["controller"].pop(key, None)
        for dotted, value in changes.items():
            section, key = dotted.split(".", 1)
            data.setdefault(section, {})[key] = value
        data["name"] = f"{self.name}-{index:05d}"
        with warnings.catch_warnings():  # a sweep may go below the mass bound on purpose
            warnings.simplefilter("ignore", SpherebotWarning)
            return sc.from_dict(data, source=f"sweep {self.name}, run {index}")
