"""The run views' drawing shortcuts (issue 13: 1000-run campaigns fast) change no pixel: the
time-series figure reused from one run to the next draws the PNG a new figure draws, and the
text layouts kept across figures are those matplotlib computes afresh. Synthetic series, drawn
by the real figure code."""

from __future__ import annotations

import numpy as np
import pytest

from brakelab import plotting
from brakelab.plotting import new_figure, style
from brakelab.report import plots
from brakelab.report.views import report_png


def _series(seed: int, t_end_s: float = 2.0, scale: float = 1.0, lockups: bool = True) -> plots.RunSeries:
    rng = np.random.default_rng(seed)
    s = plots.RunSeries()
    t = np.linspace(0.0, t_end_s, 300)
    for key in plots.RUN_PANELS:
        s.add(key, "estimate", t, scale * np.cumsum(rng.normal(size=t.size)), "estimate")
        for w in plots.WHEELS:
            s.add(key, f"truth {w}", t, scale * rng.normal(size=t.size), "truth")
        s.add(key, "measured", t, scale * (1.0 + rng.normal(size=t.size)), "measured")
    s.spans = [(0.2 * t_end_s, 0.6 * t_end_s, "event 0")]
    s.lockups = [("fl", 0.3 * t_end_s, 0.5 * t_end_s)] if lockups else []
    return s


def _without(s: plots.RunSeries, panel: str) -> plots.RunSeries:
    out = plots.RunSeries(dict(s.lines), list(s.spans), list(s.lockups))
    out.lines.pop(panel)
    return out


def test_a_reused_run_figure_draws_what_a_new_one_draws():
    cases = {
        "a": _series(1),
        "longer, larger": _series(2, t_end_s=9.0, scale=300.0),
        "no lock-up": _series(3, lockups=False),
        "an empty panel": _without(_series(4), "disc"),
        "nothing": plots.RunSeries(),
    }
    new = {name: report_png(plots.run_figure(s, name)) for name, s in cases.items()}
    assert len(set(new.values())) == len(cases)  # the cases do draw differently
    for order in (list(cases), ["a", "nothing", "a", "longer, larger", "a"]):
        for name in order:
            assert report_png(plots.run_figure(cases[name], name, reuse=True)) == new[name], (order, name)


def _text_figure():
    with style():
        fig = new_figure(4.0, 2.0)
        ax = fig.add_subplot()
        ax.plot([0.0, 1.0], [0.0, 2.5], label="speed [m/s]")
        for k, size in enumerate((6.5, 8.0, 11.0)):  # one string at three sizes: three layouts
            ax.text(0.1, 0.3 * k, "wheel x r FL", fontsize=size)
        ax.set_title("Friction against slip", loc="left")
        ax.legend()
    return fig


@pytest.mark.parametrize("warm", [False, True])
def test_text_layouts_kept_across_figures_are_matplotlibs(monkeypatch, warm):
    monkeypatch.setattr(plotting, "_metrics_memo", {})
    monkeypatch.setattr(plotting, "_layout_memo", {})
    first = report_png(_text_figure())  # computed afresh
    assert plotting._layout_memo and plotting._metrics_memo
    if not warm:
        plotting._metrics_memo.clear()
        plotting._layout_memo.clear()
    assert report_png(_text_figure()) == first
    # and the layouts are those of a plain Agg canvas, which keeps none
    fig = _text_figure()
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="rgba", dpi=plotting.PNG_DPI)
    assert plotting.render_rgba(_text_figure())[2] == buf.getvalue()


