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
import math
import os
from contextlib import contextmanager, nullcontext

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.backends.backend_agg import get_hinting_flag as _hinting_flag
from matplotlib.figure import Figure
from matplotlib.colors import to_rgba
from matplotlib.font_manager import fontManager, get_font
from matplotlib.legend import Legend
from matplotlib.lines import Line2D

try:
    from matplotlib.ft2font import RenderMode
except ImportError:  # pragma: no cover - matplotlib < 3.10 draws text without it (and without the glyph memo)
    RenderMode = None

# The kept glyph bitmaps, font metrics and legend pixels below reproduce private parts of
# matplotlib's Agg drawing (``RendererAgg._draw_text_glyphs_and_boxes``, ``FT2Font._render_glyph``,
# ``Text._get_layout``'s font metrics), checked pixel for pixel against a plain Agg canvas on
# matplotlib 3.11 (tests/test_report_figure_reuse.py). On any other version matplotlib draws
# everything itself: the same pictures, without the memos' saving.
MEMO_DRAWING = (tuple(int(p) for p in matplotlib.__version__.split(".")[:2] if p.isdigit()) == (3, 11)
                and RenderMode is not None)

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

    def _draw_text_glyphs_and_boxes(self, gc, x, y, angle, glyphs, boxes):
        """matplotlib's own drawing of glyphs, with each glyph's bitmap kept (see
        :func:`_glyph_bitmap`) instead of rasterised again; the boxes (mathtext's rules) are
        matplotlib's."""
        if angle not in _ROTATIONS:
            _ROTATIONS[angle] = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        cos, sin = _ROTATIONS[angle]
        flags = _hinting_flag()
        mode = RenderMode.NORMAL if gc.get_antialiased() else RenderMode.MONO
        height = self.height
        draw = self._renderer.draw_text_image
        last: dict = {}  # font -> (size, matrix, position) of its last glyph: the state matplotlib leaves it in
        for font, size, glyph_index, slant, extend, dx, dy in glyphs:  # dy is upwards
            matrix = _matrix(cos, sin, slant, extend)
            position = (round(0x40 * (x + dx * cos - dy * sin)),
                        round(0x40 * (height - y + dx * sin + dy * cos)))  # FreeType's y is upwards
            buffer, left, top = _glyph_bitmap(font, size, self.dpi, glyph_index, flags, mode, matrix, position)
            last[font] = size, matrix, position
            draw(buffer, left, int(height) - top + buffer.shape[0], 0, gc)  # y downwards, the bitmap's bottom
        for font, (size, matrix, position) in last.items():
            font.set_size(size, self.dpi)
            font._set_transform(matrix, list(position))
        if boxes:
            super()._draw_text_glyphs_and_boxes(gc, x, y, angle, (), boxes)

    def _get_font_height_metrics(self, prop):
        """(ascent, descent, line gap) [px] of the font, which matplotlib's text layout reads
        from the font's tables at each layout of each text (0.1 ms); kept, computed as
        :meth:`matplotlib.text.Text._get_layout` does without this method."""
        return _remember(_metrics_memo, ("height", _prop_key(prop), self.dpi), lambda: _font_height_metrics(prop, self.dpi))

    def get_text_width_height_descent(self, s, prop, ismath):
        if ismath:  # mathtext and TeX keep their own caches
            return super().get_text_width_height_descent(s, prop, ismath)
        key = (s, _prop_key(prop), self.dpi, _rc_text_key())
        return _remember(_metrics_memo, key, lambda: super(_MemoRenderer, self).get_text_width_height_descent(
            s, prop, ismath))


# --- glyph bitmaps kept from one text to the next ------------------------------------------------
# matplotlib (3.11) rasterises every glyph of every text at every draw (FreeType, 0.1 ms a glyph;
# some 3000 glyphs a run view). A glyph's bitmap depends on the font face, size, dpi, hinting,
# render mode, rotation, and the pen position only through its fraction of a pixel (1/64 px
# steps): a whole pixel more moves the bitmap by that pixel and changes none of its values. The
# bitmaps are kept here, per process, keyed by all of these, the position as its whole pixels'
# remainder; FreeType draws the same bytes. Font files are named by path, not held: a forked child
# may keep them.
_GLYPH_MEMO_MAX = 50000  # entries (some 10-20 MB when full); cleared when full
_glyph_memo: dict = {}
_ROTATIONS: dict = {}  # angle -> (cos, sin)
_MATRICES: dict = {}  # (cos, sin, slant, extend) -> FreeType's 16.16 transform, as matplotlib computes it


