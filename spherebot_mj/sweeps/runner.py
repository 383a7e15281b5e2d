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

from .. import heightfield
from ..control import registry
from ..errors import SpherebotError
from ..sim.trajectory import _atomic_write, write_json
from .plan import SweepSpec
from .rows import invalid_row, rows_for

CHUNK_SIZE = 32
SPEC_FILE = "spec.json"
ENGINES = ("mujoco", "mjx")  # C MuJoCo (mujoco.batch) or MuJoCo XLA (JAX)
MJX_CHUNK_SIZE = 1024  # an accelerator wants many robots per batch
C_ENGINE = {"name": "mujoco", "precision": "float64", "device": "cpu (mujoco.batch threads)"}


class SweepError(SpherebotError):
    """A sweep cannot start or continue (e.g. a folder holding another spec's results)."""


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
                rows.append(invalid_row(spec, i, str(exc)))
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
                files = {p: heightfield.file_digest(p) for p in spec.files()}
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
                           "files": {p: heightfield.file_digest(p) for p in spec.files()},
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
