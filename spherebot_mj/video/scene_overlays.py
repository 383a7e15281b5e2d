"""The overlays drawn into a MuJoCo scene (``mjvScene``): line of sight, vertical, trail
and ghost ball. One drawing for offscreen frames (:mod:`.render`, the renderer's scene)
and the live viewer (:mod:`.viewer`, its ``user_scn``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .palette import RGBA

if TYPE_CHECKING:
    from .poses import Poses

TRAIL_PX = 3.0  # trail line width, pixels


class SceneOverlays:
    """Adds overlay geoms to ``scene`` after what is there (``scene.ngeom`` onwards).

    ``radius``: the ball's, m; ``px``: the axis line width, pixels.
    """

    def __init__(self, scene: Any, *, radius: float, px: float):
        import mujoco

        self._mj, self.scene, self.radius, self.px = mujoco, scene, radius, px
        self._zero3, self._eye9 = np.zeros(3), np.eye(3).ravel()

    def _geom(self, kind: int, size: Any, pos: Any, mat: Any, rgba: np.ndarray) -> Any:
        scene = self.scene
        if scene.ngeom >= scene.maxgeom:
            return None
        g = scene.geoms[scene.ngeom]
        self._mj.mjv_initGeom(g, kind, size, pos, mat, rgba)
        scene.ngeom += 1
        return g

    def _connector(self, kind: int, width: float, a: Any, b: Any, rgba: np.ndarray) -> None:
        """A segment from a to b, float64 arrays (3,)."""
        g = self._geom(kind, self._zero3, self._zero3, self._eye9, rgba)
        if g is not None:
            self._mj.mjv_connector(g, kind, width, a, b)

    def _arrow(self, start: Any, end: Any, rgba: np.ndarray, width_px: float) -> None:
        """An axis: a thick line (lines are cheap in software GL; tessellated tips are not)."""
        self._connector(self._mj.mjtGeom.mjGEOM_LINE, width_px, start, end, rgba)

    def draw(self, p: Poses, k: int, *, ghost: Poses | None, overlays: frozenset[str] | set[str]) -> None:
        """The overlays of frame ``k`` of ``p`` (and of the ghost's frame ``k``)."""
        mj, r, ov = self._mj, self.radius, overlays
        c = p.position[k]
        if "trail" in ov and k > 0:
            pts = p.trail(k)
            line = mj.mjtGeom.mjGEOM_LINE  # lines: far cheaper than capsules in software GL
            for j in range(len(pts) - 1):
                self._connector(line, TRAIL_PX, pts[j], pts[j + 1], RGBA["trail"])
        if "ghost" in ov and ghost is not None:
            Rg, gc = ghost.rotation[k], ghost.position[k]
            self._geom(mj.mjtGeom.mjGEOM_SPHERE, np.full(3, r), gc, Rg.ravel(), RGBA["ghost"])
            if "axes" in ov:
                self._arrow(gc, gc + 1.8 * r * Rg[:, 2], RGBA["ghost_axis"], 1.5 * self.px)
        if "axes" in ov:
            R = p.rotation[k]
            self._arrow(c, c + 1.9 * r * R[:, 2], RGBA["axis"], 2.5 * self.px)
            self._arrow(c, c + np.array([0.0, 0.0, 1.5 * r]), RGBA["vertical"], 1.5 * self.px)