def _plain_agg_rgba(fig) -> bytes:
    """The figure drawn as matplotlib draws it: a plain Agg canvas (no memo), savefig's own
    layout (two draws for a figure with a layout engine)."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="rgba", dpi=plotting.PNG_DPI)
    return buf.getvalue()


def _glyph_figure(shift: float, layout: bool = True):
    """Text of every kind the report draws (horizontal, rotated, mathtext, not antialiased, in
    a legend), at positions that move by ``shift`` [in]: the same glyphs at other whole and
    fractional pixels."""
    with style():
        fig = new_figure(4.0 + shift, 3.0, constrained=layout)
        ax = fig.add_subplot()
        ax.plot([0.0, 1.0 + shift], [0.0, 2.5], label="wheel x r FL")
        ax.set_ylabel("deceleration [m/s$^2$]")
        ax.set_xlabel("time from log start [s]")
        for k in range(4):
            ax.text(0.05 + 0.013 * k + shift / 7, 0.2 + 0.17 * k, "event 0 0.25", transform=ax.transAxes,
                    antialiased=k != 2, rotation=(0, 90, 30, 0)[k], fontsize=6.5 + k)
        ax.set_title("Friction against slip", loc="left")
        ax.legend(loc="lower right")
        if not layout:
            fig.subplots_adjust(left=0.2, bottom=0.2)
    return fig


@pytest.mark.parametrize("layout", [True, False])
def test_kept_glyph_bitmaps_and_one_layout_draw_matplotlibs_pixels(monkeypatch, layout):
    monkeypatch.setattr(plotting, "_glyph_memo", {})
    shifts = (0.0, 0.37, 1.0 / plotting.PNG_DPI, 0.0)  # the last: the same figure with a warm memo
    got = [plotting.render_rgba(_glyph_figure(s, layout)) for s in shifts]
    assert plotting._glyph_memo
    for shift, (_w, _h, rgba) in zip(shifts, got):
        assert rgba == _plain_agg_rgba(_glyph_figure(shift, layout)), shift
    assert got[0] == got[-1]


def test_a_figure_drawn_once_keeps_its_layout_engine():
    fig = _glyph_figure(0.0)
    engine = fig.get_layout_engine()
    first = report_png(fig)
    assert fig.get_layout_engine() is engine
    assert report_png(fig) == first
    assert plotting.render(fig, "png")[:8] == b"\x89PNG\r\n\x1a\n"
    assert fig.get_layout_engine() is engine


def _legend_figure(labels, colour: str = "C0", inside: bool = False, under: bool = False):
    with style():
        fig = new_figure(4.0, 2.0, constrained=False)
        fig.subplots_adjust(left=0.1, right=0.6)
        ax = fig.add_subplot()
        for k, label in enumerate(labels):
            ax.plot([0.0, 1.0], [k, k + 1.0], label=label, color=colour, lw=1.0 + k, ls=("-", "--", ":")[k % 3])
        if under:  # drawn before the legend, where it goes
            ax.text(1.04, 0.93, "under", transform=ax.transAxes, clip_on=False, zorder=1)
        place = {"loc": "upper right"} if inside else {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0)}
        plotting.kept_legend(ax, fontsize=6.5, **place)
    return fig


def test_kept_legends_draw_matplotlibs_pixels(monkeypatch):
    """A legend drawn again from its kept pixels only where the same legend was drawn, at the same
    place on the same plain background; every figure as matplotlib draws it."""
    from matplotlib.legend import Legend

    monkeypatch.setattr(plotting, "_legend_memo", {})
    drawn = []
    draw = Legend.draw
    monkeypatch.setattr(Legend, "draw", lambda self, renderer: drawn.append(self) or draw(self, renderer))
    cases = [
        (["estimate", "truth"], "C0", False),
        (["estimate", "truth"], "C0", False),  # the same: from the kept pixels
        (["estimate", "truht"], "C0", False),  # another label
        (["estimate", "truth"], "C1", False),  # another colour
        (["estimate", "truth", "GNSS"], "C0", False),  # another entry
        (["estimate", "truth"], "C0", True),  # on the grid and the lines: not plain, never kept
        (["estimate", "truth"], "C0", True),
        (["estimate", "truth"], "C0", False, True),  # a kept legend, on something else drawn there first
    ]
    for k, (labels, colour, *where) in enumerate(cases):
        before = len(drawn)
        got = plotting.render_rgba(_legend_figure(labels, colour, *where))[2]
        assert (len(drawn) > before) == (k != 1), k  # matplotlib's draw, but for the repeated legend
        assert got == _plain_agg_rgba(_legend_figure(labels, colour, *where)), k
    assert len(plotting._legend_memo) == 4


def test_another_matplotlib_draws_without_the_memos():
    """The memos reproduce private parts of matplotlib 3.11's Agg drawing: on another version
    (here one that says it is 3.12) matplotlib draws everything itself, and a run view still
    renders."""
    import subprocess
    import sys

    code = (
        "import matplotlib; matplotlib.__version__ = '3.12.0'\n"
        "import brakelab.plotting as p\n"
        "assert not p.MEMO_DRAWING\n"
        "assert '_draw_text_glyphs_and_boxes' not in vars(p._MemoRenderer)\n"
        "fig = p.new_figure(4.0, 3.0); ax = fig.add_subplot(); ax.plot([0, 1], [0, 1], label='a')\n"
        "p.kept_legend(ax, loc='upper left'); fig.suptitle('t')\n"
        "png = p.render(fig, 'png'); assert png[:8] == b'\\x89PNG\\r\\n\\x1a\\n'\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_matplotlib_of_this_machine_draws_with_the_memos():
    import matplotlib

    import brakelab.plotting as p

    assert p.MEMO_DRAWING == matplotlib.__version__.startswith("3.11.")
