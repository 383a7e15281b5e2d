"""The colours of a video's overlays: one colour-blind-safe palette (Okabe and Ito, 2008),
one source for the frames, the legend in the video's first seconds and the report's caption.

Each entry: what it marks, the colour's name, RGBA (0..1). The shell's orange and dark
blue octants come from ``models/spherebot.xml``; the floor is grey.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#                 overlay key:  (what it marks, colour name, RGBA)
PALETTE: dict[str, tuple[str, str, tuple[float, float, float, float]]] = {
    "axis": ("line of sight Z_b", "vermillion", (0.84, 0.37, 0.0, 1.0)),
    "vertical": ("vertical Z_i", "black", (0.05, 0.05, 0.05, 1.0)),
    "trail": ("path of the centre", "blue", (0.0, 0.45, 0.70, 1.0)),
    "target": ("target", "bluish green", (0.0, 0.62, 0.45, 1.0)),
    "ghost": ("ghost ball", "sky blue", (0.34, 0.71, 0.91, 0.35)),
    "ghost_axis": ("ghost's Z_b", "reddish purple", (0.80, 0.47, 0.65, 0.9)),
}
RGBA = {key: np.array(v[2], np.float32) for key, v in PALETTE.items()}
LEGEND_SECONDS = 2.0  # of video time: the legend shows over the first frames


def legend(*, ghost: str | None, overlays: frozenset[str] | set[str],
           ground: Any = None) -> list[tuple[str, tuple[float, ...]]]:
    """(text, RGBA) per overlay drawn: what the video's legend lists, in order, then what stands
    on the floor (``ground``: a scenario's :class:`~spherebot_mj.scenario.sections.Ground`; its
    patches, obstacles and bumps, in the model's own colours)."""
    drawn = {"axis": "axes" in overlays, "vertical": "axes" in overlays,
             "trail": "trail" in overlays, "target": "target" in overlays,
             "ghost": ghost is not None and "ghost" in overlays,
             "ghost_axis": ghost is not None and "ghost" in overlays and "axes" in overlays}
    out: list[tuple[str, tuple[float, ...]]] = []
    for key, (what, _, rgba) in PALETTE.items():
        if drawn[key]:
            text = f"{what} ({ghost})" if key == "ghost" else what
            out.append((text, rgba))
    return out + ground_entries(ground)


def ground_entries(ground: Any) -> list[tuple[str, tuple[float, ...]]]:
    """The legend's lines for a floor's patches, obstacles and bumps (none for a plain floor)."""
    if ground is None or ground.plain:
        return []
    from ..sim.model import BUMP_RGBA, OBSTACLE_RGBA, PATCH_RGBA

    out: list[tuple[str, tuple[float, ...]]] = []
    if ground.patches:
        more = ", ..." if len(ground.patches) > 3 else ""
        mus = ", ".join(f"{p[4]:g}" for p in ground.patches[:3]) + more
        out.append((f"floor of friction {mus}", PATCH_RGBA))
    if ground.obstacles:
        out.append(("obstacle" + ("s" if len(ground.obstacles) > 1 else ""), OBSTACLE_RGBA))
    if ground.roughness_amplitude:
        out.append((f"bumps up to {ground.roughness_amplitude * 100:g} cm", BUMP_RGBA))
    if ground.heightfield is not None and ground.heightfield_size is not None:
        out.append((f"height field up to {ground.heightfield_size[2] * 100:g} cm", BUMP_RGBA))
    return out


def caption(ghost: str = "the paper's model") -> str:
    """One sentence per overlay, for a report under a video: 'vermillion arrow: ...'."""
    shape = {"axis": "arrow", "vertical": "line", "trail": "line", "target": "disc",
             "ghost": "translucent ball", "ghost_axis": "arrow"}
    parts = []
    for key, (what, colour, _) in PALETTE.items():
        thing = f"{what}, {ghost} replayed alongside" if key == "ghost" else what
        parts.append(f"{colour} {shape[key]}: {thing}")
    return "; ".join(parts) + "."