def _matrix(cos: float, sin: float, slant: float, extend: float):
    key = cos, sin, slant, extend
    try:
        return _MATRICES[key]
    except KeyError:
        m = (0x10000 * np.array([[cos, -sin], [sin, cos]]) @ [[extend, extend * slant], [0, 1]]).round().astype(int)
        _MATRICES[key] = m
        return m


def _glyph_bitmap(font, size, dpi, glyph_index, flags, mode, matrix, position):
    """(bitmap, left, top) of the glyph with its pen at ``position`` [1/64 px, FreeType's y
    upwards], as ``font._render_glyph`` draws it (a MONO bitmap scaled to 0-255 as matplotlib
    does): rasterised once per fraction of a pixel and kept."""
    px, py = position
    key = (font.fname, font.face_index, size, dpi, glyph_index, flags, mode, _rc_text_key(),
           matrix.tobytes(), px & 0x3F, py & 0x3F)
    try:
        buffer, left, top = _glyph_memo[key]
    except KeyError:
        font.set_size(size, dpi)
        font._set_transform(matrix, [px, py])
        bitmap = font._render_glyph(glyph_index, flags, mode)
        buffer = np.array(bitmap.buffer)  # its own copy
        if mode == RenderMode.MONO:
            buffer *= 0xFF
        left, top = bitmap.left - (px >> 6), bitmap.top - (py >> 6)
        if len(_glyph_memo) >= _GLYPH_MEMO_MAX:
            _glyph_memo.clear()
        _glyph_memo[key] = buffer, left, top
    return buffer, left + (px >> 6), top + (py >> 6)


def _font_height_metrics(prop, dpi: float) -> tuple:
    # matplotlib.text.Text._get_layout (3.11)'s own computation, the same operations
    font = get_font(fontManager._find_fonts_by_props(prop))
    for table_name, linegap_key, ascent_key, descent_key in (
        ("OS/2", "sTypoLineGap", "sTypoAscender", "sTypoDescender"),
        ("hhea", "lineGap", "ascent", "descent"),
    ):
        table = font.get_sfnt_table(table_name)
        if table is None:
            continue
        fontsize = prop.get_size_in_points()
        units_per_em = font.get_sfnt_table("head")["unitsPerEm"]
        scale = 1 / units_per_em * fontsize * dpi / 72
        return table[ascent_key] * scale, -table[descent_key] * scale, table[linegap_key] * scale
    return None, None, None


def _prop_key(prop) -> tuple:
    # what FontProperties.__hash__ hashes, as a value (a hash alone could collide)
    return (tuple(prop.get_family()), prop.get_slant(), prop.get_variant(), prop.get_weight(),
            prop.get_stretch(), prop.get_size_in_points(), prop.get_file(), prop.get_math_fontfamily())


# --- legends whose pixels are kept -------------------------------------------------------------
# A run view's eight legends (40 entries) are the same from one run to the next, at the same place
# of a figure laid out the same, on the figure's plain background, and their layout (offset boxes,
# text extents) is a third of the time of the figure's draw. A :class:`KeptLegend` drawn where one
# with the same entries, style and place was drawn on the same background writes that one's pixels.
_LEGEND_MEMO_MAX = 256
_legend_memo: dict = {}
_LEGEND_MARGIN_PX = 3  # around the legend's extent: antialiasing, line caps; left plain, or nothing is kept


