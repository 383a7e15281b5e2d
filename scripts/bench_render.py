"""Benchmark: the package's video rendering against a bare mujoco.Renderer loop.

Both render the same stored states (paper-a, MuJoCo) in the same scene, camera and
size, and both are timed from the stored trajectory to the last frame, so both pay for
compiling the model and creating the GL context (~0.2 s with Mesa here). The bare loop
only poses the model and renders; the package also draws its overlays (ghost ball,
axes, trail, target, text) and encodes H.264 through ffmpeg. Each round times them in
mirrored order (bare, package, package, bare) so that a drift of the shared machine's
speed hits both alike, and gives its own ratio; the script prints the median of the
per-round ratios and their range.

    MUJOCO_GL=egl python scripts/bench_render.py [--frames N] [--width 640 --height 480]

By default it renders the whole video that ``spherebot-mj render paper-a`` makes (the
default options: 30 frames/s at 2 simulated seconds per second, 601 frames), so one-time
costs (the GL context, Mesa compiling its shaders for the overlays' first draws) weigh
as they do for a user.

Last line: ``render/bare = R (median of per-round ratios; range a-b)`` (package frames per
second over bare frames per second).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # a script may choose; the library never does

import mujoco
import numpy as np  # noqa: E402

from spherebot_mj import scenario  # noqa: E402
from spherebot_mj.sim import closed_loop, ideal  # noqa: E402
from spherebot_mj.sim.model import compile_model  # noqa: E402
from spherebot_mj.video import encode as video  # noqa: E402
from spherebot_mj.video import poses, render  # noqa: E402


def bare(tr, opts, n):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()  # from the states to the last frame, as write_video is timed
    model = compile_model(tr.scenario)
    data = mujoco.MjData(model)
    p = poses.poses(tr, render.frame_times(tr, opts)[:n])
    with mujoco.Renderer(model, opts.height, opts.width) as r:
        for k in range(len(p.t)):
            data.qpos[0:3], data.qpos[3:7] = p.position[k], p.quat[k]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_camlight(model, data)
            r.update_scene(data, camera=opts.camera)
            r.render()
        return len(p.t) / (time.perf_counter() - t0)


def package(tr, ghost, opts, n):  # type: ignore[no-untyped-def]
    end = render.frame_times(tr, opts)[n - 1]
    o = render.VideoOptions(**{**opts.__dict__, "end": end})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        video.write_video(tr, os.path.join(tmp, "v.mp4"), o, ghost=ghost)
        return n / (time.perf_counter() - t0)


def frames_only(tr, ghost, opts, n):  # type: ignore[no-untyped-def]
    end = render.frame_times(tr, opts)[n - 1]
    o = render.VideoOptions(**{**opts.__dict__, "end": end})
    t0 = time.perf_counter()
    for _ in render.frames(tr, o, ghost=ghost):
        pass
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=None, help="default: the whole video")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    s = scenario.load("paper-a")
    tr, ghost = closed_loop.simulate(s), ideal.simulate(s, "paper")
    opts = render.VideoOptions(width=args.width, height=args.height)
    n = min(args.frames or 10**9, len(render.frame_times(tr, opts)))
    ratios, bares, pkgs = [], [], []
    for i in range(args.rounds):
        # mirrored order (bare, package, package, bare): a drift of the shared machine's speed
        # within the round weighs on both; the round's ratio is from the summed times
        b1, p1, p2, b2 = bare(tr, opts, n), package(tr, ghost, opts, n), package(tr, ghost, opts, n), \
            bare(tr, opts, n)
        b = 2 / (1 / b1 + 1 / b2)
        pk = 2 / (1 / p1 + 1 / p2)
        f = frames_only(tr, ghost, opts, n)
        ratios.append(pk / b)
        bares.append(b)
        pkgs.append(pk)
        print(f"round {i + 1}: bare {b:6.1f}   overlays, no encoding {f:6.1f}   "
              f"package (overlays + H.264) {pk:6.1f} frames/s   ratio {pk / b:.3f}", flush=True)
    r = np.array(ratios)
    print(f"MUJOCO_GL={os.environ['MUJOCO_GL']}, {args.width}x{args.height}, {n} frames, {args.rounds} "
          f"rounds: bare {np.median(bares):.1f}, package {np.median(pkgs):.1f} frames/s (medians)")
    print(f"render/bare = {np.median(r):.3f} (median of per-round ratios; range {r.min():.3f}-{r.max():.3f})")


if __name__ == "__main__":
    main()
