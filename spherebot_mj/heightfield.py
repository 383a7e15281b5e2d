"""A height field under the ball (``ground.heightfield``): its file read once per version (a
.npy of a 2-D array, or a .png's grey levels, scaled to 0..1), its size refused before it is
loaded, and the digest of a data file a scenario reads. The MJCF builder, the scenario's
checks and the floor's closed forms read a field through these."""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

MIN_CELL = 0.5  # m: a flat height field of 0.5 m cells costs a ball rolling at 1 m/s 4.7 % in 5 s
HEIGHTFIELD_SINK = 1e-3  # m, the field's 0 lies this far below the floor: flat parts never touch


MAX_SAMPLES = 1_000_000  # a height field's samples: ~70 bytes each to read, scale and build (70 MB)
NOT_A_FIELD = "is not a height field (.npy of a 2-D float array, or a .png)"


def shape_of(path: str) -> tuple[int, ...]:
    """The shape (rows, columns) of the height field in ``path``, from the file's header alone (a
    .npy's array header, a .png's IHDR chunk): what it costs is known before it is loaded. A
    one-line ScenarioError for a file that cannot be read, is neither a .npy nor a .png, or whose
    header is not a numeric array's or an image's."""
    from .errors import ScenarioError

    key = f"ground.heightfield = {path!r}"
    lower = str(path).lower()
    if not lower.endswith((".npy", ".png")):
        raise ScenarioError(f"{key}: give a .npy or a .png file")
    try:
        with open(path, "rb") as f:
            if lower.endswith(".png"):
                head = f.read(24)
                if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
                    raise ValueError
                return (int.from_bytes(head[20:24], "big"), int.from_bytes(head[16:20], "big"))
            fmt = np.lib.format
            version = fmt.read_magic(f)
            read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape, _, dtype = read(f)
    except OSError as exc:
        raise ScenarioError(f"{key}: cannot be read ({exc})") from None
    except (ValueError, SyntaxError, TypeError, EOFError):
        raise ScenarioError(f"{key} {NOT_A_FIELD}") from None
    if np.dtype(dtype).kind not in "fiub":
        raise ScenarioError(f"{key} {NOT_A_FIELD}: it holds {np.dtype(dtype)}")
    return tuple(int(n) for n in shape)


def check_size(path: str, shape: tuple[int, ...]) -> None:
    """Refuse a height field of ``shape`` that is not 2-D, has fewer than 2 x 2 samples, or more
    than :data:`MAX_SAMPLES` (one-line ScenarioError), before it is loaded."""
    from .errors import ScenarioError

    key = f"ground.heightfield = {path!r}"
    if len(shape) != 2 or min(shape) < 2:
        raise ScenarioError(f"{key}: must be a 2-D array of at least 2 x 2 heights, got shape {shape}")
    if shape[0] * shape[1] > MAX_SAMPLES:
        raise ScenarioError(f"{key}: {shape[0]} x {shape[1]} samples are more than {MAX_SAMPLES:.0e} "
                            "(about 70 bytes each to read and build, and cells of 0.5 m at least: a field "
                            "500 m across): give fewer samples")


def read(path: str) -> NDArray[np.float64]:
    """:func:`_read`, read once per version of the file."""
    import os

    try:
        st = os.stat(path)
        stamp = (st.st_mtime_ns, st.st_size)
    except OSError:
        stamp = (-1, -1)
    return _cached(str(path), stamp)


@functools.lru_cache(maxsize=8)
def _cached(path: str, stamp: tuple[int, int]) -> NDArray[np.float64]:
    return _read(path)


def _read(path: str) -> NDArray[np.float64]:
    """The heights (rows along y, columns along x) of a .npy 2-D array or a .png's grey levels,
    scaled to 0..1 (the lowest 0); a one-line ScenarioError for a file that cannot be read, is not
    a height field, is not 2-D, has fewer than 2 x 2 or more than :data:`MAX_SAMPLES` samples (all
    from its header, before it is loaded), or holds a non-finite value."""
    from .errors import ScenarioError

    key = f"ground.heightfield = {path!r}"
    check_size(path, shape_of(path))
    try:
        if str(path).lower().endswith(".npy"):
            h = np.load(path, allow_pickle=False)
        else:
            import matplotlib.image

            h = matplotlib.image.imread(path)
            if h.ndim == 3:  # colour: the mean of its colour channels (alpha dropped)
                h = h[..., :3].mean(axis=2)
    except OSError as exc:
        raise ScenarioError(f"{key}: cannot be read ({exc})") from None
    except (ValueError, SyntaxError, EOFError):
        raise ScenarioError(f"{key} {NOT_A_FIELD}") from None
    h = np.asarray(h, dtype=float) if np.asarray(h).dtype.kind in "fiub" else np.zeros((0,))
    if h.ndim != 2 or min(h.shape) < 2:
        raise ScenarioError(f"{key}: must be a 2-D array of at least 2 x 2 heights, got shape {h.shape}")
    if not np.isfinite(h).all():
        raise ScenarioError(f"{key}: holds values that are not finite")
    span = float(h.max() - h.min())
    return (h - h.min()) / span if span > 0 else np.zeros_like(h)


def file_digest(path: str) -> str:
    """SHA-256 (16 hex digits) of the bytes of ``path`` ("missing" if it cannot be read): a data
    file a scenario reads, for the digests of stored runs."""
    import hashlib

    try:
        with open(path, "rb") as f:
            return hashlib.file_digest(f, "sha256").hexdigest()[:16]
    except OSError:
        return "missing"


__all__ = ["HEIGHTFIELD_SINK", "MAX_SAMPLES", "MIN_CELL", "NOT_A_FIELD", "check_size", "file_digest", "read",
           "shape_of"]
