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
from . import workers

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


def _work(run: Run, path: Path) -> dict[str, Any]:
    """Simulate one run and store it at ``path``: what its record needs (a worker process's job;
    the same in-process when validate runs serially)."""
    t0 = time.perf_counter()
    got: dict[str, Any] = {"status": "ok"}
    try:
        tr = _simulate(run)
        tr.save(path)
        if "mu_required" in tr.extras:
            got["mu_required_max"] = float(tr.extras["mu_required"].max())
    except SimulationError as exc:
        got.update(status="failed", error=str(exc), kind=type(exc).__name__)
        if exc.partial is not None and len(exc.partial):
            exc.partial.save(path)
            got["partial"] = True
    got["wall_time_s"] = time.perf_counter() - t0
    return got


def _pool(jobs: int) -> Any:
    """A process pool of ``jobs`` workers, or None to run in this process (jobs = 1). Workers
    are spawned (not forked: MuJoCo's and numba's threads do not survive a fork); each compiles
    the laws it meets once."""
    if jobs <= 1:
        return None
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))


def workers_for(jobs: int, tasks: int, log: Callable[[str], None]) -> int:
    """The worker processes for ``tasks`` runs at ``jobs`` at a time: at most the runs and the
    CPUs (:func:`.workers.capped`), and 1 (in this process, with a note) when the main script
    calls validate outside its ``__main__`` guard (:func:`.workers.unguarded_call`)."""
    n = workers.capped(jobs, tasks)
    if n > 1:
        where = workers.unguarded_call()
        if where is not None:
            log(workers.NOTE.format(where=where, jobs=n))
            return 1
    return n


def execute(
    scenarios: list[Scenario], out: Path, options: Options, *, log: Callable[[str], None] = print,
    jobs: int | None = None,
) -> dict[str, Any]:
    """Run everything, store it under ``out``; returns the manifest (also written).

    ``jobs``: runs simulated at once, each in its own process (default: the CPUs this process
    may use; 1: one after another, in this process; never more processes than runs or CPUs:
    :func:`workers_for`). Every run is deterministic, so the
    stored runs and the manifest are the same whatever ``jobs`` (the manifest lists the runs in
    plan order; only the timings differ).
    """
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    jobs = available_cpus() if jobs is None else jobs
    runs = plan(scenarios, options)
    order = {r.key: i for i, r in enumerate(runs)}
    total = len(runs) + 2 * len(scenarios)  # the friction bracket, planned once mu_required is known
    records: dict[str, dict[str, Any]] = {}
    done = 0
    previous = _previous_runs(out)  # an interrupted (or earlier) validate's runs, reused if the same
    head = {"scenarios": [sc.to_dict(s) for s in scenarios],
            "options": {k: getattr(options, k) for k in Options.__dataclass_fields__},
            "laws": registry.sources_of(s.law for s in scenarios)}  # what the report reads back

    def listed() -> list[dict[str, Any]]:
        return sorted(records.values(), key=lambda r: order.get(r["key"], len(order)))

    def finish(run: Run, rec: dict[str, Any], line: str) -> None:
        """Record a run (atomically, as we go: an interruption keeps it) and say so."""
        nonlocal done
        done += 1
        records[run.key] = rec
        write_json(out / MANIFEST, {**head, "complete": False, "runs": listed()})
        log(f"[{done:2d}/{total}] {run.key:38s} {line}")

    def reused(run: Run) -> dict[str, Any] | None:
        """The record of a stored run that is this very run, else None (to compute)."""
        old = previous.get(run.key)
        if old is None or old.get("digest") != _digest(run):
            return None
        if old.get("status") == "ok":
            try:  # missing or truncated by an interruption: compute it again
                tr = Trajectory.load(out / old["file"])
            except Exception:  # noqa: BLE001
                return None
            if "mu_required" in tr.extras:
                old = {**old, "mu_required_max": float(tr.extras["mu_required"].max())}
            return old
        return old if old.get("kind") == "DivergenceError" else None  # the same run fails alike

    def record(run: Run, got: dict[str, Any]) -> dict[str, Any]:
        path = out / "runs" / f"{run.key}.npz"
        return {"key": run.key, "group": run.group, "scenario": run.scenario.name, "model": run.model,
                "params": run.params, "digest": _digest(run), **got, "file": str(path.relative_to(out))}

    n_workers = workers_for(jobs, total, log)
    pool = _pool(n_workers)
    try:
        todo = list(runs)
        futures: dict[Any, Run] = {}
        while todo or futures:
            while todo:  # every run that is not stored yet goes to the pool at once
                run = todo.pop(0)
                old = reused(run)
                if old is not None:
                    finish(run, old, f"reused ({old.get('status', 'ok')})")
                    followed = old.get("mu_required_max")
                elif pool is None:
                    got = record(run, _work(run, out / "runs" / f"{run.key}.npz"))
                    _say(finish, run, got)
                    followed = got.get("mu_required_max")
                else:
                    futures[pool.submit(_work, run, out / "runs" / f"{run.key}.npz")] = run
                    continue
                _follow(run, followed, scenarios, options, todo, order)
            if futures:
                from concurrent.futures import FIRST_COMPLETED, wait

                finished, _ = wait(list(futures), return_when=FIRST_COMPLETED)
                for fut in finished:
                    run = futures.pop(fut)
                    got = record(run, fut.result())
                    _say(finish, run, got)
                    _follow(run, got.get("mu_required_max"), scenarios, options, todo, order)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    for rec in records.values():
        rec.pop("mu_required_max", None)  # the bracket's input, not part of the record
    checks = {}
    for s in scenarios:
        t0 = time.perf_counter()
        checks[s.name] = [c.as_dict() for c in contact_checks.run_all(s)]
        log(f"        {s.name}: closed-form contact checks {time.perf_counter() - t0:5.1f} s")
    manifest = {**head, "complete": True, "runs": listed(), "contact_checks": checks,
                "wall_time_s": time.perf_counter() - start, "jobs": n_workers}
    write_json(out / MANIFEST, manifest)
    return manifest


