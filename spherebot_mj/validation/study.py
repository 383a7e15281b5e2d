"""``validate``: plan and run every simulation the comparison report needs.

Data flows one way: :func:`plan` lists the runs (main runs of each scenario on the
three models, a friction bracket, a mass study, a timestep/integrator study),
:func:`execute` runs them and stores each trajectory under ``DIR/runs/`` with a
manifest (``DIR/manifest.json``) and the closed-form contact checks; the analysis
and the report then read only what is on disk, so ``spherebot-mj report DIR``
rebuilds the same report without simulating.
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import scenario as sc
from ..checks import contact as contact_checks
from ..control import registry
from ..errors import ScenarioError, SimulationError, SpherebotWarning
from ..scenario import Scenario
from ..sim import run as sim_run
from ..sim.run import MODELS
from ..sim.trajectory import Trajectory, versions, write_json

MANIFEST = "manifest.json"
# what a stored result depends on, of versions(): reuse a run only if all of them are the same
PINNED = ("spherebot_mj", "spherebot_mj_source", "mujoco", "numpy", "scipy")


@dataclass(frozen=True)
class Options:
    """How much to study. The default fits in about a minute on 2 cores."""

    masses: tuple[float, ...] = (0.01, 0.1, 1.0, 4.0, 10.0)
    timesteps: tuple[float, ...] = (0.002, 0.001, 0.0005)
    integrators: tuple[str, ...] = ("euler", "implicitfast", "rk4")
    studies_on_all: bool = False  # mass and numerics studies on every scenario, not the first
    friction_bracket: tuple[float, float] = (0.9, 1.1)  # x the predicted mu_min
    require: tuple[str, ...] | None = None  # overrides each scenario's checks.required

    @classmethod
    def full(cls, **kw: Any) -> Options:
        """The enlarged studies of ``validate --full``."""
        return cls(
            masses=(0.001, 0.01, 0.03, 0.1, 0.3, 1.0, 4.0, 10.0, 30.0),
            timesteps=(0.005, 0.002, 0.001, 0.0005, 0.00025),  # each divides the 10 ms samples
            integrators=("euler", "implicitfast", "implicit", "rk4"),
            studies_on_all=True, **kw,
        )


@dataclass
class Run:
    key: str  # "paper-a/main/mujoco": also the file runs/<key>.npz
    group: str  # main | friction | mass | numerics
    scenario: Scenario
    model: str
    params: dict[str, Any] = field(default_factory=dict)


def _quiet_replace(s: Scenario, **changes: Any) -> Scenario:
    with warnings.catch_warnings():  # the small-mass study is meant to go below the bound
        warnings.simplefilter("ignore", SpherebotWarning)
        return s.replace(**changes)


def plan(scenarios: list[Scenario], options: Options) -> list[Run]:
    """Every run, in order. The friction bracket is planned after the main runs (it needs them)."""
    runs: list[Run] = []
    for i, s in enumerate(scenarios):
        n = s.name
        for m in MODELS:
            runs.append(Run(f"{n}/main/{m}", "main", s, m))
        if i > 0 and not options.studies_on_all:
            continue
        for mass in options.masses:
            if mass == s.robot.mass:
                continue  # the main runs are this point of the study
            try:
                ms = _quiet_replace(s, **{"robot.mass": mass})
            except ScenarioError:  # e.g. lighter than its own wheels
                continue
            for m in MODELS:
                runs.append(Run(f"{n}/mass/{mass:g}/{m}", "mass", ms, m, {"mass": mass}))
        for integ in options.integrators:
            for dt in options.timesteps:
                if (integ, dt) == (s.simulation.integrator, s.simulation.timestep):
                    continue
                if round(1.0 / (s.simulation.sample_rate * dt), 6) % 1:
                    continue  # the sample grid must be a whole number of steps
                rate = s.controller.rate
                if rate is not None and (rate * dt > 1 + 1e-9 or round(1.0 / (rate * dt), 6) % 1):
                    continue  # and so must the controller's updates
                try:
                    ns = s.replace(**{"simulation.integrator": integ, "simulation.timestep": dt})
                except ScenarioError:  # e.g. implicitfast with wheels (it drops their gyroscopic terms)
                    continue
                runs.append(Run(f"{n}/numerics/{integ}-{dt:g}/mujoco", "numerics", ns, "mujoco",
                                {"integrator": integ, "timestep": dt}))
    return runs


def friction_runs(s: Scenario, mu_required: float, options: Options) -> list[Run]:
    """MuJoCo runs just below and above the rolling model's predicted minimum friction."""
    out = []
    for factor in options.friction_bracket:
        mu = max(factor * mu_required, 1e-6)
        fs = s.replace(**{"contact.friction": mu})
        out.append(Run(f"{s.name}/friction/{factor:g}/mujoco", "friction", fs, "mujoco",
                       {"factor": factor, "friction": mu}))
    return out


