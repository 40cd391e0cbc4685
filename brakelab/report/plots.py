"""The report's figures: campaign view (sweeps, strategies, fade) and run view (time series,
friction against slip, energy flow). Figures are built from plain data; each panel has a
title and axes with units, and says so when the log holds nothing to draw.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib import axis as maxis
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from brakelab.plotting import COLOURS, DASHES, WHEEL_COLOURS, kept_legend, new_figure, style
from brakelab.report.stats import GroupStats

WHEELS = ("fl", "fr", "rl", "rr")
KJ = 1.0e-3
MAX_SPAN_LABELS = 8
MAX_LEGEND = 16  # legend entries of a figure legend (more would not fit the figure)


# --- campaign view ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SweepPlot:
    """Metrics of one case against a swept parameter, one line per group of the others."""

    case: str
    x_name: str
    group_by: tuple[str, ...]  # the other swept parameters
    metrics: tuple[str, ...]
    groups: dict[str, dict[str, GroupStats]]  # group label -> metric -> stats at each x
    reference_lines: dict[str, float] = field(default_factory=dict)  # label -> x (e.g. ideal balance)


def sweep_figure(p: SweepPlot, title: str) -> Figure:
    """Mean over repeats with 95 % confidence intervals (none over single runs), against the swept parameter."""
    with style():
        fig = new_figure(7.0, 2.2 + 2.0 * len(p.metrics))
        axes = fig.subplots(len(p.metrics), 1, sharex=True, squeeze=False)[:, 0]
        for ax, metric in zip(axes, p.metrics):
            for i, (label, per_metric) in enumerate(p.groups.items()):
                s = per_metric.get(metric)
                if s is None or not len(s.x):
                    continue
                c, ls = COLOURS[i % len(COLOURS)], DASHES[(i // len(COLOURS)) % len(DASHES)]
                many = bool(np.any(s.n > 1))  # an interval only over repeats, never over one run
                ax.errorbar(
                    s.x,
                    s.mean,
                    yerr=[s.mean - s.ci_low, s.ci_high - s.mean] if many else None,
                    color=c,
                    ls=ls,
                    marker="o",
                    ms=3.5,
                    capsize=2.5,
                    label=label,
                )
            for j, (label, x) in enumerate(p.reference_lines.items()):
                ax.axvline(
                    x,
                    color=("k", "0.45")[j % 2],
                    ls=(":", "-.")[(j // 2) % 2],
                    lw=1.3,
                    label=label if ax is axes[0] else None,
                )
            ax.set_ylabel(axis_label(metric))
            ax.set_title(f"{metric}", fontsize=9, loc="left")
        axes[-1].set_xlabel(axis_label(p.x_name))
        fig.suptitle(title)
        handles, labels = axes[0].get_legend_handles_labels()
        if len(handles) > MAX_LEGEND:  # a legend taller than the figure collapses the layout
            handles, labels = handles[:MAX_LEGEND], labels[:MAX_LEGEND - 1] + [f"... {len(labels) - MAX_LEGEND + 1} more"]
        if handles:
            fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=7)
    return fig


# --- run view --------------------------------------------------------------------------------


@dataclass
class RunSeries:
    """What the run view draws, on the log's time base [s]; every entry optional.

    ``lines[panel]`` is a list of (label, t, y, style) with style one of 'estimate',
    'measured', 'truth', 'demand' (a label starting with '_' stays out of the legend);
    ``spans`` are (t0, t1, label) of braking events; ``lockups`` (wheel, t0, t1).
    """

    lines: dict[str, list[tuple[str, np.ndarray, np.ndarray, str]]] = field(default_factory=dict)
    spans: list[tuple[float, float, str]] = field(default_factory=list)
    lockups: list[tuple[str, float, float]] = field(default_factory=list)

    def add(self, panel: str, label: str, t, y, kind: str) -> None:
        t = np.asarray(t, dtype=float)
        y = np.asarray(y, dtype=float)
        if t.size and y.size == t.size and np.isfinite(y).any():
            self.lines.setdefault(panel, []).append((label, t, y, kind))


# panel key -> (title, y label)
RUN_PANELS = {
    "speed": ("Speed", "speed [m/s]"),
    "decel": ("Deceleration", "deceleration [m/s$^2$]"),
    "slip": ("Slip per wheel (eq. 2.12)", "slip [-]"),
    "pressure": ("Brake line pressure", "pressure [bar]"),
    "torque": ("Friction brake torque (from the line pressure, while the wheel turns) and regen torque per wheel",
               "torque [N m]"),
    "current": ("Accumulator current", "current [A]"),
    "energy": ("Energy into the accumulator", "energy [kJ]"),
    "disc": ("Brake disc temperature", "temperature [degC]"),
}
_KIND_STYLE = {
    "estimate": {"lw": 1.8},
    "measured": {"lw": 0.9, "alpha": 0.85},
    "truth": {"lw": 1.0, "ls": "--", "color": "k"},
    "demand": {"lw": 1.0, "ls": ":", "color": "0.3"},
}


def run_figure(s: RunSeries, title: str, reuse: bool = False) -> Figure:
    """Time series of one run, panels stacked on a shared time axis; events shaded and
    lock-ups marked.

    With ``reuse``, the figure is this thread's run-view figure, cleared of the previous run's
    lines and drawn again: the same pixels as a new figure, without building its eight axes and
    their ticks once more (a third of the cost of a run view). The previous figure returned with
    ``reuse`` is then no longer what it was: render it before asking for the next one. (A run
    with a panel that has nothing to draw gets a new figure: an empty panel keeps the limits of
    a new one, which an emptied panel would not.)"""
    with style():
        fig, axes = _run_axes(reuse and all(s.lines.get(key) for key in RUN_PANELS))
        for ax, key in zip(axes, RUN_PANELS):
            lines = s.lines.get(key, [])
            for i, (label, t, y, kind) in enumerate(lines):
                st = dict(_KIND_STYLE[kind])
                wheel = next((w for w in WHEELS if label.endswith(w.upper()) or label.endswith(f" {w}")), None)
                if wheel:  # per-wheel lines keep the wheel's colour, truth dashed
                    st["color"] = WHEEL_COLOURS[wheel]
                st.setdefault("color", COLOURS[i % len(COLOURS)])
                ax.plot(t, y, label=label, **st)
            if not lines:
                ax.text(0.5, 0.5, "not in this log", transform=ax.transAxes, ha="center", va="center", color="0.4")
            for t0, t1, _label in s.spans:
                _vspan(ax, t0, t1, 0.0, 1.0, color="0.85", alpha=0.5, lw=0)
            if key in ("speed", "slip"):
                for wheel, t0, t1 in s.lockups:
                    _vspan(ax, t0, t1, 0.93, 1.0, color=WHEEL_COLOURS[wheel], lw=0)
            if lines:
                kept_legend(ax, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=6.5,
                            ncols=2 if len(lines) > 6 else 1)
        for t0, _t1, label in s.spans if len(s.spans) <= MAX_SPAN_LABELS else ():
            axes[0].annotate(label, (t0, 1.0), xycoords=("data", "axes fraction"), fontsize=7, va="bottom", ha="left")
        if s.lockups:
            axes[0].text(
                0.0,
                -0.02,
                "bars at the top: wheel lock-ups, in the wheel's colour",
                transform=axes[0].transAxes,
                fontsize=6.5,
                va="top",
                color="0.3",
            )
        fig.suptitle(title)
    return fig


_reusable = threading.local()  # this thread's run-view figure (see run_figure's reuse)


def _run_axes(reuse: bool):
    """(figure, axes) of a run view with its panels' titles and labels and nothing drawn: new, or
    with ``reuse`` this thread's, emptied of the last run (its ticks and text kept)."""
    if reuse and getattr(_reusable, "axes", None) is not None:
        fig, axes = _reusable.axes
        for ax in axes:
            if ax.legend_ is not None:
                ax.legend_.remove()
            for artist in [*ax.lines, *ax.patches, *ax.texts, *ax.collections]:
                artist.remove()
            ax.relim()  # no data: the limits come from the next run's lines, as in a new figure
            ax._request_autoscale_view()
        return fig, axes
    fig = new_figure(8.4, 14.0, constrained=False)
    fig.subplots_adjust(left=0.085, right=0.735, top=0.955, bottom=0.035, hspace=0.42)
    axes = fig.subplots(len(RUN_PANELS), 1, sharex=True)
    for ax, (head, ylabel) in zip(axes, RUN_PANELS.values()):
        ax.set_title(head, fontsize=9, loc="left")
        ax.set_ylabel(ylabel)
    axes[-1].set_xlabel("time from log start [s]")
    for ax in axes[:-1]:  # no x label above the last panel: none to place (at each draw, from the tick labels)
        ax.xaxis.set_label_coords(0.5, 0.0)
    if reuse:
        _reusable.axes = fig, axes
    return fig, axes