def _say(finish: Callable[..., None], run: Run, got: dict[str, Any]) -> None:
    status = "" if got["status"] == "ok" else "  FAILED: " + got["error"]
    finish(run, got, f"{got['wall_time_s']:5.1f} s{status}")


def _follow(run: Run, mu_required_max: float | None, scenarios: list[Scenario], options: Options,
            todo: list[Run], order: dict[str, int]) -> None:
    """After a scenario's main rolling run, its friction bracket (which needs its mu_required),
    listed after every planned run in the scenarios' order, whenever it is computed."""
    if run.group != "main" or run.model != "rolling" or mu_required_max is None:
        return
    i = next(k for k, x in enumerate(scenarios) if x.name == run.scenario.name)
    base = max((v for k, v in order.items() if "/friction/" not in k), default=-1) + 1
    for j, fr in enumerate(friction_runs(scenarios[i], mu_required_max, options)):
        order[fr.key] = base + len(options.friction_bracket) * i + j
        todo.append(fr)


def available_cpus() -> int:
    """How many runs validate makes at once by default: ``SPHEREBOT_JOBS`` when set (e.g. 1 in
    a test suite that is itself parallel), else the CPUs this process may run on."""
    import os

    env = os.environ.get("SPHEREBOT_JOBS", "").strip()
    if env:
        if not env.isdigit() or int(env) < 1:
            from ..errors import UsageError

            raise UsageError(f"SPHEREBOT_JOBS={env!r}: must be a whole number >= 1 (1: one run at a time)")
        return int(env)
    return workers.cpus()


def _digest(run: Run) -> str:
    """What decides a run's result: its scenario, model, the code of its law and of its estimator
    (a user's), the bytes of every data file it reads (a height field) and the versions (the
    package's own source included) that compute it."""
    from ..sensing import plugin

    v = versions()
    data = json.dumps({"scenario": sc.to_dict(run.scenario), "model": run.model,
                       "law": run.scenario.law.fingerprint, "estimator": plugin.of(run.scenario).fingerprint,
                       "files": files_digest(run.scenario),
                       "versions": {k: v[k] for k in PINNED}},
                      sort_keys=True, default=str)
    return hashlib.sha256(data.encode()).hexdigest()[:16]


def files_digest(s: Scenario) -> dict[str, str]:
    """The SHA-256 of each data file the scenario reads, by path (:attr:`Ground.files`)."""
    from .. import heightfield

    return {path: heightfield.file_digest(path) for path in s.ground.files}


def _previous_runs(out: Path) -> dict[str, dict[str, Any]]:
    """The run records of a manifest already in ``out`` (complete or interrupted), by key."""
    try:
        manifest = json.loads((out / MANIFEST).read_text())
        return {r["key"]: r for r in manifest.get("runs", []) if "digest" in r}
    except (OSError, ValueError, KeyError, TypeError):
        return {}
