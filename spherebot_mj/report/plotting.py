"""How the validation report's figures are laid out and saved (matplotlib, Agg): a layout fixed
in inches (each figure says how big its axes are and the room around them), one draw per PNG,
and log axes labelled in plain text (10⁻³), without mathtext.

``bbox_inches="tight"`` and matplotlib's layout engines draw a figure twice (once to measure
it, once to save it), and mathtext parsed each log tick label (``$\\mathdefault{10^{-3}}$``)
with pyparsing; together more than half a figure's time. What a fixed layout gives up, a figure
fitting itself to longer labels, the report's tests check instead (:func:`outside`,
:func:`overlaps`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import LogFormatterSciNotation  # noqa: E402

DPI = 110  # pixels per inch of the PNGs
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
_MATH = (r"$\mathdefault{", "}$")


def subplots(nrows: int = 1, ncols: int = 1, *, axes: tuple[float, float],
             margins: tuple[float, float, float, float], gaps: tuple[float, float] = (0.0, 0.0),
             **kw: Any) -> tuple[Any, Any]:
    """``plt.subplots`` on a layout fixed in inches, as big as it says: each axes ``axes`` =
    (width, height) (their mean, with ``gridspec_kw``'s width ratios), ``margins`` = (left,
    bottom, right, top) around them for the tick labels, axis labels, titles and suptitle, and
    ``gaps`` = (across, down) between them, for the labels of the axes beside and below."""
    (w, h), (left, bottom, right, top), (across, down) = axes, margins, gaps
    width = left + ncols * w + (ncols - 1) * across + right
    height = bottom + nrows * h + (nrows - 1) * down + top
    grid = {"left": left / width, "right": 1 - right / width, "bottom": bottom / height,
            "top": 1 - top / height, "wspace": across / w, "hspace": down / h, **kw.pop("gridspec_kw", {})}
    return plt.subplots(nrows, ncols, figsize=(width, height), dpi=DPI, gridspec_kw=grid, **kw)


def save(fig: Any, path: Path, *, tight: bool = False) -> Path:
    """Draw ``fig`` once into the PNG ``path`` (its log axes labelled in plain text), close it,
    and return ``path``. ``tight``: cropped to what is drawn (a second draw, to measure it), for
    a figure whose axes shrink to their data's aspect."""
    plain_log_labels(fig)
    fig.savefig(path, dpi=DPI, **({"bbox_inches": "tight"} if tight else {}))
    plt.close(fig)
    return path


def outside(fig: Any) -> tuple[float, float, float, float]:
    """How far (inches) what ``fig`` draws reaches beyond its (left, bottom, right, top) edges:
    negative where it stays inside. Draws the figure to measure it (for tests and checks)."""
    fig.canvas.draw()
    bb = fig.get_tightbbox(fig.canvas.get_renderer())
    width, height = fig.get_size_inches()
    return (-bb.x0, -bb.y0, bb.x1 - width, bb.y1 - height)


def overlaps(fig: Any) -> list[tuple[int, int]]:
    """The pairs (i, j) of ``fig.axes`` where axes i's labels, ticks or title reach into axes j's
    plot area (for tests and checks; after :func:`outside` or a draw)."""
    renderer = fig.canvas.get_renderer()
    found = []
    for i, a in enumerate(fig.axes):
        bb = a.get_tightbbox(renderer)
        for j, b in enumerate(fig.axes):
            if i != j and b not in a.child_axes and a not in b.child_axes and bb.overlaps(b.bbox):
                found.append((i, j))
    return found


class PlainLogFormatter(LogFormatterSciNotation):
    """The labels of matplotlib's log-axis formatter (the same ticks labelled, the same values),
    as plain text: ``10⁻³`` and ``2×10⁻³`` for its mathtext ``10^{-3}`` and ``2\\times10^{-3}``."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return plain(super().__call__(x, pos))


def plain(label: str) -> str:
    """A mathtext label of :class:`LogFormatterSciNotation` (``$\\mathdefault{2\\times10^{-3}}$``)
    in plain text (``2×10⁻³``); any other label as it is."""
    start, end = _MATH
    if not (label.startswith(start) and label.endswith(end)):
        return label
    mantissa, _, exponent = label[len(start):-len(end)].partition("^{")
    return (mantissa.replace(r"\times", "×").replace("-", "\N{MINUS SIGN}")
            + exponent.removesuffix("}").translate(_SUPERSCRIPT))


def plain_log_labels(fig: Any) -> None:
    """Every axis of ``fig`` that matplotlib's log formatter labels (major and minor ticks, a
    secondary axis included) labelled by :class:`PlainLogFormatter` instead, with its settings."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for get, put in ((axis.get_major_formatter, axis.set_major_formatter),
                             (axis.get_minor_formatter, axis.set_minor_formatter)):
                f = get()
                if type(f) is LogFormatterSciNotation:
                    put(PlainLogFormatter(getattr(f, "_base", 10.0), labelOnlyBase=f.labelOnlyBase,
                                          minor_thresholds=f.minor_thresholds,
                                          linthresh=getattr(f, "_linthresh", None)))
