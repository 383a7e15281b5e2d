"""Trajectory: the arrays of one run on a uniform time grid, with units and metadata.

Saved as one self-contained NPZ (readable with ``np.load(path, allow_pickle=False)``;
its ``metadata_json`` entry holds the scenario, model kind and versions) plus a
JSON sidecar with the same metadata for people and other tools.
"""

from __future__ import annotations

import functools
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
from ..control import registry
from ..errors import SpherebotWarning, UsageError
from ..scenario import Scenario

UNITS = {
    "t": "s",
    "position": "m, centre (x, y, z), world frame",
    "rotation": "body-to-world rotation matrix",
    "angular_velocity": "rad/s, body frame",
    "torque": "N m, applied, body frame (wheels: what they give the shell, -sum (q_i - b W_i) a_i - w x h)",
    "wheel_speed": "rad/s, each wheel's speed relative to the shell",
    "motor_torque": "N m, each motor's torque on its wheel, as delivered (after the motor curve)",
    "wheel_work": "J, the work reaching the rotors since the start, tallied at every stage of the physics",
    "mu_required": "1, |F_horizontal| / (m g) for rolling without slip",
    "angular_acceleration": "rad/s^2, body frame",
    "law_state": "a law with state's components, in its declared units and order (Law.state_names)",
    "normal_force": "N, sum over contacts",
    "tangential_force": "N, |friction force|, sum over contacts",
    "friction_utilization": "1, |F_t| / (mu F_n)",
    "slip_speed": "m/s, tangential speed of the shell's material point at the contact",
    "penetration": "m, deepest contact",
    "contact_count": "1",
    "qpos": "MuJoCo qpos: x, y, z (m), quaternion w, x, y, z",
    "qvel": "MuJoCo qvel: linear velocity (m/s, world), angular velocity (rad/s, body)",
    "linear_velocity": "m/s, centre, world frame",
    # what the robot believed, as of its estimator's last update ([sensing] state = "estimated")
    "belief_position": "m, the estimated centre (x, y), world frame",
    "belief_quaternion": "the estimated attitude, body-to-world, quaternion w, x, y, z",
    "belief_rotation": "the estimated body-to-world rotation matrix",
    "belief_gyro_bias": "rad/s, the estimated gyro bias, body frame",
    "belief_angular_velocity": "rad/s, the estimated body rate (gyro less its estimated bias), body frame",
    "belief_fixes": "1, the position fixes fused so far",
}


def versions() -> dict[str, str]:
    """Versions of what produced a result, for its metadata."""
    import mujoco
    import scipy

    from .._version import __version__, source_digest

    return {
        "spherebot_mj": __version__,
        "spherebot_mj_source": source_digest(),
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        **_lock(mujoco.__version__, np.__version__, scipy.__version__),
    }


@functools.lru_cache(maxsize=1)
def _lock(mujoco: str, numpy: str, scipy: str) -> dict[str, Any]:
    """The lock file the environment was meant to be installed from: ``uv_lock`` (SHA-256, 16
    hex digits, of the source tree's ``uv.lock``; None when there is none, as in an installed
    wheel) and ``uv_lock_matches`` (whether MuJoCo, numpy and scipy as they run are the
    lock's versions: False after ``pip install -e .``, or ``dev.sh test --latest``)."""
    import hashlib

    path = Path(__file__).resolve().parents[2] / "uv.lock"
    if not path.is_file():
        return {"uv_lock": None, "uv_lock_matches": None}
    data = path.read_bytes()
    running = {"mujoco": mujoco, "numpy": numpy, "scipy": scipy}
    return {"uv_lock": hashlib.sha256(data).hexdigest()[:16], "uv_lock_matches": lock_matches(data, running)}


