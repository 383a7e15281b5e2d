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
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import itertools
import json
import math
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import ground
from .. import scenario as sc
from ..control import registry
from ..errors import ScenarioError, SpherebotWarning
from ..scenario.fields import unknown_key_error

DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "choice": ("values",),
    "randint": ("low", "high"),
    "uniform_so3": (),
}
TOP_KEYS = ("name", "base", "seed", "set", "grid", "random", "keep_worst", "keep")


FULL_CHECK = 20000  # runs of a spec checked one by one at load, at most


class SpecError(ScenarioError):
    """A malformed sweep specification."""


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


@dataclass(frozen=True)
class SweepSpec:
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
        files = {path: ground.file_digest(path) for path in self.files()}  # an edited height field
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
            params[key] = _draw(rng, dist)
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


def _draw(rng: np.random.Generator, dist: dict[str, Any]) -> Any:
    kind = dist["dist"]
    if kind == "uniform_so3":
        from scipy.spatial.transform import Rotation

        return Rotation.random(random_state=rng).as_matrix().tolist()
    if kind == "choice":
        values = dist["values"]
        return values[int(rng.integers(len(values)))]
    if kind == "randint":
        return int(rng.integers(int(dist["low"]), int(dist["high"]) + 1))
    a, b = (np.asarray(dist[p], dtype=float) for p in DISTRIBUTIONS[kind])
    if kind == "uniform":
        x = rng.uniform(a, b)
    elif kind == "loguniform":
        x = np.exp(rng.uniform(np.log(a), np.log(b)))
    else:
        x = rng.normal(a, b)
    return x.tolist() if np.ndim(x) else float(x)


def _check_random(key: str, dist: Any) -> None:
    if not isinstance(dist, dict) or "dist" not in dist:
        raise SpecError(f"[random] {key} = {dist!r}: must be a table like "
                        '{ dist = "uniform", low = 0, high = 1 }')
    kind = dist["dist"]
    if kind not in DISTRIBUTIONS:
        raise SpecError(f"[random] {key}: unknown dist {kind!r}: use one of {', '.join(DISTRIBUTIONS)}")
    need = DISTRIBUTIONS[kind]
    extra = set(dist) - {"dist", "times", *need}
    missing = [p for p in need if p not in dist]
    if missing or extra:
        raise SpecError(f"[random] {key}: dist = {kind!r} takes {', '.join(need) or 'no parameters'}"
                        + (f"; missing {', '.join(missing)}" if missing else "")
                        + (f"; unknown {', '.join(sorted(extra))}" if extra else ""))
    if kind == "choice" and (not isinstance(dist["values"], list) or not dist["values"]):
        raise SpecError(f"[random] {key}: choice needs values = [a non-empty list]")
    if kind == "randint":
        lo, hi = dist["low"], dist["high"]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (lo, hi)) or lo > hi:
            raise SpecError(f"[random] {key}: randint needs whole numbers low <= high, got {lo!r}, {hi!r}")
    if kind in ("uniform", "loguniform", "normal"):
        arrays = []
        for name in need:
            v = dist[name]
            flat = v if isinstance(v, list) else [v]
            if not flat or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                   and math.isfinite(x) for x in flat):
                raise SpecError(f"[random] {key}: {name} = {v!r} must be a finite number or a list of them")
            arrays.append(np.asarray(v, dtype=float))
        if arrays[0].shape != arrays[1].shape:
            raise SpecError(f"[random] {key}: {need[0]} and {need[1]} must have the same length")
        if kind == "loguniform" and np.any(arrays[0] <= 0):
            raise SpecError(f"[random] {key}: loguniform needs low > 0")
        if kind == "normal" and np.any(arrays[1] < 0):
            raise SpecError(f"[random] {key}: normal needs std >= 0")
        if kind != "normal" and np.any(arrays[0] > arrays[1]):
            raise SpecError(f"[random] {key}: needs low <= high")
    if kind == "uniform_so3" and key != "initial.rotation":
        raise SpecError(f"[random] {key}: uniform_so3 draws rotations: use it for initial.rotation")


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


