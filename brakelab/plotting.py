"""Figure style and deterministic rendering shared by the design diagrams and the report.

Figures are built on :class:`matplotlib.figure.Figure` (no pyplot state). Rendering fixes
what would otherwise change from one run to the next: the SVG id salt and the date and
software metadata, so the same inputs give the same bytes. (Constrained layout is redone at
each render and may move by a rounding error from the previous one: render a figure built
the same way, in the same order, to get the same bytes.)
"""

from __future__ import annotations

import gc
import io
import os
from contextlib import contextmanager

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure

# Readable in print: large enough type, thick lines, dashes that survive greyscale.
STYLE = {
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.titley": 1.0,  # fixed title position: no costly search for a free spot at each draw
    "axes.titlepad": 4.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "lines.linewidth": 1.6,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "figure.dpi": 100.0,
    "savefig.bbox": "standard",
    "svg.hashsalt": "brakelab",
    "svg.fonttype": "path",
    "path.simplify": True,
    "agg.path.chunksize": 20000,
}

# Colour-blind safe (Okabe-Ito), with line styles so a greyscale print still tells them apart.
COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#999999")
DASHES = ("-", "--", "-.", ":")
WHEEL_COLOURS = {"fl": "#0072B2", "fr": "#56B4E9", "rl": "#D55E00", "rr": "#E69F00"}

PNG_DPI = 130
_METADATA = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": "brakelab"},
}
_EXTRA = {"png": {"pil_kwargs": {"compress_level": 1}}, "svg": {}}  # fast zlib level: 10 % larger, 4x faster


@contextmanager
def style():
    """Context in which figures are built and rendered."""
    with matplotlib.rc_context(STYLE):
        yield


