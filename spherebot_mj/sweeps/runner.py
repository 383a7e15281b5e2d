"""Run a sweep: chunks of runs through the batched engine, locally or on a Dask cluster.

Safe to interrupt: each chunk's rows are written atomically (temporary file, fsync,
rename) as ``DIR/chunks/chunk-NNNNNN.json`` with the spec's digest; a restart with
the same spec and folder computes only the chunks that are missing or unreadable,
and a different spec is refused unless ``overwrite``. The final table
``DIR/results.csv`` is merged chunk by chunk (memory does not grow with the sweep).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import shutil
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .. import ground
from ..actuation import wheels
from ..checks import artefacts, claims, feasibility, metrics
from ..checks import wheels as wheel_checks
from ..control import registry
from ..errors import SpherebotError
from ..sim.trajectory import _atomic_write, write_json
from . import belief
from .plan import SweepSpec

CHUNK_SIZE = 32
SPEC_FILE = "spec.json"
ENGINES = ("mujoco", "mjx")  # C MuJoCo (mujoco.batch) or MuJoCo XLA (JAX)
MJX_CHUNK_SIZE = 1024  # an accelerator wants many robots per batch
C_ENGINE = {"name": "mujoco", "precision": "float64", "device": "cpu (mujoco.batch threads)"}


class SweepError(SpherebotError):
    """A sweep cannot start or continue (e.g. a folder holding another spec's results)."""


def _flat(key: str, value: Any) -> dict[str, Any]:
    if isinstance(value, (list, tuple)):
        out: dict[str, Any] = {}
        for i, v in enumerate(value):
            out.update(_flat(f"{key}[{i}]", v))
        return out
    return {key: value}


def _nanmax(a: np.ndarray) -> float | None:
    return float(np.nanmax(a)) if np.isfinite(a).any() else None


def rows_for(spec: SweepSpec, results: Any, order: list[int], scenarios: list[Any]) -> list[dict]:
    """Table rows from engine results (``order``: the run indices, in result order).

    Claims are judged as ``validate`` judges them: the largest error over the tail
    of the run against the scenario's ``[checks]`` tolerances; ``claims_hold`` means every
    claim the run's law guarantees holds, and ``converged`` that they hold in a run that is a
    result, as ``validate`` requires too: ``excluded`` says why a run whose claims hold is none
    (its contact an artefact, :mod:`~spherebot_mj.checks.artefacts`; with wheels, a motor at its
    limit in more than half of the last quarter, or a wheel past 95 % of its no-load speed,
    :mod:`~spherebot_mj.checks.wheels`).
    """
    rows = []
    for j, (index, s) in enumerate(zip(order, scenarios)):
        ch = s.checks
        t = results.t
        after = t >= min(ch.settle_time, t[-1])
        pe, se, lt = results.position_error[j], results.spin_error[j], results.los_tilt_deg[j]
        slip = results.slip_speed[j]  # NaN where the ball is off the floor
        reason = results.diverged[j]
        ok = reason is None
        law_failed = bool(results.law_failed[j])
        loss, airborne = metrics.contact_loss(t, np.isnan(slip), s.contact.solref[0])
        pos_holds = ok and claims.judge(t, pe, ch.position_tolerance, ch)[0]
        spin_holds = ok and claims.judge(t, se, ch.spin_tolerance, ch)[0]
        los_holds = ok and claims.judge(t, claims.los_error(lt, s.los_direction), ch.los_tolerance_deg, ch)[0]
        settle = metrics.settle_time_of(t, pe, se, ch) if ok else None
        claims_hold = all({"position": pos_holds, "spin": spin_holds,
                           "line_of_sight": los_holds}[c] for c in s.law.guarantees)
        contact = _contact_columns(results, j, s, ok)
        wheel = _wheel_columns(results, j, ok)
        excluded = _exclusions(contact, wheel) if ok else []
        R0 = np.array(s.initial.rotation)
        row: dict[str, Any] = {"run": index}
        for key, value in spec.parameters(index).items():
            row.update(_flat(key, value))
        row.update({
            "initial_los_tilt_deg": float(np.degrees(np.arccos(np.clip(R0[2, 2], -1, 1)))),
            "initial_distance": float(np.hypot(*s.initial.position)),
            "final_position_error": float(pe[-1]) if ok else None,
            "final_los_tilt_deg": float(lt[-1]) if ok else None,
            "final_spin_error": float(se[-1]) if ok else None, "settling_time": settle,
            "position_holds": pos_holds, "spin_holds": spin_holds,
            "line_of_sight_holds": los_holds,
            # what the law guarantees: position and spin (paper), and line of sight (los), in a
            # run that is a result (not excluded)
            "claims_hold": claims_hold, "converged": claims_hold and not excluded,
            "excluded": "; ".join(excluded),
            "max_slip_speed": _nanmax(slip[after]) if ok else None,
            "max_friction_utilization": _nanmax(results.friction_utilization[j]) if ok else None,
            "longest_contact_loss_s": loss if ok else None,
            "airborne": bool(ok and airborne),
            "slip_free": bool(ok and not airborne and np.isfinite(slip[after]).any()
                              and np.nanmax(slip[after]) <= ch.slip_tolerance),
            "diverged": not ok and not law_failed, "law_failed": law_failed,
            "diverged_reason": reason or "",
            **contact, **wheel, **_feasibility_columns(s),
            "wall_time_s": results.wall_time_s / len(order),
        })
        row.update(belief.columns(s, results, j, ok, converged=row["converged"]))  # estimated runs only
        rows.append(row)
    return rows


WHEEL_COLUMNS = ("peak_wheel_speed", "peak_speed_fraction", "saturated_fraction", "saturated_tail_fraction",
                 "peak_motor_torque", "mechanical_work", "electrical_energy", "peak_electrical_power")
EXCLUSIONS = {  # a row's excluded reasons, as the report counts them
    "contact": "a contact artefact",
    "saturation": "a motor at its limit in more than half of the last quarter",
    "speed": "a wheel past 95 % of its no-load speed",
}


def _wheel_columns(results: Any, j: int, ok: bool) -> dict[str, Any]:
    """A wheeled robot's columns (checks/wheels.py's formulas): peaks, time at a limit, energy,
    ``wheels_within_limits`` and ``saturation_holds`` (the single run's verdicts); none for body
    torques."""
    if not results.wheels:
        return {}
    w = results.wheels[j]
    row = {k: (w.get(k) if ok else None) for k in WHEEL_COLUMNS}
    frac, tail = w["peak_speed_fraction"], w.get("saturated_tail_fraction")
    row["wheels_within_limits"] = bool(ok and frac is not None and frac <= wheels.NEAR_NO_LOAD)
    row["saturation_holds"] = bool(ok and tail is not None and tail <= wheel_checks.SATURATED_TAIL)
    return row


def _contact_columns(results: Any, j: int, s: Any, ok: bool) -> dict[str, Any]:
    """The contact-artefact verdict of a row (:func:`spherebot_mj.checks.artefacts.judge`, as a
    single MuJoCo run's): ``contact_physical``, ``artefact_reason``, the deepest penetration over
    the radius and the largest push over the weight; none from an engine without them."""
    if getattr(results, "penetration", None) is None or results.normal_force_over_weight is None:
        return {}
    if not ok:
        return {"contact_physical": False, "artefact_reason": "", "max_penetration_over_radius": None,
                "max_normal_force_over_weight": None}
    weight = s.robot.mass * s.simulation.gravity
    a = artefacts.judge(s, t=results.t, penetration=results.penetration[j],
                        normal_force=results.normal_force_over_weight[j] * weight, xy=None,
                        lost=np.isnan(results.slip_speed[j]))
    return {"contact_physical": not a["artefact"], "artefact_reason": "; ".join(a["reasons"]),
            "max_penetration_over_radius": a["max_penetration_over_radius"],
            "max_normal_force_over_weight": a["max_normal_force_over_weight"]}


def _exclusions(contact: dict[str, Any], wheel: dict[str, Any]) -> list[str]:
    """Why a run that ran is no result (:data:`EXCLUSIONS`' texts), [] when it is one."""
    out = []
    if contact and not contact["contact_physical"]:
        out.append(EXCLUSIONS["contact"])
    if wheel and not wheel["saturation_holds"]:
        out.append(EXCLUSIONS["saturation"])
    if wheel and not wheel["wheels_within_limits"]:
        out.append(EXCLUSIONS["speed"])
    return out


def _feasibility_columns(s: Any) -> dict[str, Any]:
    """A wheeled robot's start against the closed-form bounds (checks/feasibility.py), known
    before the run: ``feasible``, its horizontal momentum about the contact point
    ``momentum_horizontal`` (N m s) and the most the wheels hold so, ``horizontal_limit`` (N m s;
    NaN where no closed form applies); none where the bounds do not apply."""
    f = feasibility.assess(s, "mujoco")
    if f is None:
        return {}
    return {"feasible": f.feasible, "momentum_horizontal": f.horizontal,
            "horizontal_limit": f.horizontal_limit if f.horizontal_limit is not None else float("nan")}


def _invalid_row(spec: SweepSpec, index: int, reason: str) -> dict[str, Any]:
    row: dict[str, Any] = {"run": index}
    try:
        for key, value in spec.parameters(index).items():
            row.update(_flat(key, value))
    except Exception:  # noqa: BLE001 - the parameters themselves could not be drawn
        pass
    row.update({k: None for k in ("initial_los_tilt_deg", "initial_distance", "final_position_error",
                                  "final_los_tilt_deg", "final_spin_error", "settling_time",
                                  "max_slip_speed", "max_friction_utilization")})
    row.update({"position_holds": False, "spin_holds": False, "line_of_sight_holds": False,
                "longest_contact_loss_s": None, "claims_hold": False,
                "converged": False, "excluded": "", "airborne": False, "slip_free": False, "diverged": True,
                "law_failed": False,
                "diverged_reason": f"not a valid scenario: {reason}", "wall_time_s": 0.0})
    return row


def run_chunk(spec_data: dict[str, Any], start: int, stop: int, nthread: int = 0,
              engine_name: str = "mujoco", precision: str = "float32",
              laws: dict[str, str] | None = None) -> list[dict]:
    """Rows of runs ``start..stop``: one batch per structure kind, on the C engine
    (``"mujoco"``) or MJX (``"mjx"``, in ``precision``). Pure: for local or Dask use.
    ``laws``: the user laws' sources (spec -> source) the sweep started with, which every
    run uses (a Dask worker needs neither the files nor the same paths)."""
    from ..sim import engine

    spec = SweepSpec(**{**spec_data, "keep": tuple(spec_data["keep"])})
    scenarios, rows = {}, []
    with registry.pinned(laws):
        for i in range(start, stop):
            try:
                scenarios[i] = spec.scenario(i)
            except SpherebotError as exc:  # a draw that makes no valid robot: a row that says so
                rows.append(_invalid_row(spec, i, str(exc)))
    groups: dict[tuple, list[int]] = {}
    for i, s in scenarios.items():
        groups.setdefault(engine.structure_key(s), []).append(i)
    for order in groups.values():
        batch = [scenarios[i] for i in order]
        if engine_name == "mjx":
            from ..sim import mjx_engine

            result = mjx_engine.simulate_batch(batch, precision=precision)
            device = mjx_engine.device()  # where this chunk ran (a Dask worker's own device)
            rows += [{**r, "device": device} for r in rows_for(spec, result, order, batch)]
        else:
            rows += rows_for(spec, engine.simulate_batch(batch, nthread=nthread), order, batch)
    return sorted(rows, key=lambda r: r["run"])


def chunks(spec: SweepSpec, size: int) -> list[tuple[int, int, int]]:
    n = spec.n_runs
    return [(c, c * size, min(n, (c + 1) * size)) for c in range(math.ceil(n / size))]


def _chunk_path(out: Path, c: int) -> Path:
    return out / "chunks" / f"chunk-{c:06d}.json"


def read_chunk(out: Path, c: int, digest: str, expected: int) -> list[dict] | None:
    """The rows of a finished chunk, or None if missing, partial, corrupt or of another spec."""
    path = _chunk_path(out, c)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("digest") != digest or len(data.get("rows", [])) != expected:
        return None
    return data["rows"]


def engine_info(engine_name: str = "mujoco", precision: str = "float32") -> dict[str, str]:
    """What computes the rows: the engine, and for MJX its precision and JAX device."""
    if engine_name not in ENGINES:
        raise SweepError(f"engine {engine_name!r}: engines are {', '.join(ENGINES)}")
    if engine_name == "mujoco":
        return dict(C_ENGINE)
    from ..sim import mjx_engine

    if precision not in mjx_engine.PRECISIONS:
        raise SweepError(f"precision {precision!r}: choose {' or '.join(mjx_engine.PRECISIONS)}")
    return {"name": "mjx", "precision": precision, "device": mjx_engine.device()}


def run_digest(spec: SweepSpec, engine: dict[str, str] | None = None) -> str:
    """The digest rows are stored under: the spec's, and for MJX its precision too (rows of
    two engines are never mixed in one table)."""
    if engine is None or engine["name"] == "mujoco":
        return spec.digest()
    import hashlib

    return hashlib.sha256(f"{spec.digest()}/{engine['name']}/{engine['precision']}".encode()).hexdigest()[:16]


def prepare(spec: SweepSpec, out: Path, *, overwrite: bool = False, chunk_size: int = CHUNK_SIZE,
            engine: dict[str, str] | None = None) -> int:
    """Claim ``out`` for ``spec`` (computed by ``engine``, default the C engine); returns
    the chunk size in force (a resumed sweep keeps its own)."""
    meta_path = out / SPEC_FILE
    digest = run_digest(spec, engine)
    if meta_path.exists():
        try:
            meta = json.loads(meta_path.read_text())
        except ValueError:
            meta = {}
        was = meta.get("engine", C_ENGINE)  # folders older than the engine choice: C MuJoCo
        now_engine = engine or C_ENGINE
        if (meta.get("digest") != digest and meta.get("spec_digest", meta.get("digest")) == spec.digest()
                and (was.get("name"), was.get("precision")) != (now_engine["name"], now_engine["precision"])
                and not overwrite):
            raise SweepError(f"{out} holds rows of engine {was.get('name')} ({was.get('precision')}), "
                             f"not {now_engine['name']} ({now_engine['precision']}): use another --out, "
                             "or --overwrite to recompute them here")
        if meta.get("digest") != digest:
            if not overwrite:
                now = _versions(engine)
                then = meta.get("versions", {})
                same_spec = meta.get("spec", {}).get("base") == dataclasses.asdict(spec)["base"]
                if then and then != now and same_spec:
                    changed = ", ".join(f"{k} {then.get(k, '?')} -> {now[k]}" for k in now
                                        if then.get(k) != now[k])
                    raise SweepError(f"{out} holds rows computed with other versions ({changed}): rerun "
                                     "with --overwrite to recompute them all here, or resume under the "
                                     "old versions")
                files = {p: ground.file_digest(p) for p in spec.files()}
                edited = [p for p, d in meta.get("files", {}).items() if files.get(p, d) != d]
                if edited and same_spec:
                    raise SweepError(f"{out} holds rows computed from another version of {edited[0]} (the "
                                     "file has changed since): rerun with --overwrite to recompute them")
                raise SweepError(
                    f"{out} holds results of another sweep spec ({meta.get('name', '?')}, digest "
                    f"{meta.get('digest', '?')}): use another --out, or --overwrite to discard them"
                )
            shutil.rmtree(out / "chunks", ignore_errors=True)
            for f in ("results.csv",):
                (out / f).unlink(missing_ok=True)
        else:
            return int(meta.get("chunk_size", chunk_size))
    out.mkdir(parents=True, exist_ok=True)
    (out / "chunks").mkdir(exist_ok=True)
    write_json(meta_path, {"name": spec.name, "digest": digest, "spec_digest": spec.digest(),
                           "files": {p: ground.file_digest(p) for p in spec.files()},
                           "n_runs": spec.n_runs, "chunk_size": chunk_size, "versions": _versions(engine),
                           "environment": _environment(),
                           "engine": engine or engine_info(), "spec": dataclasses.asdict(spec),
                           "laws": registry.sources_of(spec.laws())})
    return chunk_size


def _environment() -> dict[str, Any]:
    """Recorded, not compared: the lock file the environment was installed from, and Python."""
    from ..sim.trajectory import versions

    v = versions()
    return {k: v[k] for k in ("uv_lock", "uv_lock_matches", "python", "spherebot_mj_source")}


def _versions(engine: dict[str, str] | None = None) -> dict[str, str]:
    """The versions rows depend on: the package, MuJoCo, numpy, and for MJX jax and mujoco-mjx."""
    from ..sim.trajectory import versions

    v = versions()
    out = {k: v[k] for k in ("spherebot_mj", "mujoco", "numpy")}
    if engine is not None and engine.get("name") == "mjx":
        from importlib import metadata

        for dist in ("jax", "mujoco-mjx"):
            try:
                out[dist] = metadata.version(dist)
            except metadata.PackageNotFoundError:
                out[dist] = "?"
    return out


def _write_chunk(out: Path, c: int, digest: str, rows: list[dict]) -> None:
    text = json.dumps({"digest": digest, "chunk": c, "rows": rows})
    _atomic_write(_chunk_path(out, c), lambda f: f.write(text.encode()))


def _local(spec_data, todo, nthread, eng, laws) -> Iterator[tuple[int, list[dict]]]:  # type: ignore[no-untyped-def]
    for c, a, b in todo:
        yield c, run_chunk(spec_data, a, b, nthread, eng["name"], eng["precision"], laws)


def _dask(spec_data, todo, nthread, address, eng, laws) -> Iterator[tuple[int, list[dict]]]:  # type: ignore[no-untyped-def]
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise SweepError("--scheduler needs dask.distributed: pip install 'spherebot-mj[dask]'") from None
    try:
        client = Client(address, timeout="20s")
    except OSError as exc:
        raise SweepError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    with client:
        futures = {client.submit(run_chunk, spec_data, a, b, nthread, eng["name"], eng["precision"], laws,
                                 pure=False, retries=3,
                                 key=f"spherebot-chunk-{spec_data['name']}-{c}-{os.getpid()}"): c
                   for c, a, b in todo}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()


def run(
    spec: SweepSpec, out: Path, *, nthread: int = 0, scheduler: str | None = None,
    overwrite: bool = False, chunk_size: int = CHUNK_SIZE,
    progress: Callable[[int, int], None] | None = None, engine: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Compute what is missing in ``out`` (on ``engine``: :func:`engine_info`), then merge
    the table. Returns a summary."""
    start = time.perf_counter()
    eng = engine or engine_info()
    size = prepare(spec, out, overwrite=overwrite, chunk_size=chunk_size, engine=eng)
    digest = run_digest(spec, eng)
    laws = registry.sources_of(spec.laws())  # the code the digest describes, for every chunk
    plan = chunks(spec, size)
    todo = [(c, a, b) for c, a, b in plan if read_chunk(out, c, digest, b - a) is None]
    done_runs = spec.n_runs - sum(b - a for _, a, b in todo)
    if progress is not None:
        progress(done_runs, spec.n_runs)
    spec_data = dataclasses.asdict(spec)
    source = _local(spec_data, todo, nthread, eng, laws) if scheduler is None else _dask(
        spec_data, todo, nthread, scheduler, eng, laws)
    sizes = {c: b - a for c, a, b in plan}
    for c, rows in source:
        _write_chunk(out, c, digest, rows)
        done_runs += sizes[c]
        if progress is not None:
            progress(done_runs, spec.n_runs)
    table = merge(spec, out, size, digest=digest)
    return summarize(table, computed=len(todo), chunks=len(plan), wall=time.perf_counter() - start,
                     engine=eng)


def merge(spec: SweepSpec, out: Path, size: int, *, digest: str | None = None) -> Path:
    """Stream every chunk's rows, in run order, into ``results.csv`` (atomically)."""
    digest = digest or spec.digest()
    plan = chunks(spec, size)
    columns: list[str] = []
    for c, a, b in plan:  # the union of columns, first seen first (rows of one chunk may differ:
        rows = read_chunk(out, c, digest, b - a)  # a grid value that is an empty list has no column)
        if rows is None:
            raise SweepError(f"chunk {c} of {out} is missing: run the sweep again to finish it")
        for row in rows:  # every row: a chunk may mix robots with wheels and without
            for key in row:
                if key not in columns:
                    columns.append(key)

    def write(f: Any) -> None:
        import io

        text = io.TextIOWrapper(f, encoding="utf-8", newline="")
        w = csv.DictWriter(text, fieldnames=columns)
        w.writeheader()
        for c, a, b in plan:
            for row in read_chunk(out, c, digest, b - a) or []:
                w.writerow({k: ("" if v is None else v) for k, v in row.items()})
        text.flush()
        text.detach()

    path = out / "results.csv"
    _atomic_write(path, write)
    return path


def summarize(table: Path, **extra: Any) -> dict[str, Any]:
    n = conv = div = slip_free = law_failed = excluded = 0
    with open(table, newline="") as f:
        for row in csv.DictReader(f):
            n += 1
            conv += row["converged"] == "True"
            excluded += row.get("claims_hold") == "True" and row["converged"] != "True"
            div += row["diverged"] == "True"
            law_failed += row.get("law_failed") == "True"
            slip_free += row["slip_free"] == "True"
    return {"runs": n, "converged": conv, "diverged": div, "law_failed": law_failed, "slip_free": slip_free,
            "excluded": excluded, "table": str(table), **extra}