def _vspan(ax, t0: float, t1: float, ymin: float, ymax: float, **kwargs) -> None:
    """``ax.axvspan(t0, t1, ymin, ymax, **kwargs)``, the same rectangle and data limits, without
    its costly general limit update (Bezier extrema of the patch through the inverted transforms:
    5 ms a span, 16 spans a run view)."""
    p = Rectangle((t0, ymin), t1 - t0, ymax - ymin, **kwargs)
    p.set_transform(ax.get_xaxis_transform(which="grid"))
    p.get_path()._interpolation_steps = maxis.GRIDLINE_INTERPOLATION_STEPS  # as axvspan does
    ax.add_artist(p)
    ax.update_datalim([(t0, 0.0), (t1, 0.0)], updatey=False)  # x only, as axvspan
    ax._request_autoscale_view("x")


@dataclass(frozen=True)
class SlipPoints:
    """Friction used against slip from the analysis, with the estimated peak."""

    slip: dict[str, np.ndarray]  # wheel -> samples
    mu: dict[str, np.ndarray]
    peak_mu: float | None = None
    peak_std: float | None = None
    peak_observable: bool | None = None
    truth_peak: float | None = None
    curve_slip: np.ndarray | None = None  # the fitted friction curve (nominal load), if any
    curve_mu: np.ndarray | None = None


