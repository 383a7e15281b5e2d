"""``view``: MuJoCo's interactive viewer, live with the controller or replaying a stored run."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from ..errors import UsageError


def cmd_view(args: argparse.Namespace) -> int:
    from ..api import load_scenario
    from ..sim.trajectory import Trajectory
    from ..video.viewer import check_display, view

    spec = args.source  # what to show first: a bad name or file is said with or without a display
    if spec.endswith(".npz"):
        if not Path(spec).exists():
            raise UsageError(f"stored run {spec} does not exist")
        source: Any = Trajectory.load(spec)  # an unreadable file: one line (Trajectory.load)
    else:
        source = load_scenario(spec)
    check_display()  # before anything is simulated
    if os.environ.get("MUJOCO_GL", "glfw").lower() != "glfw":
        # mujoco.viewer opens a GLFW window; MUJOCO_GL=egl/osmesa are for offscreen renders
        print(f"note: MUJOCO_GL={os.environ['MUJOCO_GL']} is for offscreen rendering; the viewer "
              "uses GLFW (set MUJOCO_GL=glfw or unset it)", file=sys.stderr)
        os.environ["MUJOCO_GL"] = "glfw"
    summary = view(source, speed=args.speed, close_after=args.close_after,
                   log=lambda line: print(line, file=sys.stderr))
    print(f"viewer closed: {summary.frames} frames drawn, t = {summary.sim_time:.3f} s shown in "
          f"{summary.wall_time:.1f} s")
    return 0


def add(sub: Any) -> None:
    v = sub.add_parser("view", help="MuJoCo's interactive viewer: live, or replaying a stored run")
    v.add_argument("source", help="built-in name or .toml (live, the controller in the loop), or a "
                                  "stored run's .npz (replay)")
    v.add_argument("--speed", type=float, default=1.0, help="simulated s per wall-clock s")
    v.add_argument("--close-after", type=float, default=None, metavar="SECONDS",
                   help="close by itself once this much simulated time is shown (for scripts and CI)")
    v.set_defaults(func=cmd_view)