def from_dict(data: dict[str, Any], *, source: str, folder: Path | None = None) -> SweepSpec:
    """A validated spec from its tables (as TOML reads them); law files named relative to
    ``folder`` (the spec file's), else the working directory."""
    if not isinstance(data, dict):
        raise SpecError(f"{source}: a sweep spec must be a table, got {data!r}")
    data = _law_paths(data, folder)
    try:
        for key in data:
            if key not in TOP_KEYS:
                raise unknown_key_error(key, "", list(TOP_KEYS))
        base = sc.load(data.get("base", "paper-a"))
        for table in ("set", "grid", "random"):
            if not isinstance(data.get(table, {}), dict):
                raise SpecError(f"[{table}] must be a table of dotted scenario keys")
        laws = {base.controller.law}  # the base's law, and any law [set] or [grid] chooses
        chosen = [t.get("controller.law") for t in (data.get("set"), data.get("grid")) if isinstance(t, dict)]
        for law in chosen:
            laws.update(x for x in (law if isinstance(law, list) else [law]) if isinstance(x, str))
        for key in data.get("set", {}):
            _check_key(key, "set", laws)
        for key, values in data.get("grid", {}).items():
            _check_key(key, "grid", laws)
            if not isinstance(values, list) or not values:
                raise SpecError(f"[grid] {key} = {values!r}: must be a non-empty list of values")
        rnd = dict(data.get("random", {}))
        n = rnd.pop("n", 1 if not rnd else None)
        if n is None:
            raise SpecError("[random] needs n, the number of draws (per grid point)")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise SpecError(f"[random] n = {n!r}: must be a positive integer")
        for key, dist in rnd.items():
            _check_key(key, "random", laws)
            _check_random(key, dist)
            if "times" in dist:
                ref = rnd.get(str(dist["times"]))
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
        sc.check_name(data.get("name", "sweep"), "name")
        seed, keep_worst = data.get("seed", 0), data.get("keep_worst", 5)
        for key, v in (("seed", seed), ("keep_worst", keep_worst)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise SpecError(f"{key} = {v!r}: must be a whole number >= 0")
        keep = data.get("keep", [])
        if not isinstance(keep, list) or not all(type(i) is int for i in keep):
            raise SpecError(f"keep = {keep!r}: must be a list of run indices")
        spec = SweepSpec(
            name=str(data.get("name", "sweep")), base=sc.to_dict(base), seed=seed,
            set=dict(data.get("set", {})), grid={k: list(v) for k, v in data.get("grid", {}).items()},
            random=rnd, n_random=n, keep_worst=keep_worst, keep=tuple(keep),
        )
        # Every run must be a valid scenario: check them now (about 1 ms a run), not an hour in;
        # past FULL_CHECK runs the corners, the kept runs and FULL_CHECK runs spread evenly (a
        # run that still turns out invalid becomes a row that says so, and the sweep goes on).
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
        bad_keep = [i for i in spec.keep if not 0 <= i < spec.n_runs]
        if bad_keep:
            raise SpecError(f"keep = {list(spec.keep)}: run indices go from 0 to {spec.n_runs - 1}")
    except ScenarioError as exc:
        raise SpecError(f"{source}: {exc}") from None
    return spec


BUILTIN: dict[str, dict[str, Any]] = {
    # Small enough for validate: 18 runs of 20 s on one batch.
    "robustness": {
        "name": "robustness", "base": "paper-a", "seed": 0,
        "set": {"simulation.duration": 20.0, "simulation.integrator": "implicitfast"},
        "grid": {"contact.friction": [0.1, 0.2, 0.4], "robot.mass": [1.0, 4.0, 10.0]},
        "random": {"n": 2, "initial.rotation": {"dist": "uniform_so3"},
                   "initial.position": {"dist": "uniform", "low": [-4.0, -4.0], "high": [4.0, 4.0]}},
        "keep_worst": 3,
    },
    # For users: 1000 runs over contact, mass, model mismatch, gains and initial conditions.
    "robustness-large": {
        "name": "robustness-large", "base": "paper-a", "seed": 0,
        "set": {"simulation.duration": 30.0, "simulation.integrator": "implicitfast",
                # sensor noise at a tenth of the claims' tolerances (1 cm, 0.01 rad/s): the
                # verdicts then test robustness, not the noise floor
                "controller.rate": 100.0, "controller.noise_position": 0.001,
                "controller.noise_attitude": 0.001, "controller.noise_angular_velocity": 0.001},
        "grid": {"contact.friction": [0.1, 0.2, 0.3, 0.5, 1.0], "robot.mass": [1.0, 4.0, 10.0, 20.0]},
        "random": {
            "n": 50,
            "initial.rotation": {"dist": "uniform_so3"},
            "initial.position": {"dist": "uniform", "low": [-6.0, -6.0], "high": [6.0, 6.0]},
            "initial.angular_velocity": {"dist": "normal", "mean": [0.0, 0.0, 0.0], "std": [1.0, 1.0, 1.0]},
            # +-10 % on each believed moment, relative to the robot's own (J1 stays below J2)
            "controller.inertia": {"dist": "uniform", "low": [0.9, 0.9, 0.9], "high": [1.1, 1.1, 1.1],
                                   "times": "robot.inertia"},
            "controller.kp": {"dist": "loguniform", "low": 2.0, "high": 10.0},
            "controller.noise_seed": {"dist": "randint", "low": 0, "high": 2**31 - 1},
        },
        "keep_worst": 10,
    },
    # The line-of-sight law under contact, mismatch, a sampled noisy controller and torque
    # limits, and beside it los-slope believing the level floor tilted by up to 1 degree (an
    # IMU's levelling error; on a level floor with the right belief it is los, bit for bit):
    # 450 runs of 60 s (about two minutes on 2 cores). The los half is the first 225 runs, the
    # same draws as before the second law (its new draws come last).
    "los-robustness": {
        "name": "los-robustness", "base": "los-a", "seed": 0,
        "set": {"simulation.duration": 60.0, "simulation.integrator": "implicitfast",
                "controller.rate": 100.0, "controller.noise_position": 0.001,
                "controller.noise_attitude": 0.001, "controller.noise_angular_velocity": 0.001},
        "grid": {"controller.law": ["los", "los-slope"],
                 "contact.friction": [0.5, 1.0, 1.5], "robot.mass": [2.0, 4.0, 10.0]},
        "random": {
            "n": 25,
            "initial.rotation": {"dist": "uniform_so3"},
            "initial.position": {"dist": "uniform", "low": [-5.0, -5.0], "high": [5.0, 5.0]},
            "initial.angular_velocity": {"dist": "normal", "mean": [0.0, 0.0, 0.0], "std": [1.0, 1.0, 1.0]},
            # what the controller believes, within 10 % of the robot it drives
            "controller.mass": {"dist": "uniform", "low": 0.9, "high": 1.1, "times": "robot.mass"},
            "controller.inertia": {"dist": "uniform", "low": [0.9, 0.9, 0.9], "high": [1.1, 1.1, 1.1],
                                   "times": "robot.inertia"},
            "actuators.torque_limit": {"dist": "choice", "values": [20.0, 10.0, 5.0]},
            "controller.noise_seed": {"dist": "randint", "low": 0, "high": 2**31 - 1},
            # the floor los-slope believes (los reads no slope): up to 1 degree, any direction
            "controller.slope_deg": {"dist": "uniform", "low": 0.0, "high": 1.0},
            "controller.slope_azimuth_deg": {"dist": "uniform", "low": 0.0, "high": 360.0},
        },
        "keep_worst": 5,
    },
}


# Where do the laws hold on real ground? Slope x bumps x friction x law, from random starts within
# 5 m and random attitudes (the claims of the law: position and spin, and the line of sight for
# los), 60 s, implicitfast; 432 runs, about three minutes on 2 cores. Its report's "Why runs fail"
# says which claim each run misses, and whether it slipped: on a slope no law here can come to
# rest at its claimed end, and below tan(alpha) the ball cannot hold still at all. los-slope
# believes a slope it gets wrong: anything from level to 20 % steeper, its downhill direction
# up to 30 degrees off (the other laws read no slope); the report says what that costs.
BUILTIN["terrain"] = {
    "name": "terrain", "base": "paper-a", "seed": 0,
    "set": {"simulation.duration": 60.0, "simulation.integrator": "implicitfast"},
    "grid": {"ground.slope_deg": [0.0, 1.0, 2.0, 5.0], "ground.roughness_amplitude": [0.0, 0.02],
             "contact.friction": [0.05, 0.2, 1.0], "controller.law": ["paper", "los", "los-slope"]},
    "random": {"n": 6, "initial.rotation": {"dist": "uniform_so3"},
               "initial.position": {"dist": "uniform", "low": [-5.0, -5.0], "high": [5.0, 5.0]},
               "controller.slope_deg": {"dist": "uniform", "low": 0.0, "high": 1.2,
                                        "times": "ground.slope_deg"},
               "controller.slope_azimuth_deg": {"dist": "uniform", "low": -30.0, "high": 30.0}},
    "keep_worst": 3,
}


# Which wheels does the line-of-sight law need, from starts that hold momentum? Wheel inertia x
# top speed x motor torque, the law that budgets the start's momentum (los-momentum), from random
# starts within 5 m in four attitudes (upright, the paper's 45 degrees, on its side, upside down)
# spinning at up to 2 rad/s about Z_b and kicked at up to 0.3 rad/s across it (rolling at up to
# 0.17 m/s): 12 kinds of wheel, 16 runs of 150 s each, long enough to tell "converges" from "how
# fast" (the settling time is a column of its own; the claims are judged over the last 5 %).
# Each row says whether the closed-form bounds (checks/feasibility.py) allow its start; its report
# names the smallest wheels that meet the claims, within their limits, in at least 95 % of their
# feasible runs, and draws the feasible region.
_S2 = math.sqrt(0.5)
_ATTITUDES = [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[1, 0, 0], [0, _S2, -_S2], [0, _S2, _S2]],
              [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], [[1, 0, 0], [0, -1, 0], [0, 0, -1]]]