def slip_points_figure(p: SlipPoints, title: str) -> Figure:
    with style():
        fig = new_figure(7.0, 4.4)
        ax = fig.add_subplot()
        for wheel in WHEELS:
            if wheel in p.slip and p.slip[wheel].size:
                ax.plot(
                    p.slip[wheel],
                    p.mu[wheel],
                    ".",
                    ms=2.0,
                    alpha=0.5,
                    color=WHEEL_COLOURS[wheel],
                    label=f"{wheel.upper()} samples",
                )
        if p.curve_slip is not None and p.curve_mu is not None:
            ax.plot(p.curve_slip, p.curve_mu, "-", color=COLOURS[0], lw=1.6, label="fitted curve (Burckhardt)")
        if p.peak_mu is not None:
            std = f" +/- {p.peak_std:.2f}" if p.peak_std is not None else ""
            note = "" if p.peak_observable in (None, True) else " (not reached: lower bound)"
            ax.axhline(p.peak_mu, color=COLOURS[1], ls="--", label=f"estimated peak {p.peak_mu:.2f}{std}{note}")
            if p.peak_std:
                ax.axhspan(p.peak_mu - p.peak_std, p.peak_mu + p.peak_std, color=COLOURS[1], alpha=0.12, lw=0)
        if p.truth_peak is not None:
            ax.axhline(p.truth_peak, color="k", ls=":", label=f"surface peak (truth) {p.truth_peak:.2f}")
        if not p.slip:
            ax.text(0.5, 0.5, "no friction estimate for this run", transform=ax.transAxes, ha="center", color="0.4")
        top = max((float(np.max(v)) for v in p.slip.values() if v.size), default=1.0)
        ax.set_xlim(0.0, min(1.0, max(0.3, 1.15 * top)))
        ax.set_ylim(0.0, None)
        ax.set_xlabel("slip [-] (eq. 2.12)")
        ax.set_ylabel("friction used Fx/Fz [-]")
        ax.set_title(title)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="lower right", fontsize=7)
    return fig


