"""Output paths: every file a run writes stays under the folder the user chose, and an
output folder that cannot be written is refused before any simulation starts."""

from __future__ import annotations

import os
import tempfile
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
