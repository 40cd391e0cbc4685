"""Log analysis: braking events, speed and acceleration estimation (Kalman filter and RTS
smoother), per-wheel slip, forces and friction, peak friction with its uncertainty, and the
braking metrics of each event (``docs/metrics.md``).

:func:`~brakelab.analysis.pipeline.analyse_log` is the entry point: a
:class:`~brakelab.io.log_data.LogData` in, an :class:`~brakelab.analysis.pipeline.AnalysisResult`
out. Analysis reads only what a real logger records; it never opens files.
"""

import importlib

# Loaded on first use (PEP 562), so that importing one analysis module does not load them all.
_EXPORTS = {"METRIC_NAMES": "brakelab.analysis.metrics", "AnalysisResult": "brakelab.analysis.pipeline",
            "EventResult": "brakelab.analysis.pipeline", "analyse_log": "brakelab.analysis.pipeline",
            "truth_columns": "brakelab.analysis.pipeline"}

__all__ = list(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'brakelab.analysis' has no attribute {name!r}")
