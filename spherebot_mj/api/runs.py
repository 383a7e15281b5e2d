"""One scenario, one run: load a scenario, simulate a model, summarize the run."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..errors import UsageError
from ..scenario import Scenario
from ..sim.run import MODELS
from ..sim.trajectory import Trajectory


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr(value)`` on one line, cut to ``limit`` characters, for messages."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def whole(name: str, value: Any, flag: str, *, least: int, hint: str = "") -> int | None:
    """``value`` as an ``int`` (any whole number: ``int``, ``numpy.int64``, ..., not a bool),
    None unchanged; else a one-line UsageError naming the parameter and its flag."""
    import numbers

    if value is None:
        return None
    whole_number = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if not whole_number or value < least:
        shown = int(value) if whole_number else short_repr(value)
        raise UsageError(f"{name} = {shown} ({flag}): must be a whole number >= {least}{hint}")
    return int(value)


def writable(path: Any, name: str, flag: str, *, file: bool = False) -> Path:
    """``paths.writable_dir`` (or ``writable_file``) of ``path``, its one-line error naming
    the parameter, then the command line's flag: ``out = /x (--out): cannot write there``."""
    from ..paths import writable_dir, writable_file

    if not isinstance(path, (str, os.PathLike)) or isinstance(path, bytes):
        raise UsageError(f"{name} = {short_repr(path)} ({flag}): give a path")
    given = path if isinstance(path, (str, Path)) else Path(path)
    try:
        return writable_file(given, option=name) if file else writable_dir(given, option=name)
    except UsageError as exc:
        text, head = str(exc), f"{name} {path}"
        if text.startswith(head):
            text = f"{name} = {path} ({flag})" + text[len(head):]
        raise UsageError(text) from None


def check_trajectory(tr: Any, what: str = "trajectory", *, samples: int = 1) -> Trajectory:
    """``tr`` if it is a ``Trajectory`` of at least ``samples`` samples, else a one-line
    ``UsageError`` naming ``what`` (the parameter) and how to get one."""
    if not isinstance(tr, Trajectory):
        hint = (f" (for a scenario, simulate it first: sb.simulate({str(tr)!r}, 'mujoco'))"
                if isinstance(tr, (str, Path)) else "")
        raise UsageError(f"{what} = {short_repr(tr)}: must be a Trajectory, from "
                         f"sb.simulate(scenario, model) or sb.Trajectory.load('run.npz'){hint}")
    n = len(tr)
    if n < samples:
        raise UsageError(f"{what} has {n} sample{'' if n == 1 else 's'}, needs at least {samples} "
                         "(truncated to nothing?): give a run with samples, from sb.simulate or "
                         "sb.Trajectory.load")
    return tr


def load_scenario(name_or_path: str | Path | Scenario, /, **overrides: Any) -> Scenario:
    """A built-in scenario (``"paper-a"``, ``"paper-b"``, ``"los-a"``, ``"los-b"``) or a
    TOML file, with ``overrides`` by dotted key as sweeps write them.

    Dots cannot appear in a Python keyword: write ``controller__kp=3.0`` (a double
    underscore for each dot) or ``**{"controller.kp": 3.0}``. Units are the scenario
    file's (m, kg, s, rad, N m). Raises ``ScenarioError`` on an
    unknown name or key, a malformed file or a non-physical value.

    For example, ``load_scenario("paper-a", controller__law="los", simulation__duration=20.0)``.
    """
    from .. import scenario as sc

    if isinstance(name_or_path, Scenario):
        s = name_or_path
    elif isinstance(name_or_path, (str, os.PathLike)) and not isinstance(name_or_path, bytes):
        s = sc.load(name_or_path)
    else:
        raise UsageError(f"scenario = {short_repr(name_or_path)}: give a built-in name (paper-a, "
                         "paper-b, los-a, los-b), a TOML path or a Scenario")
    if not overrides:
        return s
    return s.replace(**{key.replace("__", "."): _plain(value) for key, value in overrides.items()})