@dataclass(frozen=True)
class EnergyFlow:
    """Where the braking energy went, per source of the numbers ('sensors', 'truth') [J]."""

    released_j: dict[str, float]  # source -> kinetic (+ rotational) energy released
    sinks: dict[str, dict[str, float]]  # source -> sink -> energy


ENERGY_SINKS = (
    "friction heat",
    "tyre slip",
    "drag",
    "rolling",
    "driveline",
    "regen losses",
    "to accumulator",
    "other / unresolved",
)


def energy_flow_figure(e: EnergyFlow, title: str) -> Figure:
    """Horizontal stacked bars: energy released against where it went.

    A segment wide enough carries its value [kJ] in dark text on a light box (readable on any
    colour and hatch). A sink too small to see (under 1 % of the largest energy released) is
    still drawn, and its legend entry gives its value per source; one under 5 J (0.00 kJ) is
    left out. The legend lists the sinks in
    the order of :data:`ENERGY_SINKS`, and only those drawn.
    """
    sources = list(e.sinks)
    scale_kj = max([e.released_j[s] * KJ for s in sources] + [0.0])
    with style():
        fig = new_figure(7.0, 1.6 + 0.9 * max(len(sources), 1))
        ax = fig.add_subplot()
        handles: dict[str, Any] = {}  # sink -> its first bar, for one legend entry per sink
        tiny: dict[str, list[str]] = {}  # sink -> "source value" where the segment is too thin to see
        right_kj = scale_kj
        for row, src in enumerate(sources):
            left = 0.0
            for k, sink in enumerate(ENERGY_SINKS):
                value = e.sinks[src].get(sink)
                if not value or value < 5.0:  # under 5 J: 0.00 kJ on the figure, nothing to see
                    continue
                width = value * KJ
                bars = ax.barh(
                    row,
                    width,
                    left=left,
                    color=COLOURS[k % len(COLOURS)],
                    edgecolor="white",
                    hatch=("", "//", "..", "xx")[k % 4],
                )
                handles.setdefault(sink, bars)
                if width < 0.01 * scale_kj:
                    tiny.setdefault(sink, []).append(f"{src.split(' ')[0]} {width:.2f} kJ")
                if width > 0.06 * e.released_j[src] * KJ:
                    ax.text(
                        left + width / 2,
                        row,
                        f"{width:.1f}",
                        ha="center",
                        va="center",
                        fontsize=7,
                        color="0.1",
                        bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "none", "alpha": 0.85},
                    )
                left += width
            right_kj = max(right_kj, left)
            ax.plot([e.released_j[src] * KJ] * 2, [row - 0.45, row + 0.45], color="k", lw=1.5)
        ax.set_yticks(range(len(sources)), [f"{s}\nreleased {e.released_j[s] * KJ:.1f} kJ" for s in sources])
        ax.invert_yaxis()  # first source on top
        if sources:
            ax.set_xlim(0.0, 1.03 * right_kj)  # the released marks and the longest bar in full
        ax.set_xlabel("energy [kJ]")
        ax.set_title(title)
        ax.grid(axis="y", visible=False)
        if sources:
            order = [sink for sink in ENERGY_SINKS if sink in handles]
            labels = [f"{sink} ({', '.join(tiny[sink])})" if sink in tiny else sink for sink in order]
            fig.legend([handles[sink] for sink in order], labels, loc="outside lower center", ncols=3, fontsize=7)
        else:
            ax.text(0.5, 0.5, "no energy figures for this run", transform=ax.transAxes, ha="center")
    return fig


_UNITS = {
    "_kmh": "km/h",
    "_mps2": "m/s$^2$",
    "_mps": "m/s",
    "_m": "m",
    "_s": "s",
    "_j": "J",
    "_w": "W",
    "_c": "degC",
    "_pct": "%",
    "_nm": "N m",
    "_bar": "bar",
    "_kg": "kg",
}


def axis_label(name: str) -> str:
    """'stopping_distance_m' -> 'stopping distance [m]'; unitless names get '[-]'."""
    base = name.split(".")[-1]
    for suffix, unit in _UNITS.items():
        if base.endswith(suffix):
            return f"{name[: len(name) - len(suffix)].replace('_', ' ')} [{unit}]"
    return f"{name.replace('_', ' ')} [-]"
