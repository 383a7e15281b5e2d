"""Trajectory: the arrays of one run on a uniform time grid, with units and metadata.

Saved as one self-contained NPZ (readable with ``np.load(path, allow_pickle=False)``;
its ``metadata_json`` entry holds the scenario, model kind and versions) plus a
JSON sidecar with the same metadata for people and other tools.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import scenario as scenario_mod
from ..errors import SpherebotWarning
from ..scenario import Scenario

UNITS = {
    "t": "s",
    "position": "m, centre (x, y, z), world frame",
    "rotation": "body-to-world rotation matrix",
    "angular_velocity": "rad/s, body frame",
    "torque": "N m, applied, body frame",
    "mu_required": "1, |F_horizontal| / (m g) for rolling without slip",
    "angular_acceleration": "rad/s^2, body frame",
    "normal_force": "N, sum over contacts",
    "tangential_force": "N, |friction force|, sum over contacts",
    "friction_utilization": "1, |F_t| / (mu F_n)",
    "slip_speed": "m/s, tangential speed of the shell's material point at the contact",
    "penetration": "m, deepest contact",
    "contact_count": "1",
    "qpos": "MuJoCo qpos: x, y, z (m), quaternion w, x, y, z",
    "qvel": "MuJoCo qvel: linear velocity (m/s, world), angular velocity (rad/s, body)",
    "linear_velocity": "m/s, centre, world frame",
}


def versions() -> dict[str, str]:
    """Versions of what produced a result, for its metadata."""
    import mujoco
    import scipy

    from .._version import __version__

    return {
        "spherebot_mj": __version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
    }


@dataclass
class Trajectory:
    """One run. Arrays have N samples on the grid ``t`` (s).

    Attributes:
      t: (N,) time, s.
      position: (N, 3) centre, m (z = r for the idealized models).
      rotation: (N, 3, 3) body-to-world.
      angular_velocity: (N, 3) body frame, rad/s.
      torque: (N, 3) applied torque, body frame, N m.
      model: "paper", "rolling" or "mujoco".
      scenario: the scenario that produced it.
      extras: further (N, ...) arrays named in :data:`UNITS` (contact diagnostics, ...).
      info: scalars about the run (wall time, integrator drift, warnings ...).
    """

    t: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    angular_velocity: np.ndarray
    torque: np.ndarray
    model: str
    scenario: Scenario
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    CORE = ("t", "position", "rotation", "angular_velocity", "torque")

    def __len__(self) -> int:
        return len(self.t)

    def truncated(self, n: int) -> Trajectory:
        """The first ``n`` samples (for partial results of a failed run)."""
        arrays = {k: getattr(self, k)[:n] for k in self.CORE}
        extras = {k: v[:n] for k, v in self.extras.items()}
        return Trajectory(
            **arrays, model=self.model, scenario=self.scenario, extras=extras, info=dict(self.info)
        )

    def metadata(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "scenario": scenario_mod.to_dict(self.scenario),
            "info": self.info,
            "units": {k: UNITS[k] for k in (*self.CORE, *self.extras) if k in UNITS},
            "versions": versions(),
        }

    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz, atomically) and its ``.json`` sidecar; returns the NPZ path."""
        path = Path(path).with_suffix(".npz")
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = self.metadata()
        arrays = {k: np.asarray(getattr(self, k)) for k in self.CORE}
        arrays.update({k: np.asarray(v) for k, v in self.extras.items()})
        arrays["metadata_json"] = np.array(json.dumps(meta, default=_json_default))
        _atomic_write(path, lambda f: np.savez_compressed(f, **arrays))  # type: ignore[arg-type]
        text = json.dumps(meta, indent=2, default=_json_default)
        _atomic_write(path.with_suffix(".json"), lambda f: f.write(text.encode()))
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save` (no pickles)."""
        with np.load(Path(path), allow_pickle=False) as z:
            meta = json.loads(str(z["metadata_json"]))
            core = {k: z[k] for k in cls.CORE}
            extras = {k: z[k] for k in z.files if k not in cls.CORE and k != "metadata_json"}
        with warnings.catch_warnings():  # warned about when the run was made
            warnings.simplefilter("ignore", SpherebotWarning)
            scenario = scenario_mod.from_dict(meta["scenario"], source=str(path))
        return cls(**core, model=meta["model"], scenario=scenario, extras=extras, info=meta["info"])


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def _atomic_write(path: Path, write: Any) -> None:
    """Write through a temporary file in the same folder, fsync, then rename over ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600: give the file the mode open() would
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON, atomically (numpy scalars and arrays allowed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(data, indent=2, default=_json_default, allow_nan=True)
    _atomic_write(path, lambda f: f.write(text.encode()))
    return path
