"""Scripted test campaigns: a campaign file expands into runs, each simulated and logged.

:mod:`.schema` (file schema), :mod:`.expand` (runs, seeds, ids), :mod:`.criteria` (pass/fail
on metrics), :mod:`.executors` (where runs execute), :mod:`.runner` (the campaign loop),
:mod:`.postprocess` (analysis and report hook).
"""
