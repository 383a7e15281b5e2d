"""Built-in scenarios (the paper's two simulations) and :func:`load`: a built-in name or a
TOML file into a validated :class:`~spherebot_mj.scenario.core.Scenario`."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from ..control import registry
from ..errors import ScenarioError
from .core import Scenario, from_dict
from .names import slug


def _paper(name: str, rotation: list[list[float]], los: str) -> dict[str, Any]:
    return {
        "name": name,
        "robot": {"radius": 0.4, "mass": 4.0, "inertia": [0.3, 0.4, 0.5]},
        "controller": {"kp": 5.0, "kv": 1.0},
        "initial": {"position": [4.0, 3.0], "rotation": rotation, "angular_velocity": [0, 0, 0]},
        "simulation": {"duration": 40.0},
        "checks": {"line_of_sight": los},
    }


_S = math.sqrt(0.5)  # cos 45 deg, correctly rounded (1 / sqrt(2) is one ulp low)
BUILTIN: dict[str, dict[str, Any]] = {
    # The paper's Section V: R(0) a rotation by 45 degrees about x ...
    "paper-a": _paper("paper-a", [[1, 0, 0], [0, _S, -_S], [0, _S, _S]], "up"),
    # ... and R(0) = diag(1, -1, -1), upside down, for which the paper states that the
    # run ends with w = -e3, r3 = -e3: the line of sight pointing down.
    "paper-b": _paper("paper-b", [[1, 0, 0], [0, -1, 0], [0, 0, -1]], "down"),
}
# The same two starts under the line-of-sight law (control/los.py), which claims, and is
# required to meet, position, spin and line of sight (Z_b up) together; 60 s to settle.
for _k in ("a", "b"):
    BUILTIN[f"los-{_k}"] = {
        **BUILTIN[f"paper-{_k}"], "name": f"los-{_k}",
        "controller": {"law": "los"},
        "simulation": {"duration": 60.0},
        "checks": {"required": ["position", "spin", "line_of_sight", "no_warnings"]},
    }


# The paper's robot with a built robot's actuator: three reaction wheels on the body axes with
# the default motors ([wheels]: 0.5 N m stall, 600 rad/s no-load, I_a = 0.005 kg m^2), from the
# paper's two starts, under the paper's law and under the line-of-sight law within the wheels'
# budget (los-budget); 60 s, the wheels staying within their limits required too.
for _k in ("a", "b"):
    BUILTIN[f"wheels-paper-{_k}"] = {
        **BUILTIN[f"paper-{_k}"], "name": f"wheels-paper-{_k}",
        "actuators": {"kind": "wheels"},
        "simulation": {"duration": 60.0},
    }
    BUILTIN[f"wheels-los-{_k}"] = {
        **BUILTIN[f"los-{_k}"], "name": f"wheels-los-{_k}",
        "controller": {"law": "los-budget"},
        "actuators": {"kind": "wheels"},
        "simulation": {"duration": 60.0},
    }


# Ground the paper's proof does not cover: a 5 degree slope falling along +x, the starts 4 m
# downhill of the target (0.35 m below it). No law here has integral action or believes the
# slope, so the claims are measured and explained (report: "On a slope"), not required.
for _law in ("paper", "los"):
    BUILTIN[f"slope-{_law}-a"] = {
        **BUILTIN[f"{_law}-a"], "name": f"slope-{_law}-a",
        "ground": {"slope_deg": 5.0, "slope_azimuth_deg": 0.0},
        "checks": {**BUILTIN[f"{_law}-a"]["checks"], "required": ["no_warnings"]},
    }
# ... and the line-of-sight law that believes the slope (control/los_slope.py): it holds the
# target with Z_b and the spin along the normal, so its claims about the vertical still miss
BUILTIN["slope-los-slope-a"] = {**BUILTIN["slope-los-a"], "name": "slope-los-slope-a",
                                "controller": {"law": "los-slope"}}
# ... and the line-of-sight law with integral action (control/los_integral.py), which believes
# level ground, from both paper starts. Required (issue 26): the position within 1 mm over the
# tail of 60 s (measured in MuJoCo: 0.82 mm from a, 0.85 mm from b; tests/control/
# test_los_integral.py); its spin and line of sight, about the vertical, miss by the slope: measured.
for _k in ("a", "b"):
    BUILTIN[f"slope-los-integral-{_k}"] = {
        **BUILTIN[f"los-{_k}"], "name": f"slope-los-integral-{_k}",
        "controller": {"law": "los-integral"},
        "ground": {"slope_deg": 5.0, "slope_azimuth_deg": 0.0},
        "checks": {"position_tolerance": 0.001, "required": ["position", "no_warnings"]},
    }


# Floors with more than one friction, or with something on them, between the paper's start
# (4, 3) and the target: a wet strip of friction 0.05 (x from 1.5 to 3 m, 8 m long) and a door
# sill 2 cm high and 10 cm wide (at x = 2 m, 8 m long), which every law's path crosses. The
# idealized models roll on the plain floor; the claims are measured and explained (report:
# "On real ground"), not required: the proof is for a plane of one friction.
_STRIP = [[1.5, -4.0, 3.0, 4.0, 0.05]]
_SILL = [[2.0, 0.0, 0.1, 8.0, 0.02, 0.0]]
# and a rough floor: bumps up to 2 cm high, 0.5 m across, one a metre, over +-6 m (seed 1)
_ROUGH = {"roughness_amplitude": 0.02, "roughness_wavelength": 1.0, "roughness_seed": 1}
for _name, _base, _ground in (("patch-paper-a", "paper-a", {"patches": _STRIP}),
                              ("patch-los-a", "los-a", {"patches": _STRIP}),
                              ("sill-paper-a", "paper-a", {"obstacles": _SILL}),
                              ("sill-los-a", "los-a", {"obstacles": _SILL}),
                              ("sill-wheels-los-a", "wheels-los-a", {"obstacles": _SILL}),
                              ("rough-paper-a", "paper-a", _ROUGH), ("rough-los-a", "los-a", _ROUGH),
                              ("rough-wheels-los-a", "wheels-los-a", _ROUGH)):
    BUILTIN[_name] = {**BUILTIN[_base], "name": _name, "ground": _ground,
                      "checks": {**BUILTIN[_base]["checks"], "required": ["no_warnings"]}}


# What the robot knows ([sensing]): its law reads the built-in estimator's belief (an IMU at the
# centre with the ICM-42688-P's noise, Mahony's filter, no-slip odometry), not the truth. The
# claims are judged on the truth, and reported as the robot believes them too; measured, not
# required. Across the wet strip on odometry alone; the line-of-sight law with the gyro biased
# by the datasheet's zero-rate tolerance (0.5 deg/s on each axis), without and with position
# fixes at 10 Hz (1 cm of noise).
_IMU = {"state": "estimated", "rate": 200.0}
_BIASED = {**_IMU, "gyro_bias": [0.0087, -0.0087, 0.0087]}
for _name, _base, _sensing in (("odometry-patch-paper-a", "patch-paper-a", _IMU),
                               ("imu-los-a", "los-a", _BIASED),
                               ("imu-fix-los-a", "los-a", {**_BIASED, "fix_rate": 10.0, "fix_noise": 0.01})):
    BUILTIN[_name] = {**BUILTIN[_base], "name": _name, "sensing": _sensing,
                      "checks": {**BUILTIN[_base]["checks"], "required": ["no_warnings"]}}


DEFAULT_SCENARIOS = ("paper-a", "paper-b", "los-a", "los-b", "wheels-paper-a", "wheels-paper-b",
                     "wheels-los-a", "wheels-los-b", "slope-paper-a", "slope-los-a", "patch-paper-a",
                     "odometry-patch-paper-a")
"""What ``validate`` runs by default: the paper's two simulations under its own law, the same
starts under the law that meets its line-of-sight claim, both again through reaction wheels
(the paper's law, and the line-of-sight law within the wheels' budget), and the first start of
both laws on a 5 degree slope, and the paper's law across a wet strip of friction 0.05, on the
truth and with its law reading its own IMU and odometry (all three measured, not required: the
proof is for level ground of one friction and an exact state)."""


def builtin(name: str) -> Scenario:
    """A built-in scenario by name (see :data:`BUILTIN`)."""
    if name not in BUILTIN:
        raise ScenarioError(
            f"no built-in scenario '{name}': built-ins are {', '.join(BUILTIN)} (or give a .toml path)"
        )
    return from_dict(BUILTIN[name], source=name)


def load(spec: str | Path) -> Scenario:
    """A built-in scenario name or the path of a TOML scenario file."""
    spec = str(spec)
    if spec in BUILTIN:
        return builtin(spec)
    path = Path(spec)
    if not path.exists():
        if path.suffix.lower() != ".toml":
            raise ScenarioError(
                f"no built-in scenario '{spec}' and no such file: built-ins are "
                f"{', '.join(BUILTIN)}, or give the path of a .toml file"
            )
        raise ScenarioError(f"scenario file '{spec}' does not exist")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{spec}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{spec}: cannot read the file ({exc})") from None
    data.setdefault("name", slug(path.stem))
    law = data.get("controller", {}).get("law") if isinstance(data.get("controller"), dict) else None
    if isinstance(law, str):  # a user's law file: relative to the scenario file's folder
        data["controller"]["law"] = registry.canonical(law, base=path.parent)
    se = data.get("sensing")
    if isinstance(se, dict) and isinstance(se.get("estimator"), str):  # a user's estimator file, likewise
        se["estimator"] = registry.canonical(se["estimator"], base=path.parent)
    field_file = data.get("ground", {}).get("heightfield") if isinstance(data.get("ground"), dict) else None
    if isinstance(field_file, str) and not Path(field_file).is_absolute():  # so is a height field
        data["ground"]["heightfield"] = str(path.parent / field_file)
    return from_dict(data, source=spec)
