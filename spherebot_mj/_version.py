"""The package version, and a digest of the package's own code (one place each; read by the
trajectory metadata, the stored digests and the CLI)."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

__version__ = "0.1.0"


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 (16 hex digits) of the package's source as it is on disk: every ``.py`` file of
    ``spherebot_mj`` and the MJCF files in ``models/``, by relative path. An edited clone is
    another version: validate and sweep never reuse runs computed by other code."""
    return digest_of(Path(__file__).resolve().parent)


def digest_of(package: Path) -> str:
    """:func:`source_digest` of the package folder ``package`` (and its ``models/``)."""
    files = sorted(package.rglob("*.py"))
    for models in (package / "models", package.parent / "models"):  # wheel, source tree
        if (models / "scene.xml").exists():
            files += sorted(models.glob("*.xml"))
            break
    h = hashlib.sha256()
    for f in files:
        if "__pycache__" in f.parts:
            continue
        rel = f.relative_to(package.parent).as_posix().replace("spherebot_mj/models/", "models/")
        h.update(rel.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]
