"""What the video draws on top of the scene, computed off the GL path.

* :class:`TextPainter`: the text overlay, composed with numpy from glyphs that PIL
  draws once (PIL on every update cost about a millisecond, this a tenth of it).
* :func:`trail_path`: the centre's whole stored path, simplified once per video
  (Douglas-Peucker), from which every frame's trail is cut: few line segments, and a
  trail that does not wiggle as the video advances.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..sim.trajectory import Trajectory

TRAIL_Z = 0.01  # m: the trail is drawn just above the floor


def simplify(xy: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the vertices of the polyline ``xy`` (N, 2) that Douglas-Peucker keeps:
    the simplified line stays within ``tolerance`` of every dropped vertex."""
    keep = np.zeros(len(xy), bool)
    keep[[0, -1]] = True
    stack = [(0, len(xy) - 1)]
    while stack:
        a, b = stack.pop()
        if b <= a + 1:
            continue
        d = xy[b] - xy[a]
        rel = xy[a + 1:b] - xy[a]
        n = math.hypot(d[0], d[1])
        dist = (np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0]) / n if n > 0
                else np.hypot(rel[:, 0], rel[:, 1]))
        i = int(np.argmax(dist))
        if dist[i] > tolerance:
            keep[a + 1 + i] = True
            stack += [(a, a + 1 + i), (a + 1 + i, b)]
    return np.flatnonzero(keep)


def trail_path(tr: Trajectory, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """(times (V,), points (V, 3)): the centre's whole path at full sample resolution,
    simplified to within r / 80 (5 mm for the paper's ball; coarser if needed to stay
    within ``max_points`` vertices). Drawn once per video: a steady trail, few lines."""
    xy = tr.position[:, :2]
    tolerance = tr.scenario.robot.radius / 80
    keep = simplify(xy, tolerance)
    while len(keep) > max(2, max_points):
        tolerance *= 1.5
        keep = simplify(xy, tolerance)
    return tr.t[keep], np.column_stack([xy[keep], np.full(len(keep), TRAIL_Z)])


class TextPainter:
    """Text in a monospaced font, composed from glyphs drawn once (PIL) into an atlas.

    Drawing text with PIL on every update cost about a millisecond; composing the
    pre-drawn glyphs with numpy costs a tenth of that.
    """

    FIRST, LAST = 32, 127  # printable ASCII; anything else is drawn as "?"
    PAD, SPACING = 6, 4  # pixels: margin, and between lines
    INK, PAPER = 20.0, 245.0

    def __init__(self, size: int):
        import matplotlib
        from PIL import Image, ImageDraw, ImageFont

        path = os.path.join(matplotlib.get_data_path(), "fonts", "ttf", "DejaVuSansMono.ttf")
        font: Any = (ImageFont.truetype(path, size, layout_engine=ImageFont.Layout.BASIC)
                     if os.path.exists(path) else ImageFont.load_default())
        chars = [chr(c) for c in range(self.FIRST, self.LAST)]
        ascent, descent = font.getmetrics()
        self.ch = int(ascent + descent)
        self.cw = int(np.ceil(max(font.getlength(c) for c in chars)))
        atlas = np.zeros((len(chars), self.ch, self.cw), np.float32)
        for i, c in enumerate(chars):
            glyph = Image.new("L", (self.cw, self.ch), 0)
            ImageDraw.Draw(glyph).text((0, 0), c, fill=255, font=font)
            atlas[i] = np.asarray(glyph, np.float32) / 255.0
        self.atlas = atlas

    def patch(self, text: str) -> np.ndarray:
        """(h, w, 3) uint8: ``text`` (lines split at newlines), dark on a light box."""
        lines = text.split("\n")
        n = max(len(line) for line in lines)
        h = 2 * self.PAD + len(lines) * self.ch + (len(lines) - 1) * self.SPACING
        alpha = np.zeros((h, 2 * self.PAD + n * self.cw), np.float32)
        for j, line in enumerate(lines):
            codes = np.frombuffer(line.encode("ascii", "replace"), np.uint8).astype(int)
            codes = np.where((codes >= self.FIRST) & (codes < self.LAST), codes, ord("?")) - self.FIRST
            glyphs = self.atlas[codes]  # (L, ch, cw)
            y = self.PAD + j * (self.ch + self.SPACING)
            alpha[y:y + self.ch, self.PAD:self.PAD + len(codes) * self.cw] = (
                glyphs.transpose(1, 0, 2).reshape(self.ch, -1))
        grey = self.PAPER + (self.INK - self.PAPER) * alpha
        return np.repeat(grey.astype(np.uint8)[:, :, None], 3, axis=2)
