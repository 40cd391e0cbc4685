"""``junit.xml``: each criterion of each run is a test case (the Ant/Jenkins JUnit form that
GitHub, GitLab and Jenkins read).

One ``testsuite`` per case of the campaign; a test case per (run, criterion), named after the
run's case and parameters, the metric and its limit with unit
(``dry (repeat=1): stopping_distance_m <= 10 m``), class name ``<campaign>.<case>``. A run of
several braking events has one test case per criterion, which fails with the count of events
that failed ("failed in 12 of 30 events"), not one per event. A failure carries the measured
value with its uncertainty and unit, the limit, the rule it comes from, and for a marginal or
unavailable verdict the reason; a marginal verdict fails unless the criterion says
``marginal: pass``. A run that could not be simulated, read or analysed is an ``error``; a run
without criteria is no test case. With a baseline, a ``baseline`` suite has one test case per
compared run that fails when any of its metrics regressed. Times are 0: no wall clock.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from brakelab.report.baseline import Comparison
from brakelab.report.results import CampaignResults, RunResult, criterion_groups, fmt_value, worst

MAX_LISTED_EVENTS = 12


def _testcase(parent: ET.Element, classname: str, name: str) -> ET.Element:
    return ET.SubElement(parent, "testcase", {"classname": classname, "name": name, "time": "0"})


def _suite(parent: ET.Element, name: str) -> ET.Element:
    return ET.SubElement(parent, "testsuite", {"name": name})


def _close_suite(suite: ET.Element) -> tuple[int, int, int]:
    cases = suite.findall("testcase")
    failures = sum(c.find("failure") is not None for c in cases)
    errors = sum(c.find("error") is not None for c in cases)
    suite.attrib.update(
        {"tests": str(len(cases)), "failures": str(failures), "errors": str(errors), "skipped": "0", "time": "0"}
    )
    return len(cases), failures, errors


def event_ranges(events: list[int]) -> str:
    """[0, 1, 2, 5] -> '0-2, 5' (event indices, shortened after MAX_LISTED_EVENTS ranges)."""
    ranges: list[list[int]] = []
    for e in sorted(events):
        if ranges and e == ranges[-1][1] + 1:
            ranges[-1][1] = e
        else:
            ranges.append([e, e])
    parts = [f"{a}" if a == b else f"{a}-{b}" for a, b in ranges]
    more = f", ... ({len(parts) - MAX_LISTED_EVENTS} more)" if len(parts) > MAX_LISTED_EVENTS else ""
    return ", ".join(parts[:MAX_LISTED_EVENTS]) + more


def _run_cases(suite: ET.Element, classname: str, run: RunResult) -> None:
    if not run.in_error and not run.verdicts:  # no test case
        return
    label = run.label()  # once a run (it formats every parameter)
    if run.in_error:
        case = _testcase(suite, classname, f"{label}: run")
        what = "simulation" if run.status != "done" else "log"
        err = ET.SubElement(
            case, "error", {"type": f"{what} error", "message": f"{label} is in error: {run.error or run.status}"}
        )
        err.text = f"run {run.id}: {label}\n{run.error or run.status}"
        if run.status != "done" or not run.verdicts:
            return
    for group in criterion_groups(run):
        first = group[0]
        source = f" ({first.source})" if first.source else ""
        limit = first.limit_text
        case = _testcase(suite, classname, f"{label}: {first.metric} {limit}")
        bad = [v for v in group if not v.passed]
        if not bad:
            shown = "; ".join(f"{v.value_text} ({v.status})" for v in group[:3]) + (" ..." if len(group) > 3 else "")
            ET.SubElement(case, "system-out").text = (
                f"run {run.id}: measured {shown}, limit {limit}{source}"
            )
            continue
        w = worst(bad)
        kinds = sorted({v.status for v in bad})
        if len(group) > 1:
            events = event_ranges([v.event for v in bad if v.event is not None])
            head = f"{first.metric} {'/'.join(kinds)} in {len(bad)} of {len(group)} braking events ({events}); worst {w.value_text}"
        else:
            head = f"{first.metric} = {w.value_text}: {w.status_text}"
        message = f"{head}, limit {limit}{source}"
        if len(group) > 1 and w.reason:
            message += f"; {w.reason}"
        kind = "criterion" if kinds == ["fail"] else "+".join(kinds)
        fail = ET.SubElement(case, "failure", {"type": kind, "message": message})
        lines = [
            f"run {run.id}: {label}",
            f"metric: {first.metric}",
            f"limit: {limit}",
            f"source: {first.source or 'campaign criterion'}",
        ]
        for v in bad[:MAX_LISTED_EVENTS]:
            where = f"event {v.event}: " if v.event is not None else ""
            lines.append(f"{where}measured: {v.value_text}: {v.status_text}")
        if len(bad) > MAX_LISTED_EVENTS:
            lines.append(f"... {len(bad) - MAX_LISTED_EVENTS} more events")
        if run.error:
            lines.append(f"run in error: {run.error}")
        fail.text = "\n".join(lines)


def junit_xml(results: CampaignResults, comparison: Comparison | None = None) -> bytes:
    """The JUnit XML document (UTF-8 bytes)."""
    root = ET.Element("testsuites", {"name": f"brakelab {results.name}"})
    suites: dict[str, ET.Element] = {}
    for run in results.runs:
        suite = suites.get(run.case)
        if suite is None:
            suite = suites[run.case] = _suite(root, f"{results.name}.{run.case}")
            props = ET.SubElement(suite, "properties")
            for key in ("name", "file", "sha256", "vehicle"):
                if results.campaign.get(key) is not None:
                    ET.SubElement(props, "property", {"name": f"campaign.{key}", "value": str(results.campaign[key])})
        _run_cases(suite, f"{results.name}.{run.case}", run)
    if comparison is not None:
        suite = _suite(root, f"{results.name}.baseline")
        by_run: dict[str, list] = {}
        for d in comparison.regressions:
            by_run.setdefault(d.run_id, []).append(d)
        for run in results.runs:
            if run.label() in comparison.missing_in_baseline:
                continue
            case = _testcase(suite, f"{results.name}.baseline", f"{run.label()} against the baseline")
            regs = by_run.get(run.id)
            if regs:
                lines = [
                    f"{d.metric}: {fmt_value(d.old, 6)} -> {fmt_value(d.new, 6)} (tolerance {d.tolerance})"
                    for d in regs
                ]
                fail = ET.SubElement(
                    case,
                    "failure",
                    {"type": "regression", "message": f"{len(regs)} regression(s): " + "; ".join(lines[:3])},
                )
                fail.text = "\n".join(lines)
    totals = [_close_suite(s) for s in root.findall("testsuite")]
    root.attrib.update(
        {
            "tests": str(sum(t[0] for t in totals)),
            "failures": str(sum(t[1] for t in totals)),
            "errors": str(sum(t[2] for t in totals)),
            "time": "0",
        }
    )
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"
