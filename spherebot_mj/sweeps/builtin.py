"""The built-in sweeps, as the tables a spec file holds (:func:`~spherebot_mj.sweeps.spec.load`
reads them by name, as it reads a TOML file): robustness (small enough for validate),
robustness-large, los-robustness, terrain, wheel-sizing and sensing. Each comment says what its
sweep asks and how long it runs.

Their values decide their runs and their digests (a finished sweep folder is resumed only under
the same digest): change one only to change the sweep.
"""

from __future__ import annotations

import math
from typing import Any

BUILTIN: dict[str, dict[str, Any]] = {
    # Small enough for validate: 18 runs of 20 s on one batch.
    "robustness": {
        "name": "robustness", "base": "paper-a", "seed": 0,
        "set": {"simulation.duration": 20.0, "simulation.integrator": "implicitfast"},
        "grid": {"contact.friction": [0.1, 0.2, 0.4], "robot.mass": [1.0, 4.0, 10.0]},
        "random": {"n": 2, "initial.rotation": {"dist": "uniform_so3"},
                   "initial.position": {"dist": "uniform", "low": [-4.0, -4.0], "high": [4.0, 4.0]}},
        "keep_worst": 3,
    },
    # For users: 1000 runs over contact, mass, model mismatch, gains and initial conditions.
    "robustness-large": {
        "name": "robustness-large", "base": "paper-a", "seed": 0,
        "set": {"simulation.duration": 30.0, "simulation.integrator": "implicitfast",
                # sensor noise at a tenth of the claims' tolerances (1 cm, 0.01 rad/s): the
                # verdicts then test robustness, not the noise floor
                "controller.rate": 100.0, "controller.noise_position": 0.001,
                "controller.noise_attitude": 0.001, "controller.noise_angular_velocity": 0.001},
        "grid": {"contact.friction": [0.1, 0.2, 0.3, 0.5, 1.0], "robot.mass": [1.0, 4.0, 10.0, 20.0]},
        "random": {
            "n": 50,
            "initial.rotation": {"dist": "uniform_so3"},
            "initial.position": {"dist": "uniform", "low": [-6.0, -6.0], "high": [6.0, 6.0]},
            "initial.angular_velocity": {"dist": "normal", "mean": [0.0, 0.0, 0.0], "std": [1.0, 1.0, 1.0]},
            # +-10 % on each believed moment, relative to the robot's own (J1 stays below J2)
            "controller.inertia": {"dist": "uniform", "low": [0.9, 0.9, 0.9], "high": [1.1, 1.1, 1.1],
                                   "times": "robot.inertia"},
            "controller.kp": {"dist": "loguniform", "low": 2.0, "high": 10.0},
            "controller.noise_seed": {"dist": "randint", "low": 0, "high": 2**31 - 1},
        },
        "keep_worst": 10,
    },
    # The line-of-sight law under contact, mismatch, a sampled noisy controller and torque
    # limits, and beside it los-slope believing the level floor tilted by up to 1 degree (an
    # IMU's levelling error; on a level floor with the right belief it is los, bit for bit):
    # 450 runs of 60 s (about two minutes on 2 cores). The los half is the first 225 runs, the
    # same draws as before the second law (its new draws come last).
    "los-robustness": {
        "name": "los-robustness", "base": "los-a", "seed": 0,
        "set": {"simulation.duration": 60.0, "simulation.integrator": "implicitfast",
                "controller.rate": 100.0, "controller.noise_position": 0.001,
                "controller.noise_attitude": 0.001, "controller.noise_angular_velocity": 0.001},
        "grid": {"controller.law": ["los", "los-slope"],
                 "contact.friction": [0.5, 1.0, 1.5], "robot.mass": [2.0, 4.0, 10.0]},
        "random": {
            "n": 25,
            "initial.rotation": {"dist": "uniform_so3"},
            "initial.position": {"dist": "uniform", "low": [-5.0, -5.0], "high": [5.0, 5.0]},
            "initial.angular_velocity": {"dist": "normal", "mean": [0.0, 0.0, 0.0], "std": [1.0, 1.0, 1.0]},
            # what the controller believes, within 10 % of the robot it drives
            "controller.mass": {"dist": "uniform", "low": 0.9, "high": 1.1, "times": "robot.mass"},
            "controller.inertia": {"dist": "uniform", "low": [0.9, 0.9, 0.9], "high": [1.1, 1.1, 1.1],
                                   "times": "robot.inertia"},
            "actuators.torque_limit": {"dist": "choice", "values": [20.0, 10.0, 5.0]},
            "controller.noise_seed": {"dist": "randint", "low": 0, "high": 2**31 - 1},
            # the floor los-slope believes (los reads no slope): up to 1 degree, any direction
            "controller.slope_deg": {"dist": "uniform", "low": 0.0, "high": 1.0},
            "controller.slope_azimuth_deg": {"dist": "uniform", "low": 0.0, "high": 360.0},
        },
        "keep_worst": 5,
    },
}


