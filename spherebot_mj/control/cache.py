"""The compiled callbacks' cache on disk: each law compiles once per edit, not once per process.

numba caches machine code only for functions defined in a source file (``cache=True``
stores it in that file's ``__pycache__``, keyed by the file's modification time and
size). The callback of :mod:`spherebot_mj.control.compiled` is written out for its law and
actuation, so it is written here into a file of its own, named by a key that covers all it
compiles from:

* the callback's generated source and the struct offsets compiled into it;
* the law's name and the SHA-256 of its code (``Law.fingerprint``: a user's edited file is
  another key) and the package's own source digest (the built-in laws, the drive, the
  quaternion helper are package code: an edited package is another key);
* numba's, llvmlite's, MuJoCo's and Python's versions (numba's own index adds the CPU).

A file once written is never rewritten (its stamp is what numba's index checks), so the
processes of a ``validate`` and the workers of a test run share one compilation, whoever
wrote it first. Writes are atomic (a temporary file, then a hard link that fails when the
name exists), so concurrent processes never see a half-written file.

Where the cache lives: ``$SPHEREBOT_CACHE_DIR``, else ``$XDG_CACHE_HOME/spherebot-mj``,
else ``~/.cache/spherebot-mj``; ``SPHEREBOT_CACHE_DIR=off`` turns it off. A folder that
cannot be written turns it off too, silently: the callback is then compiled in memory, as
before, with the same results. Entries are small (tens of kB each) and are not pruned;
removing the folder is always safe.

MJX's compiled steps (``sweep --engine mjx``) are kept in the same place, in a folder of
JAX's own persistent compilation cache (``xla-jax-<version>``; JAX keys its entries by the
program, the device and its versions), unless JAX's ``jax_compilation_cache_dir`` is set
already: a second sweep of the same law and batch shape skips the compile.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

ENV = "SPHEREBOT_CACHE_DIR"
OFF = "off"


def folder() -> Path | None:
    """The cache folder for this numba (created), or None when the cache is off or cannot be
    written."""
    import numba

    return subfolder(f"callbacks-numba-{numba.__version__}")


def subfolder(name: str) -> Path | None:
    """The folder ``name`` of the cache (created), or None when the cache is off or cannot be
    written: the compiled callbacks' (:func:`folder`), and MJX's executables (JAX's own
    persistent compilation cache, :func:`spherebot_mj.sim.mjx_engine.modules`)."""
    given = os.environ.get(ENV)
    if given is not None and given.strip().lower() in (OFF, ""):
        return None
    if given:
        root = Path(given).expanduser()
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = Path(base) / "spherebot-mj"
    where = root / name
    try:
        where.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return where if os.access(where, os.W_OK | os.X_OK) else None


def key(source: str, constants: dict[str, Any], *, law: Any, plan: tuple[str, int]) -> str:
    """The SHA-256 (24 hex digits) of everything the callback of ``law`` and ``plan`` is
    compiled from (see the module docstring)."""
    import llvmlite
    import mujoco
    import numba

    from .._version import source_digest

    h = hashlib.sha256()
    for part in (source, repr(sorted(constants.items())), law.name, law.fingerprint, repr(plan),
                 source_digest(), numba.__version__, llvmlite.__version__, mujoco.__version__,
                 sys.version):
        h.update(part.encode() + b"\0")
    return h.hexdigest()[:24]


def function(source: str, scope: dict[str, Any], name: str, *, cache_key: str | None) -> tuple[Any, bool]:
    """The function ``name`` that ``source`` defines, run with the globals ``scope``: from a
    file of the cache named by ``cache_key`` when the cache is on (then numba may cache what
    it compiles of it), else compiled in memory. Returns (function, whether from a file)."""
    where = folder() if cache_key is not None else None
    path = where / f"callback_{cache_key}.py" if where is not None else None
    if path is None or not _written(path, source):
        space = dict(scope)
        exec(compile(source, f"<spherebot_mj callback {name}>", "exec"), space)
        return space[name], False
    modname = f"spherebot_mj_callback_{cache_key}"
    spec = importlib.util.spec_from_file_location(modname, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(scope)
    sys.modules[modname] = module  # numba finds a function's module by name
    spec.loader.exec_module(module)
    return getattr(module, name), True


def _written(path: Path, text: str) -> bool:
    """``path`` holds exactly ``text``: already (another process wrote it), or now, written
    atomically and never over an existing file. False when it cannot be had."""
    data = text.encode()
    try:
        if path.read_bytes() == data:
            return True
        return False  # another text under this key: never rewritten; compile in memory
    except FileNotFoundError:
        pass
    except OSError:
        return False
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".py")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.chmod(tmp, 0o644)  # as any source file: readable by whoever shares the folder
            try:
                os.link(tmp, path)  # atomic, and refuses to replace a file another process wrote
            except FileExistsError:
                pass
        finally:
            os.unlink(tmp)
        return path.read_bytes() == data
    except OSError:
        return False
