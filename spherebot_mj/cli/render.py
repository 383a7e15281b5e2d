"""``render``: an offscreen video of a stored or freshly simulated run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import UsageError
from ..paths import writable_file
from ..sim.run import MODELS
from .simulate import run_model


def cmd_render(args: argparse.Namespace) -> int:
    from ..video import encode as video  # imports no mujoco: the backend must be chosen first

    out = writable_file(args.out)  # before any simulation
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise UsageError(f"--out {args.out}: the video must end in .mp4 or .gif")
    if args.side_by_side and args.ghost == "none":
        raise UsageError("--side-by-side shows the ghost's model in its own pane: choose --ghost "
                         "paper, rolling, mujoco or belief")

    video.choose_backend(lambda line: print(line, file=sys.stderr))
    from .. import scenario as sc
    from ..api import simulate, write_video
    from ..api.media import overlay_names
    from ..sim.trajectory import Trajectory
    from ..video.render import VideoOptions

    # every option checked (the size against the most that renders) before anything is simulated
    opts = VideoOptions(width=args.width, height=args.height, fps=args.fps, speed=args.speed,
                        camera=args.camera, start=args.start, end=args.end,
                        overlays=overlay_names(args.overlays))
    spec = args.scenario
    if spec.endswith(".npz"):
        if not Path(spec).exists():
            raise UsageError(f"stored run {spec} does not exist")
        tr = Trajectory.load(spec)
        print(f"rendering the stored {tr.model} run {spec} (no simulation)", file=sys.stderr)
    else:
        tr = run_model(sc.load(spec), args.model)
    ghost = None
    if args.ghost == "belief":  # what the robot believed, from the run itself
        from ..api.media import believed_ghost

        ghost = believed_ghost(tr)
    elif args.ghost != "none" and args.ghost != tr.model:
        sibling = Path(spec).with_name(f"{args.ghost}.npz") if spec.endswith(".npz") else None
        if sibling is not None and sibling.exists():
            ghost = Trajectory.load(sibling)
        else:
            ghost = simulate(tr.scenario, args.ghost)
    poster = out.with_suffix(".png") if args.poster else None
    from tqdm import tqdm

    with tqdm(desc=f"render {out.name}", unit="frame", delay=1.0, disable=None, leave=False,
              file=sys.stderr) as bar:

        def step(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        write_video(tr, out, ghost=ghost, side_by_side=args.side_by_side, width=opts.width,
                    height=opts.height, fps=opts.fps, speed=opts.speed, camera=opts.camera,
                    start=opts.start, end=opts.end, overlays=opts.overlays, poster=poster,
                    progress=step)
    print(f"wrote {out}" + (f" and {poster}" if poster else ""))
    return 0


def add(sub: Any) -> None:
    from ..video.render import CAMERAS

    v = sub.add_parser("render", help="offscreen video of a run (MP4 or GIF)")
    v.add_argument("scenario", help="built-in name, .toml path, or a stored run's .npz")
    v.add_argument("--model", choices=MODELS, default="mujoco")
    v.add_argument("--out", required=True, help="video file, .mp4 (H.264) or .gif")
    v.add_argument("--ghost", choices=(*MODELS, "belief", "none"), default="paper",
                   help="model replayed as a translucent ghost ball (default %(default)s); belief: "
                        "where the robot believed it was (a run with [sensing] state = estimated)")
    v.add_argument("--width", type=int, default=640, help="pixels per pane, even, 16 to 8192")
    v.add_argument("--height", type=int, default=480, help="pixels, even, 16 to 8192")
    v.add_argument("--fps", type=float, default=30.0)
    v.add_argument("--speed", type=float, default=2.0, help="simulated s per video s")
    v.add_argument("--camera", choices=CAMERAS, default="track")
    v.add_argument("--start", type=float, default=0.0, help="s")
    v.add_argument("--end", type=float, default=None, help="s (default: end of run)")
    v.add_argument("--overlays", default="all",
                   help="comma-separated: axes, ghost, target, text, trail; 'all' or 'none'")
    v.add_argument("--side-by-side", action="store_true", help="ideal (ghost) model in its own pane")
    v.add_argument("--poster", action="store_true",
                   help="also write a cover image beside the video (its name, .png): the first "
                        "frame, without the legend")
    v.set_defaults(func=cmd_render)