# Where do the laws hold on real ground? Slope x bumps x friction x law, from random starts within
# 5 m and random attitudes (the claims of the law: position and spin, and the line of sight for
# los), 60 s, implicitfast; 432 runs, about three minutes on 2 cores. Its report's "Why runs fail"
# says which claim each run misses, and whether it slipped: on a slope no law here can come to
# rest at its claimed end, and below tan(alpha) the ball cannot hold still at all. los-slope
# believes a slope it gets wrong: anything from level to 20 % steeper, its downhill direction
# up to 30 degrees off (the other laws read no slope); the report says what that costs.
BUILTIN["terrain"] = {
    "name": "terrain", "base": "paper-a", "seed": 0,
    "set": {"simulation.duration": 60.0, "simulation.integrator": "implicitfast"},
    "grid": {"ground.slope_deg": [0.0, 1.0, 2.0, 5.0], "ground.roughness_amplitude": [0.0, 0.02],
             "contact.friction": [0.05, 0.2, 1.0], "controller.law": ["paper", "los", "los-slope"]},
    "random": {"n": 6, "initial.rotation": {"dist": "uniform_so3"},
               "initial.position": {"dist": "uniform", "low": [-5.0, -5.0], "high": [5.0, 5.0]},
               "controller.slope_deg": {"dist": "uniform", "low": 0.0, "high": 1.2,
                                        "times": "ground.slope_deg"},
               "controller.slope_azimuth_deg": {"dist": "uniform", "low": -30.0, "high": 30.0}},
    "keep_worst": 3,
}


# Which wheels does the line-of-sight law need, from starts that hold momentum? Wheel inertia x
# top speed x motor torque, the law that budgets the start's momentum (los-momentum), from random
# starts within 5 m in four attitudes (upright, the paper's 45 degrees, on its side, upside down)
# spinning at up to 2 rad/s about Z_b and kicked at up to 0.3 rad/s across it (rolling at up to
# 0.17 m/s): 12 kinds of wheel, 16 runs of 150 s each, long enough to tell "converges" from "how
# fast" (the settling time is a column of its own; the claims are judged over the last 5 %).
# Each row says whether the closed-form bounds (checks/feasibility.py) allow its start; its report
# names the smallest wheels that meet the claims, within their limits, in at least 95 % of their
# feasible runs, and draws the feasible region.
_S2 = math.sqrt(0.5)
_ATTITUDES = [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[1, 0, 0], [0, _S2, -_S2], [0, _S2, _S2]],
              [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], [[1, 0, 0], [0, -1, 0], [0, 0, -1]]]
BUILTIN["wheel-sizing"] = {
    "name": "wheel-sizing", "base": "wheels-los-a", "seed": 0,
    "set": {"controller.law": "los-momentum", "simulation.duration": 150.0, "checks.tail_fraction": 0.05},
    "grid": {"wheels.inertia": [[0.003, 0.0015], [0.005, 0.0025], [0.008, 0.004]],
             "wheels.max_speed": [450.0, 600.0],
             "wheels.max_torque": [0.35, 0.5]},
    "random": {"n": 16, "initial.rotation": {"dist": "choice", "values": _ATTITUDES},
               "initial.position": {"dist": "uniform", "low": [-5.0, -5.0], "high": [5.0, 5.0]},
               "initial.angular_velocity": {"dist": "uniform", "low": [-0.3, -0.3, -2.0],
                                            "high": [0.3, 0.3, 2.0]}},
    "keep_worst": 3,
}


# What does the robot believe, and is it right? The built-in estimator (an IMU with the ICM-42688-P's
# noise, Mahony's filter, no-slip odometry, fixes from outside) under a gyro bias (none, or the
# datasheet's zero-rate tolerance, 0.5 deg/s on each axis, as imu-los-a) x position fixes (none, 1 Hz,
# 10 Hz; 1 cm of noise) x floor (plain, or the wet strip of patch-paper-a, friction 0.05, which the
# paths from these starts cross) x law (paper, los), from random starts 3.5-5.5 m out in random
# attitudes, each with its own sensor noise, 60 s at 200 Hz. Each row carries the claims as the robot
# believes them beside the truth's; the report counts false confidence: runs that believe their
# claims hold when, on the truth, they do not.
BUILTIN["sensing"] = {
    "name": "sensing", "base": "odometry-patch-paper-a", "seed": 0,
    "set": {"simulation.duration": 60.0, "simulation.integrator": "implicitfast", "sensing.fix_noise": 0.01},
    "grid": {"sensing.gyro_bias": [[0.0, 0.0, 0.0], [0.0087, -0.0087, 0.0087]],
             "sensing.fix_rate": [0.0, 1.0, 10.0],
             "ground.patches": [[], [[1.5, -4.0, 3.0, 4.0, 0.05]]],
             "controller.law": ["paper", "los"]},
    "random": {"n": 4, "initial.rotation": {"dist": "uniform_so3"},
               "initial.position": {"dist": "uniform", "low": [3.5, -3.0], "high": [5.5, 3.0]},
               "sensing.seed": {"dist": "randint", "low": 0, "high": 2**31 - 1}},
    "keep_worst": 3,
}