BUILTIN["wheel-sizing"] = {
    "name": "wheel-sizing", "base": "wheels-los-a", "seed": 0,
    "set": {"controller.law": "los-momentum", "simulation.duration": 150.0, "checks.tail_fraction": 0.05},
    "grid": {"wheels.inertia": [[0.003, 0.0015], [0.005, 0.0025], [0.008, 0.004]],
             "wheels.max_speed": [450.0, 600.0],
             "wheels.max_torque": [0.35, 0.5]},
    "random": {"n": 16, "initial.rotation": {"dist": "choice", "values": _ATTITUDES},
               "initial.position": {"dist": "uniform", "low": [-5.0, -5.0], "high": [5.0, 5.0]},
               "initial.angular_velocity": {"dist": "uniform", "low": [-0.3, -0.3, -2.0],
                                            "high": [0.3, 0.3, 2.0]}},
    "keep_worst": 3,
}


# What does the robot believe, and is it right? The built-in estimator (an IMU with the ICM-42688-P's
# noise, Mahony's filter, no-slip odometry, fixes from outside) under a gyro bias (none, or the
# datasheet's zero-rate tolerance, 0.5 deg/s on each axis, as imu-los-a) x position fixes (none, 1 Hz,
# 10 Hz; 1 cm of noise) x floor (plain, or the wet strip of patch-paper-a, friction 0.05, which the
# paths from these starts cross) x law (paper, los), from random starts 3.5-5.5 m out in random
# attitudes, each with its own sensor noise, 60 s at 200 Hz. Each row carries the claims as the robot
# believes them beside the truth's; the report counts false confidence: runs that believe their
# claims hold when, on the truth, they do not.
BUILTIN["sensing"] = {
    "name": "sensing", "base": "odometry-patch-paper-a", "seed": 0,
    "set": {"simulation.duration": 60.0, "simulation.integrator": "implicitfast", "sensing.fix_noise": 0.01},
    "grid": {"sensing.gyro_bias": [[0.0, 0.0, 0.0], [0.0087, -0.0087, 0.0087]],
             "sensing.fix_rate": [0.0, 1.0, 10.0],
             "ground.patches": [[], [[1.5, -4.0, 3.0, 4.0, 0.05]]],
             "controller.law": ["paper", "los"]},
    "random": {"n": 4, "initial.rotation": {"dist": "uniform_so3"},
               "initial.position": {"dist": "uniform", "low": [3.5, -3.0], "high": [5.5, 3.0]},
               "sensing.seed": {"dist": "randint", "low": 0, "high": 2**31 - 1}},
    "keep_worst": 3,
}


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
