"""The report's figure layout: plain log labels that say what matplotlib's mathtext ones say,
a layout as big as it says, and the checks that find a label the layout has no room for."""

import numpy as np
import pytest
from matplotlib.ticker import LogFormatterSciNotation

from spherebot_mj.report import plotting

_DIGITS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻−", "0123456789--")


def _value(label):
    """The number a plain label says: 10⁻³, 2×10⁻³."""
    mantissa, _, power = label.partition("×")
    if not power:
        mantissa, power = "1", mantissa
    return float(mantissa.translate(_DIGITS)) * 10.0 ** int(power[2:].translate(_DIGITS))


@pytest.mark.parametrize("lims", [(1e-12, 10.0), (1e-4, 1e-1), (2e-3, 9e-3), (0.5, 3.0)],
                         ids=["13 decades", "3 decades", "under a decade", "about one"])
def test_plain_log_labels_label_the_ticks_mathtext_labels_with_their_values(lims):
    """On major and minor ticks, at several spans (matplotlib labels minor ticks only on short
    ones): the same ticks get a label, and each plain label reads back as its tick's value."""
    fig, ax = plotting.subplots(axes=(4, 3), margins=(0.8, 0.5, 0.1, 0.3))
    ax.semilogy([0, 1], lims)
    ax.set_ylim(*lims)
    fig.canvas.draw()
    axis = ax.yaxis
    before = {which: [(t.get_loc(), t.label1.get_text()) for t in ticks] for which, ticks in
              (("major", axis.get_major_ticks()), ("minor", axis.get_minor_ticks()))}
    plotting.plain_log_labels(fig)
    assert type(axis.get_major_formatter()) is plotting.PlainLogFormatter
    fig.canvas.draw()
    labelled = 0
    for which, ticks in (("major", axis.get_major_ticks()), ("minor", axis.get_minor_ticks())):
        after = [(t.get_loc(), t.label1.get_text()) for t in ticks]
        assert [loc for loc, _ in after] == [loc for loc, _ in before[which]]
        for (loc, plain), (_, math) in zip(after, before[which]):
            assert bool(plain) == bool(math), (loc, plain, math)
            assert "$" not in plain
            if plain:
                assert _value(plain) == pytest.approx(loc, rel=1e-9), (plain, loc)
                labelled += 1
    assert labelled >= 2
    plotting.plt.close(fig)


def test_plain_turns_the_formatters_mathtext_into_text_and_leaves_other_labels():
    f = LogFormatterSciNotation()
    assert plotting.plain(r"$\mathdefault{10^{-3}}$") == "10⁻³"
    assert plotting.plain(r"$\mathdefault{2\times10^{-13}}$") == "2×10⁻¹³"
    assert plotting.plain(r"$\mathdefault{10^{0}}$") == "10⁰"
    assert plotting.plain(f._non_decade_format("", "10", np.log10(3e5), False)) == "3×10⁵"
    assert plotting.plain("0.5") == "0.5" and plotting.plain("") == ""


def test_the_layout_is_as_big_as_it_says_in_inches():
    fig, axes = plotting.subplots(2, 3, axes=(2.0, 1.5), margins=(0.8, 0.5, 0.1, 0.6), gaps=(0.7, 0.4))
    width, height = fig.get_size_inches()
    assert width == pytest.approx(0.8 + 3 * 2.0 + 2 * 0.7 + 0.1)
    assert height == pytest.approx(0.5 + 2 * 1.5 + 0.4 + 0.6)
    assert fig.dpi == plotting.DPI
    first, last = axes[1, 0].get_position(), axes[0, 2].get_position()  # bottom left, top right
    assert first.x0 * width == pytest.approx(0.8) and first.y0 * height == pytest.approx(0.5)
    assert (1 - last.x1) * width == pytest.approx(0.1) and (1 - last.y1) * height == pytest.approx(0.6)
    assert first.width * width == pytest.approx(2.0) and first.height * height == pytest.approx(1.5)
    gap = axes[0, 1].get_position().x0 - axes[0, 0].get_position().x1
    assert gap * width == pytest.approx(0.7)
    plotting.plt.close(fig)


def test_the_checks_find_a_label_with_no_room_and_pass_one_with_room():
    """outside: a y label in a margin too narrow for it reaches beyond the left edge; overlaps:
    tick labels wider than the gap reach into the axes beside."""
    fig, ax = plotting.subplots(axes=(3, 2), margins=(0.8, 0.5, 0.1, 0.3))
    ax.plot([0, 1], [0, 1])
    ax.set_ylabel("metres")
    assert max(plotting.outside(fig)) < 0
    ax.set_ylabel("metres", fontsize=40)
    left, bottom, right, top = plotting.outside(fig)
    assert left > 0 and max(bottom, right, top) < 0
    plotting.plt.close(fig)
    for gap, expected in ((0.05, [(1, 0)]), (1.0, [])):
        fig, (a, b) = plotting.subplots(1, 2, axes=(3, 2), margins=(1.2, 0.5, 0.1, 0.3), gaps=(gap, 0))
        for ax in (a, b):
            ax.plot([0, 1], [0, 123456])
        plotting.outside(fig)
        assert plotting.overlaps(fig) == expected
        plotting.plt.close(fig)


def test_save_draws_once_into_a_png_of_the_figures_size(tmp_path, monkeypatch):
    fig, ax = plotting.subplots(axes=(3, 2), margins=(0.8, 0.5, 0.1, 0.3))
    ax.semilogy([1, 2], [1e-3, 1])
    width, height = fig.get_size_inches()
    draws = []
    real = type(fig).draw
    monkeypatch.setattr(type(fig), "draw", lambda self, r: (draws.append(r), real(self, r)))
    plotting.save(fig, tmp_path / "f.png")
    assert len(draws) == 1
    import matplotlib.image as mpimg

    img = mpimg.imread(tmp_path / "f.png")
    assert img.shape[:2] == (round(height * plotting.DPI), round(width * plotting.DPI))