@contextmanager
def figure_garbage():
    """Context in which figures are drawn one after the other, with the automatic garbage
    collection off; it yields ``collect()``, to call once a figure is dropped: it frees that
    figure (a cycle of some 50,000 objects) in one pass over what was made since. Automatic
    collections would instead have traversed each figure many times over, and with it, at each
    full collection, the 200,000+ objects a report of 1000 runs holds (0.1 s a run view)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield lambda: gc.collect(0)  # automatic collection off: all made since is in generation 0
    finally:
        if enabled:
            gc.enable()


def new_figure(width_in: float = 7.0, height_in: float = 4.2, constrained: bool = True) -> Figure:
    """A blank figure of the given size [in] (build it inside :func:`style`). Without
    ``constrained`` layout the caller places the axes (one draw less when rendering)."""
    return Figure(figsize=(width_in, height_in), layout="constrained" if constrained else None)


# --- text layout kept from one figure to the next ----------------------------------------------
# matplotlib (3.11, with its text shaping) spends 0.4 ms laying out "0.25" and 3 ms a panel title,
# at each measurement and again at each draw, and keeps the measurements only as long as its
# renderer, i.e. one figure. The report draws the same tick labels, titles and legend entries in
# every run view: the layouts are kept here, per process, keyed by everything they depend on
# (string, font file and size, dpi, hinting), so the pixels are those matplotlib would draw.
_LAYOUT_MEMO_MAX = 20000  # entries of each memo; cleared when full (a few MB)
_metrics_memo: dict = {}
_layout_memo: dict = {}


def _forget_layouts() -> None:
    """After a fork, in the child: the glyph layouts refer to the parent's FT2Font objects, which
    read their font files through file descriptors the two processes share, one file offset for
    both; a child drawing from them while the parent draws read each other's glyph data
    ("invalid outline", "too many hints", "raster overflow"). matplotlib clears its own font
    cache at a fork for the same reason, though not mathtext's parses, whose glyphs hold fonts
    too: those are cleared here as well. The measurements are numbers: they stay."""
    _layout_memo.clear()
    from matplotlib.mathtext import MathTextParser

    parses = getattr(MathTextParser, "_parse_cached", None)
    if parses is not None and hasattr(parses, "cache_clear"):
        parses.cache_clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_layouts)


def _rc_text_key() -> tuple:
    rc = matplotlib.rcParams
    return rc["text.hinting"], rc["text.hinting_factor"], rc["text.kerning_factor"]


def _remember(memo: dict, key, compute):
    try:
        return memo[key]
    except KeyError:
        pass
    if len(memo) >= _LAYOUT_MEMO_MAX:
        memo.clear()
    value = memo[key] = compute()
    return value


class _MemoFont:
    """An FT2Font as the renderer prepared it (cleared, sized), whose glyph layout of a string
    is remembered; everything else goes to the font itself."""

    __slots__ = ("_font", "_key")

    def __init__(self, font, key: tuple) -> None:
        self._font = font
        self._key = key

    def _layout(self, text, *args, **kwargs):
        key = (self._font, self._key, text, args, tuple((k, _hashable(v)) for k, v in sorted(kwargs.items())))
        return _remember(_layout_memo, key, lambda: tuple(self._font._layout(text, *args, **kwargs)))

    def __getattr__(self, name):
        return getattr(self._font, name)


def _hashable(v):
    return tuple(v) if isinstance(v, list) else v


# matplotlib >= 3.11 draws text from FT2Font._layout's glyphs (before, the renderer handed the
# font itself to its C++ part, which a wrapper would not pass for)
_GLYPH_LAYOUT = hasattr(RendererAgg, "_draw_text_glyphs_and_boxes")


class _MemoRenderer(RendererAgg):
    """Agg renderer that keeps text measurements and glyph layouts across figures."""

    def _prepare_font(self, font_prop):
        font = super()._prepare_font(font_prop)
        if not _GLYPH_LAYOUT or not hasattr(font, "_layout"):  # an older matplotlib draws the font itself
            return font
        return _MemoFont(font, (font_prop.get_size_in_points(), self.dpi))

    def get_text_width_height_descent(self, s, prop, ismath):
        if ismath:  # mathtext and TeX keep their own caches
            return super().get_text_width_height_descent(s, prop, ismath)
        key = (s, _prop_key(prop), self.dpi, _rc_text_key())
        return _remember(_metrics_memo, key, lambda: super(_MemoRenderer, self).get_text_width_height_descent(
            s, prop, ismath))


def _prop_key(prop) -> tuple:
    # what FontProperties.__hash__ hashes, as a value (a hash alone could collide)
    return (tuple(prop.get_family()), prop.get_slant(), prop.get_variant(), prop.get_weight(),
            prop.get_stretch(), prop.get_size_in_points(), prop.get_file(), prop.get_math_fontfamily())


class _Canvas(FigureCanvasAgg):
    def get_renderer(self):
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if self._lastKey != key:
            self.renderer = _MemoRenderer(w, h, self.figure.dpi)
            self._lastKey = key
        return self.renderer


def _canvas(fig: Figure) -> None:
    """Draw ``fig`` with the renderer that keeps text layouts (once per figure)."""
    if not isinstance(fig.canvas, _Canvas):
        _Canvas(fig)


def render_rgba(fig: Figure) -> tuple[int, int, bytes]:
    """(width, height [px], RGBA bytes) of the figure as :func:`render` draws it as PNG, the same
    pixels without the PNG encoding (for a caller that encodes the image itself)."""
    _canvas(fig)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="rgba", dpi=PNG_DPI)
    data = buf.getvalue()
    # matplotlib truncates its own size in pixels (inches x dpi), which may lie an ulp either side
    # of this product: of the two candidates per side, the pair that holds the bytes
    sizes = [(w, h) for w in _pixels(fig.get_figwidth()) for h in _pixels(fig.get_figheight())
             if w * h * 4 == len(data)]
    if len(sizes) != 1:  # pragma: no cover - matplotlib sized the canvas otherwise
        raise ValueError(f"raw figure of {len(data)} bytes: size in pixels not found")
    return sizes[0][0], sizes[0][1], data


def _pixels(inches: float) -> list[int]:
    x = inches * PNG_DPI
    return sorted({int(x), int(round(x))})


def render(fig: Figure, fmt: str) -> bytes:
    """The figure as PNG or SVG bytes, identical for identical figures."""
    if fmt not in _METADATA:
        raise ValueError(f"unsupported figure format {fmt!r}")
    _canvas(fig)
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format=fmt, dpi=PNG_DPI, metadata=_METADATA[fmt], **_EXTRA[fmt])
    return buf.getvalue()
