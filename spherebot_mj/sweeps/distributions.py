"""The distributions of a sweep's ``[random]`` table: which there are, their checks, and a draw.

A draw is a table such as ``{ dist = "uniform", low = [-5, -5], high = [5, 5] }``:

- ``uniform`` (low, high), ``loguniform`` (low, high > 0), ``normal`` (mean, std): a number, or
  a list of them drawn element-wise (low and high, or mean and std, of the same length);
- ``choice`` (values): one of a non-empty list;
- ``randint`` (low, high): a whole number, both ends included;
- ``uniform_so3``: a rotation matrix (3 x 3 nested lists), uniform on SO(3), for
  ``initial.rotation`` only.

Any of them may carry ``times = "other.key"`` (checked and applied by the spec and its runs, not
here).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import SpecError

DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "choice": ("values",),
    "randint": ("low", "high"),
    "uniform_so3": (),
}


def draw(rng: np.random.Generator, dist: dict[str, Any]) -> Any:
    """One value of the checked distribution ``dist`` from ``rng``: a float or a list of floats
    (the parameters' shape), an int (randint), one of the values (choice), or a 3 x 3 rotation
    as nested lists (uniform_so3)."""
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


def check(key: str, dist: Any) -> None:
    """Raise :class:`~spherebot_mj.errors.SpecError` unless ``dist`` is a distribution
    :func:`draw` can draw for the dotted scenario key ``key``."""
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
        _check_numeric(key, kind, dist)
    if kind == "uniform_so3" and key != "initial.rotation":
        raise SpecError(f"[random] {key}: uniform_so3 draws rotations: use it for initial.rotation")


def _check_numeric(key: str, kind: str, dist: dict[str, Any]) -> None:
    """The two parameters of a uniform, loguniform or normal ``dist``: finite numbers or lists of
    them, of one length, in order (low <= high; low > 0 for loguniform; std >= 0)."""
    need = DISTRIBUTIONS[kind]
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