def _simulate(run: Run) -> Any:
    return sim_run.simulate(run.scenario, run.model)


def execute(
    scenarios: list[Scenario], out: Path, options: Options, *, log: Callable[[str], None] = print
) -> dict[str, Any]:
    """Run everything, store it under ``out``; returns the manifest (also written)."""
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    runs = plan(scenarios, options)
    extra = 2 * len(scenarios)  # friction bracket, planned once mu_required is known
    total = len(runs) + extra
    records: list[dict[str, Any]] = []
    done = 0
    previous = _previous_runs(out)  # an interrupted (or earlier) validate's runs, reused if the same
    head = {"scenarios": [sc.to_dict(s) for s in scenarios],
            "options": {k: getattr(options, k) for k in Options.__dataclass_fields__},
            "laws": registry.sources_of(s.law for s in scenarios)}  # what the report reads back

    def do(run: Run) -> Any:
        nonlocal done
        done += 1
        t0 = time.perf_counter()
        rec: dict[str, Any] = {"key": run.key, "group": run.group, "scenario": run.scenario.name,
                               "model": run.model, "params": run.params, "status": "ok",
                               "digest": _digest(run)}
        path = out / "runs" / f"{run.key}.npz"
        old = previous.get(run.key)
        tr = _reuse(old, rec, out)
        failed_alike = old is not None and old.get("kind") == "DivergenceError"  # not the hook's state
        if (old is not None and old.get("digest") == rec["digest"]
                and (tr is not None or (old["status"] != "ok" and failed_alike))):
            records.append(old)
            write_json(out / MANIFEST, {**head, "complete": False, "runs": records})
            log(f"[{done:2d}/{total}] {run.key:38s} reused ({old.get('status', 'ok')})")
            return tr
        try:
            tr = _simulate(run)
            tr.save(path)
        except SimulationError as exc:
            rec.update(status="failed", error=str(exc), kind=type(exc).__name__)
            if exc.partial is not None and len(exc.partial):
                exc.partial.save(path)
                rec["partial"] = True
        rec["file"] = str(path.relative_to(out))
        rec["wall_time_s"] = time.perf_counter() - t0
        records.append(rec)
        write_json(out / MANIFEST, {**head, "complete": False, "runs": records})  # atomically, as we go
        status = "" if rec["status"] == "ok" else "  FAILED: " + rec["error"]
        log(f"[{done:2d}/{total}] {run.key:38s} {rec['wall_time_s']:5.1f} s{status}")
        return tr

    main_rolling: dict[str, Any] = {}
    for run in runs:
        tr = do(run)
        if run.group == "main" and run.model == "rolling" and tr is not None:
            main_rolling[run.scenario.name] = tr
    for s in scenarios:
        tr = main_rolling.get(s.name)
        if tr is not None:
            for run in friction_runs(s, float(tr.extras["mu_required"].max()), options):
                do(run)
    checks = {}
    for s in scenarios:
        t0 = time.perf_counter()
        checks[s.name] = [c.as_dict() for c in contact_checks.run_all(s)]
        log(f"        {s.name}: closed-form contact checks {time.perf_counter() - t0:5.1f} s")
    manifest = {**head, "complete": True, "runs": records, "contact_checks": checks,
                "wall_time_s": time.perf_counter() - start}
    write_json(out / MANIFEST, manifest)
    return manifest


def _digest(run: Run) -> str:
    """What decides a run's result: its scenario, model, the code of its law and the versions
    (the package's own source included) that compute it."""
    v = versions()
    data = json.dumps({"scenario": sc.to_dict(run.scenario), "model": run.model,
                       "law": run.scenario.law.fingerprint,
                       "versions": {k: v[k] for k in PINNED}},
                      sort_keys=True, default=str)
    return hashlib.sha256(data.encode()).hexdigest()[:16]


def _previous_runs(out: Path) -> dict[str, dict[str, Any]]:
    """The run records of a manifest already in ``out`` (complete or interrupted), by key."""
    try:
        manifest = json.loads((out / MANIFEST).read_text())
        return {r["key"]: r for r in manifest.get("runs", []) if "digest" in r}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def _reuse(old: dict[str, Any] | None, rec: dict[str, Any], out: Path) -> Any:
    """The stored trajectory of ``old`` when it is this very run and it ran to the end, else
    None (a run that failed is reused as its record: the same run fails the same way)."""
    if old is None or old.get("digest") != rec["digest"] or old.get("status") != "ok":
        return None
    try:
        return Trajectory.load(out / old["file"])
    except Exception:  # noqa: BLE001 - missing or truncated by the interruption: compute it again
        return None
