"""Log analysis: braking events, speed and acceleration estimation (Kalman filter and RTS
smoother), per-wheel slip, forces and friction, peak friction with its uncertainty, and the
braking metrics of each event (``docs/metrics.md``).

:func:`~brakelab.analysis.pipeline.analyse_log` is the entry point: a
:class:`~brakelab.io.log_data.LogData` in, an :class:`~brakelab.analysis.pipeline.AnalysisResult`
out. Analysis reads only what a real logger records; it never opens files.
"""

from brakelab.analysis.metrics import METRIC_NAMES
from brakelab.analysis.pipeline import AnalysisResult, EventResult, analyse_log, truth_columns

__all__ = ["METRIC_NAMES", "AnalysisResult", "EventResult", "analyse_log", "truth_columns"]