class KeptLegend(Legend):
    """A :class:`matplotlib.legend.Legend` (no frame, shadow nor title, lines as handles, a fixed
    place: not ``loc="best"``) whose pixels are kept: drawn again with the same entries, style,
    place and renderer (size, dpi) on a region of the same plain colour, it writes the pixels it
    drew the first time, the same bytes. Anything else (another kind of legend, a region that
    was not plain, a draw that reached the edge of the kept region, a draw that renders nothing)
    is matplotlib's draw. Make it with :func:`kept_legend`."""

    def draw(self, renderer):
        key = self._pixels_key(renderer)
        if key is None:
            return super().draw(renderer)
        buf = np.asarray(renderer.buffer_rgba())
        kept = _legend_memo.get(key)
        if kept is not None:
            (r0, r1, c0, c1), background, pixels = kept
            region = buf[r0:r1, c0:c1]
            if (region == background).all():
                region[...] = pixels
                self.stale = False
                return
        bbox = self._legend_box.get_window_extent(renderer)
        m = _LEGEND_MARGIN_PX
        height, width = buf.shape[:2]
        r0, r1 = max(0, math.floor(height - bbox.y1) - m), min(height, math.ceil(height - bbox.y0) + m)
        c0, c1 = max(0, math.floor(bbox.x0) - m), min(width, math.ceil(bbox.x1) + m)
        region = buf[r0:r1, c0:c1]
        background = region[0, 0].copy() if region.size else None
        plain = background is not None and bool((region == background).all())
        super().draw(renderer)
        if not plain or r1 - r0 <= 2 * m or c1 - c0 <= 2 * m:
            return
        inner = region[m:-m, m:-m]
        edge_plain = (region == background).all(axis=2)
        edge_plain[m:-m, m:-m] = True
        if not edge_plain.all() or (inner == background).all():  # drawn to the edge, or nothing drawn
            return
        if len(_legend_memo) >= _LEGEND_MEMO_MAX:
            _legend_memo.clear()
        _legend_memo[key] = (r0, r1, c0, c1), background, region.copy()

    def _pixels_key(self, renderer):
        """What the legend's pixels depend on, or None when it is not a legend kept."""
        if (not MEMO_DRAWING or not isinstance(renderer, _MemoRenderer) or "draw_text" in vars(renderer)  # a draw without rendering
                or renderer._filter_renderers or not self.get_visible() or self._loc == 0 or self.shadow
                or self.get_frame_on() or self.get_title().get_text() or self._mode is not None):
            return None
        lines = []
        for h in self.legend_handles:
            if type(h) is not Line2D or h.get_path_effects() or h.get_sketch_params() is not None:
                return None
            lines.append(_line_key(h))
        if any(t.get_path_effects() for t in self.texts):
            return None
        texts = [(t.get_text(), to_rgba(t.get_color(), t.get_alpha()), _prop_key(t.get_fontproperties()),
                  t.get_visible(), t.get_antialiased(), t.get_ha(), t.get_va(), t.get_rotation(), t.get_usetex())
                 for t in self.texts]
        layout = (self._ncols, self._fontsize, self.borderpad, self.labelspacing, self.handlelength,
                  self.handleheight, self.handletextpad, self.borderaxespad, self.columnspacing, self.markerscale,
                  self.numpoints, self._alignment, self._loc, self.get_bbox_to_anchor().bounds,
                  self.get_alpha(), self.get_zorder())
        return (renderer.dpi, renderer.width, renderer.height, _rc_text_key(), tuple(lines), tuple(texts), layout)


def _line_key(h: Line2D) -> tuple:
    return (to_rgba(h.get_color(), h.get_alpha()), h.get_linewidth(), h.get_linestyle(), str(h._dash_pattern),
            h.get_marker(), h.get_markersize(), to_rgba(h.get_markerfacecolor()), to_rgba(h.get_markeredgecolor()),
            h.get_markeredgewidth(), h.get_drawstyle(), h.get_antialiased(), h.get_solid_capstyle(),
            h.get_dash_capstyle(), h.get_solid_joinstyle(), h.get_dash_joinstyle(), h.get_visible(),
            tuple(np.asarray(h.get_xdata(), dtype=float)), tuple(np.asarray(h.get_ydata(), dtype=float)))


def kept_legend(ax, **kwargs) -> Legend:
    """``ax.legend(**kwargs)`` of the axes' labelled artists, as a :class:`KeptLegend`."""
    handles, labels = ax.get_legend_handles_labels()
    legend = KeptLegend(ax, handles, labels, **kwargs)
    ax.legend_ = legend  # as Axes.legend does
    legend._remove_method = ax._remove_legend
    return legend


if not MEMO_DRAWING:  # matplotlib's own text drawing and layout metrics (see MEMO_DRAWING)
    del _MemoRenderer._draw_text_glyphs_and_boxes, _MemoRenderer._get_font_height_metrics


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
    with style(), _laid_out_once(fig):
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
    with style(), _laid_out_once(fig) if fmt == "png" else nullcontext():
        fig.savefig(buf, format=fmt, dpi=PNG_DPI, metadata=_METADATA[fmt], **_EXTRA[fmt])
    return buf.getvalue()


@contextmanager
def _laid_out_once(fig: Figure):
    """Context in which ``fig``, if it has a layout engine, is laid out (at :data:`PNG_DPI`, by
    the Agg renderer it is drawn with) and then drawn without one: drawn once. (Saving a figure
    with a layout engine draws it twice, the first time with nothing rendered, only for its
    engine to lay it out: a third of the time of a figure with one axes. The layout and the pixels
    are the same.) The engine is the figure's again on leaving."""
    engine = fig.get_layout_engine()
    if engine is None:
        yield
        return
    dpi = fig.dpi
    fig.dpi = PNG_DPI  # as savefig sets it for the layout's draw
    try:
        engine.execute(fig)
    finally:
        fig.dpi = dpi
    with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)  # (None is the rc's default engine)
    try:
        yield
    finally:
        fig.set_layout_engine(engine)