def warn_if_edited(scenario: Scenario, *, stacklevel: int = 3) -> None:
    """A ``SpherebotWarning`` when ``scenario``'s law file was edited after the scenario was
    built: the scenario runs the code it was built with, as its stored digests say."""
    import warnings

    from ..control import registry
    from ..errors import SpherebotWarning

    path = registry.edited(scenario.law)
    if path is not None:
        warnings.warn(f"{scenario.name}: its law file {path} was edited after the scenario was built; "
                      "it runs the code it was built with: load the scenario again to run the edited "
                      "file", SpherebotWarning, stacklevel=stacklevel)


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as the Python numbers and lists a scenario file holds
    (``np.float32(3.0)``, ``np.array([1.0, 2.0])``); other values unchanged."""
    import numpy as np

    if isinstance(value, (np.ndarray, np.generic)):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return type(value)(_plain(v) for v in value)
    return value


def simulate(scenario: str | Path | Scenario, model: str = "mujoco", *,
             progress: Callable[[float], None] | None = None) -> Trajectory:
    """Simulate ``scenario`` (a ``Scenario``, a built-in name or a TOML path) in one
    model: ``"mujoco"`` (contact physics, the controller in ``mjcb_control``), ``"rolling"``
    (exact rolling without slip) or ``"paper"`` (the paper's idealized model).

    Through reaction wheels, whether any law can meet the claims from the start at all is known
    before the run: ``spherebot_mj.checks.feasibility.assess(scenario)`` (its ``sentence()``:
    "no law can meet the claims from this start with these wheels: it needs X N m, the wheels
    give Y"), and ``metrics(trajectory).details["feasibility"]`` holds it with the run.

    Args:
      scenario: a ``Scenario``, a built-in name or a TOML path.
      model: ``"mujoco"``, ``"rolling"`` or ``"paper"``.
      progress: called with the simulated time (s) as the run advances.

    Returns:
      The run, with arrays of N samples at ``simulation.sample_rate``
        (``t`` (N,) s, ``position`` (N, 3) m, ``rotation`` (N, 3, 3) body-to-world,
        ``angular_velocity`` (N, 3) rad/s and ``torque`` (N, 3) N m in the body frame,
        ``extras``); ``to_pandas()`` gives a table.

    Raises:
      SimulationError: the run diverged; its ``partial`` attribute holds the samples before.
      UsageError: an unknown model.
    """
    from ..sim import run

    if not isinstance(model, str) or model not in MODELS:
        raise UsageError(f"model = {short_repr(model)} (--model): models are {', '.join(MODELS)}")
    s = load_scenario(scenario)
    warn_if_edited(s)
    return run.simulate(s, model, progress=progress)


@dataclass(frozen=True)
class Metrics:
    """What a run reached: final errors, settling, peak torque.

    ``to_dict()`` gives every metric ``simulate`` writes to ``metrics.json``, contact
    diagnostics included.

    Attributes:
      scenario: the scenario's name.
      model: ``"paper"``, ``"rolling"`` or ``"mujoco"``.
      law: the control law's name.
      position_error: m, distance of the centre from the target at the end.
      los_tilt_deg: degrees, angle of the line of sight Z_b from the vertical at the end.
      spin_error: rad/s, ``|R w - s e3|`` at the end (s: the spin the law claims).
      settling_time: s, when position and spin errors settle within the tolerances for
        good (None: never).
      max_torque: N m, the peak of ``|tau_i|`` (None: no samples).
      details: everything else ``metrics.json`` holds (contact summary, Lyapunov, ...).
    """

    scenario: str
    model: str
    law: str
    position_error: float  # m, |(x, y)| at the end
    los_tilt_deg: float  # deg, angle of Z_b from the vertical at the end
    spin_error: float  # rad/s, |R w - s e3| at the end
    settling_time: float | None  # s, when the errors settle for good (None: never)
    max_torque: float | None  # N m, peak |tau_i|
    details: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """Every metric as plain JSON-ready data (the ``details`` spread at the top)."""
        out = asdict(self)
        return {**out.pop("details"), **out}


def metrics(trajectory: Trajectory) -> Metrics:
    """The ``Metrics`` of a stored or fresh run (at least one sample; else ``UsageError``)."""
    from ..checks import metrics as m

    d = m.summarize(check_trajectory(trajectory))
    f = d["final"]
    return Metrics(scenario=d["scenario"], model=d["model"], law=d["controller"]["law"],
                   position_error=f["position_error"], los_tilt_deg=f["los_tilt_deg"],
                   spin_error=f["spin_error"], settling_time=d["settling_time"],
                   max_torque=d["max_torque"], details=d)
