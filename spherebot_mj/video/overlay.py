"""What the video draws on top of the scene, computed off the GL path.

* :class:`TextPainter`: the text overlay, composed with numpy from glyphs that PIL
  draws once (PIL on every update cost about a millisecond, this a tenth of it).
* :func:`status_lines` and :func:`fit_status`: the status text laid out on as few lines
  as fit the frame's width (2, 3, or one value per line), in the largest font that fits
  between 7 px and 1/32 of the height; every documented size shows the whole text.
* :func:`trail_path`: the centre's whole stored path, simplified once per video
  (Douglas-Peucker), from which every frame's trail is cut: few line segments, and a
  trail that does not wiggle as the video advances.
"""

from __future__ import annotations

import functools
import math
import os
import textwrap
from typing import Any

import numpy as np

from .. import ground
from ..sim.trajectory import Trajectory

TRAIL_Z = 0.01  # m: the trail is drawn just above the floor
LAYOUTS = ("wide", "medium", "narrow")  # 2 lines, 3 lines, one value per line
MIN_FONT = 7  # px
MAX_TEXT_HEIGHT = 0.4  # of the frame: the most the status text may cover


def status_lines(label: str, t: float, error: float, tilt: float, spin: float, *,
                 layout: str = "wide", columns: int = 200) -> list[str]:
    """The status text of one frame: ``label``, time (s), position error (m), line-of-sight
    tilt (deg) and spin error (rad/s), on the lines of ``layout``; ``label`` is wrapped to
    ``columns`` characters."""
    time = f"t = {t:5.1f} s"
    pos, los = f"position error {error:6.3f} m", f"LOS tilt {tilt:5.1f} deg"
    spn = f"spin error {spin:5.3f} rad/s"
    if layout == "wide":
        return [f"{label}   {time}", f"{pos}   {los}   {spn}"]
    if layout == "medium":
        return [f"{label}   {time}", f"{pos}   {los}", spn]
    return [*textwrap.wrap(label, max(8, columns)), time, pos, los, spn]


@functools.lru_cache(maxsize=16)
def painter(size: int) -> TextPainter:
    """The :class:`TextPainter` of a font size (px), made once."""
    return TextPainter(size)


@functools.lru_cache(maxsize=64)
def fit_status(width: int, height: int, label: str) -> tuple[TextPainter, str]:
    """(painter, layout) of the largest font (from 1/32 of ``height``, at least
    :data:`MIN_FONT` px) and the fewest lines whose status text fits a ``width`` x
    ``height`` frame: its widest line within the width, its lines within
    :data:`MAX_TEXT_HEIGHT` of the height. Falls back to the smallest font, narrow."""
    start = max(9, min(height // 32, width // 48))
    sample = (0.0, 10.0, 180.0, 10.0)  # the widest values the fixed formats print
    for size in range(start, MIN_FONT - 1, -1):
        p = painter(size)
        columns = (width - 2 * p.PAD) // p.cw
        for layout in LAYOUTS:
            lines = status_lines(label, *sample, layout=layout, columns=columns)
            if p.size_of(lines)[1] <= width and p.size_of(lines)[0] <= MAX_TEXT_HEIGHT * height:
                return p, layout
    return painter(MIN_FONT), "narrow"


def status_layout(width: int, height: int, label: str) -> tuple[TextPainter, str, int]:
    """(painter, layout, columns) of :func:`fit_status`, with the characters a line holds."""
    p, layout = fit_status(width, height, label)
    return p, layout, (width - 2 * p.PAD) // p.cw


MAX_LEGEND_HEIGHT = 0.3  # of the frame: the most the legend may cover


def fit_legend(p: TextPainter, entries: list[tuple[str, tuple[float, ...]]], width: int,
               height: int) -> np.ndarray | None:
    """The legend patch in one column, or two where one would cover over
    :data:`MAX_LEGEND_HEIGHT` of the height and two fit the width; in ``p``'s font, or the
    smallest if that fits better. None where none fits: no legend (e.g. at 160 x 120)."""
    for q in (p, painter(MIN_FONT)):
        for columns in (1, 2):
            patch = q.legend(entries, columns=columns)
            if patch.shape[0] <= MAX_LEGEND_HEIGHT * height and patch.shape[1] <= width:
                return patch
    return None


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
    return tr.t[keep], np.column_stack([xy[keep], trail_height(xy[keep], tr.scenario.ground.normal)])


def trail_height(xy: np.ndarray, n: tuple[float, float, float]) -> np.ndarray:
    """z (...,) of the trail over the centres (..., 2): :data:`TRAIL_Z` above the floor's plane
    (of normal n), measured along the normal."""
    xy = np.asarray(xy, dtype=float)
    return ground.height(xy[..., 0], xy[..., 1], n) + TRAIL_Z / n[2]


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

    def size_of(self, lines: list[str]) -> tuple[int, int]:
        """(height, width) px of the patch of ``lines``."""
        n = max(len(line) for line in lines)
        return (2 * self.PAD + len(lines) * self.ch + (len(lines) - 1) * self.SPACING,
                2 * self.PAD + n * self.cw)

    def legend(self, entries: list[tuple[str, tuple[float, ...]]], *, columns: int = 1) -> np.ndarray:
        """(h, w, 3) uint8: each (text, RGBA) entry after a swatch of its colour, in
        ``columns`` columns (filled row by row)."""
        rows = -(-len(entries) // columns)
        cell = 3 + max(len(text) for text, _ in entries) + 2  # characters per column
        row = [entries[j * columns:(j + 1) * columns] for j in range(rows)]
        lines = ["".join(f"   {text:<{cell - 3}}" for text, _ in r).rstrip() for r in row]
        img = self.patch("\n".join(lines))
        for i, (_, rgba) in enumerate(entries):
            y = self.PAD + (i // columns) * (self.ch + self.SPACING)
            x = self.PAD + (i % columns) * cell * self.cw
            img[y + self.ch // 5:y + self.ch - self.ch // 5, x:x + 2 * self.cw] = (
                np.array(rgba[:3]) * 255).astype(np.uint8)
        return img

    def patch(self, text: str) -> np.ndarray:
        """(h, w, 3) uint8: ``text`` (lines split at newlines), dark on a light box."""
        lines = text.split("\n")
        alpha = np.zeros(self.size_of(lines), np.float32)
        for j, line in enumerate(lines):
            codes = np.frombuffer(line.encode("ascii", "replace"), np.uint8).astype(int)
            codes = np.where((codes >= self.FIRST) & (codes < self.LAST), codes, ord("?")) - self.FIRST
            glyphs = self.atlas[codes]  # (L, ch, cw)
            y = self.PAD + j * (self.ch + self.SPACING)
            alpha[y:y + self.ch, self.PAD:self.PAD + len(codes) * self.cw] = (
                glyphs.transpose(1, 0, 2).reshape(self.ch, -1))
        grey = self.PAPER + (self.INK - self.PAPER) * alpha
        return np.repeat(grey.astype(np.uint8)[:, :, None], 3, axis=2)
