"""The overlay's legend stays inside its figure (its run labels hold the swept parameters: two
columns of them were wider than the figure, cut at both edges)."""

from __future__ import annotations

import numpy as np
import pytest

from brakelab.plotting import render
from brakelab.report.questions import overlay_traces_figure
from brakelab.report.views import OverlayTrace


def _traces(label: str, n: int) -> list[OverlayTrace]:
    t = np.linspace(0.0, 1.5, 200)
    return [OverlayTrace(label=f"{label} #{k}", t_s=t, v_mps=np.maximum(12.0 - 8.0 * t, 0.0) + 0.1 * k,
                         decel_mps2=np.full_like(t, 8.0)) for k in range(n)]


@pytest.mark.parametrize("label", ["dry_0", "wet_0 (brakes.pad_friction=0.4215, initial_speed_kmh=43.35, repeat=7)"])
def test_the_overlay_legend_fits_its_figure(label):
    (_caption, _name, fig), = overlay_traces_figure(_traces(label, 10))
    render(fig, "png")  # laid out and drawn as the report does
    renderer = fig.canvas.get_renderer()
    box = fig.legends[0].get_window_extent(renderer)
    width, height = fig.bbox.width, fig.bbox.height
    assert box.x0 >= 0.0 and box.x1 <= width, (box, width)
    assert box.y0 >= 0.0 and box.y1 <= height, (box, height)
    for ax in fig.axes:  # the panels keep most of the figure
        assert ax.get_position().height > 0.2
