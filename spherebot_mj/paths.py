"""Output paths: every file a run writes stays under the folder the user chose, and an
output folder that cannot be written is refused before any simulation starts, and a folder
is written by one process at a time (:func:`locked`)."""

from __future__ import annotations

import contextlib
import os
import socket
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from .errors import UsageError


def under(folder: Path, *parts: str) -> Path:
    """``folder / parts``, refused (UsageError) if it would resolve outside ``folder``."""
    path = Path(folder).joinpath(*parts)
    root = Path(folder).resolve()
    if not path.resolve().is_relative_to(root):
        raise UsageError(f"{path}: would be written outside {folder}; names may not hold '..' or '/'")
    return path


def writable_dir(path: str | Path, *, option: str = "--out") -> Path:
    """Make ``path`` (and its parents) and check a file can be written in it, or raise a
    one-line UsageError that names the option and the reason."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".write-test-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise UsageError(f"{option} {path}: cannot write there ({reason}); choose a folder you can "
                         "write to") from None
    return p


def writable_file(path: str | Path, *, option: str = "--out") -> Path:
    """:func:`writable_dir` for the folder of the file ``path``."""
    p = Path(path)
    try:
        writable_dir(p.parent, option=option)
    except UsageError as exc:
        raise UsageError(f"{option} {path}: its folder {p.parent} cannot be written "
                         f"({str(exc).split('(', 1)[-1].split(')')[0]})") from None
    if p.is_dir():
        raise UsageError(f"{option} {path}: is a folder; give a file name")
    return p


LOCK_FILE = ".spherebot.lock"


@contextlib.contextmanager
def locked(folder: Path, *, what: str, label: str | None = None) -> Iterator[None]:
    """Hold ``folder`` for one writer while the block runs, or raise a one-line UsageError
    naming the writer that holds it (``what`` it is, its pid, host and start time), that
    begins with ``label`` (default ``--out FOLDER``).

    The lock is ``flock`` on ``folder/.spherebot.lock``, taken without waiting: the kernel
    releases it when its holder ends, however it ends, so a file left by a dead process
    never blocks (its text, who wrote it, is only for the message). Where ``fcntl`` is
    missing (Windows) the folder is not locked.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path = Path(folder) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise UsageError(f"{label or f'--out {folder}'}: cannot write there ({exc.strerror}); choose a "
                         "folder you can write to") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 1000, 0).decode("utf-8", "replace").strip() or "another process"
            raise UsageError(f"{label or f'--out {folder}'}: {holder} is writing there now; wait "
                             "for it to end, or choose another folder") from None
        start = time.strftime("%Y-%m-%d %H:%M:%S %Z")
        text = f"{what} (pid {os.getpid()} on {socket.gethostname()}, started {start})"
        os.ftruncate(fd, 0)
        os.pwrite(fd, text.encode("utf-8"), 0)
        try:
            yield
        finally:
            os.ftruncate(fd, 0)  # released: no one's name stays in it
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)