def lock_matches(lock: bytes, running: dict[str, str]) -> bool:
    """Whether every package of ``running`` (name: version) runs at a version ``lock`` (a
    uv.lock's bytes) pins. A lock may pin several versions of one package, one per range of
    Python versions or platforms (numpy 2.4 for 3.11, 2.5 for 3.15, ...): any of them matches."""
    import tomllib

    locked: dict[str, set[str]] = {}
    try:
        for p in tomllib.loads(lock.decode("utf-8")).get("package", []):
            locked.setdefault(p["name"], set()).add(p.get("version"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, TypeError, KeyError):
        return False
    return all(v in locked.get(k, set()) for k, v in running.items())


@dataclass
class Trajectory:
    """One run. Arrays have N samples on the grid ``t`` (s).

    Attributes:
      t: (N,) time, s.
      position: (N, 3) centre, m (z = r for the idealized models).
      rotation: (N, 3, 3) body-to-world.
      angular_velocity: (N, 3) body frame, rad/s.
      torque: (N, 3) applied torque, body frame, N m.
      model: "paper", "rolling" or "mujoco" ("belief": :meth:`believed`).
      scenario: the scenario that produced it.
      extras: further (N, ...) arrays named in ``UNITS`` (contact diagnostics, ...).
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

    @property
    def wheel_speed(self) -> np.ndarray:
        """(N, k) rad/s: each reaction wheel's speed relative to the shell ((N, 0) without)."""
        return self.extras.get("wheel_speed", np.zeros((len(self.t), 0)))

    @property
    def motor_torque(self) -> np.ndarray:
        """(N, k) N m: each wheel motor's torque, as delivered after its curve ((N, 0) without)."""
        return self.extras.get("motor_torque", np.zeros((len(self.t), 0)))

    def truncated(self, n: int) -> Trajectory:
        """The first ``n`` samples (for partial results of a failed run)."""
        arrays = {k: getattr(self, k)[:n] for k in self.CORE}
        extras = {k: v[:n] for k, v in self.extras.items()}
        return Trajectory(
            **arrays, model=self.model, scenario=self.scenario, extras=extras, info=dict(self.info)
        )

    def believed(self) -> Trajectory | None:
        """The run as its robot believed it (``[sensing] state = "estimated"``): the estimator's
        centre (x, y; z is the true height, which it does not estimate), attitude and body
        rate at each sample, with model ``"belief"``, the torque as applied; None for a run
        that recorded no belief (the law read the truth, or an idealized model)."""
        if "belief_position" not in self.extras or "belief_rotation" not in self.extras:
            return None
        position = self.position.copy()
        position[:, :2] = self.extras["belief_position"]
        w = self.extras.get("belief_angular_velocity", self.angular_velocity)
        return Trajectory(t=self.t, position=position, rotation=self.extras["belief_rotation"],
                          angular_velocity=w, torque=self.torque, model="belief",
                          scenario=self.scenario, info={"believed_from": self.model})

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame`` indexed by ``t`` (s): ``x, y, z`` (m), the quaternion
        ``qw, qx, qy, qz`` (body-to-world, MuJoCo's order), ``wx, wy, wz`` (rad/s, body
        frame), ``tau_x, tau_y, tau_z`` (N m, body frame), the errors ``position_error``
        (m), ``los_tilt_deg`` and ``spin_error`` (rad/s), and every 1-D extra. Needs
        pandas (``pip install 'spherebot-mj[analysis]'``)."""
        from .. import measures, so3

        pd = require_pandas()
        R, w = self.rotation, self.angular_velocity
        q = self.extras["qpos"][:, 3:7] if "qpos" in self.extras else so3.quat_from_matrix(R)
        cols: dict[str, np.ndarray] = {}
        for i, axis in enumerate("xyz"):
            cols[axis] = self.position[:, i]
        for i, name in enumerate(("qw", "qx", "qy", "qz")):
            cols[name] = q[:, i]
        for i, axis in enumerate("xyz"):
            cols[f"w{axis}"] = w[:, i]
        for i, axis in enumerate("xyz"):
            cols[f"tau_{axis}"] = self.torque[:, i]
        cols["position_error"] = measures.position_error(self.position[:, :2], self.scenario.ground.tilted)
        cols["los_tilt_deg"] = measures.los_tilt_deg(R)
        cols["spin_error"] = measures.spin_error(R, w, self.scenario.spin_rate)
        cols.update({k: v for k, v in self.extras.items() if np.ndim(v) == 1})
        frame = pd.DataFrame(cols, index=pd.Index(self.t, name="t"))
        frame.attrs.update(model=self.model, scenario=self.scenario.name)
        return frame

    to_dataframe = to_pandas

    def metadata(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "scenario": scenario_mod.to_dict(self.scenario),
            "info": self.info,
            "units": {k: UNITS[k] for k in (*self.CORE, *self.extras) if k in UNITS},
            "versions": versions(),
            # a user law's source: the stored run reads, and reproduces, after the file is edited or gone
            "laws": registry.sources_of([self.scenario.law]),
        }

    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz, atomically) and its ``.json`` sidecar; returns the NPZ path.

        ``path`` is the file (its suffix becomes ``.npz``), or an existing folder: then
        ``folder/trajectory.npz`` (and ``trajectory.json``), the names ``simulate`` writes.
        """
        if not isinstance(path, (str, os.PathLike)):
            raise UsageError(f"save({path!r}): give a file name (run.npz) or an existing folder")
        path = Path(path)
        path = (path / "trajectory.npz") if path.is_dir() else path.with_suffix(".npz")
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
        """Read a trajectory written by :meth:`save` (no pickles). A file that is not one
        raises a one-line ``UsageError`` naming it."""
        try:
            with np.load(Path(path), allow_pickle=False) as z:
                meta = json.loads(str(z["metadata_json"]))
                core = {k: z[k] for k in cls.CORE}
                extras = {k: z[k] for k in z.files if k not in cls.CORE and k != "metadata_json"}
        except (OSError, ValueError, KeyError, EOFError) as exc:
            raise UsageError(f"{path}: not a stored run of spherebot-mj ({type(exc).__name__}: "
                             f"{' '.join(str(exc).split())[:120]}); give the trajectory.npz or "
                             "runs/**.npz that simulate, validate or sweep wrote") from None
        with warnings.catch_warnings(), registry.pinned(meta.get("laws")):  # the law that ran
            warnings.simplefilter("ignore", SpherebotWarning)  # warned about when the run was made
            scenario = scenario_mod.from_dict(meta["scenario"], source=str(path))
        return cls(**core, model=meta["model"], scenario=scenario, extras=extras, info=meta["info"])


def require_pandas() -> Any:
    """The ``pandas`` module, or one line saying how to install it."""
    try:
        import pandas
    except ImportError:
        raise UsageError("this needs pandas: pip install 'spherebot-mj[analysis]' "
                         "(or pip install pandas)") from None
    return pandas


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
