"""``junit.xml``: each criterion of each run is a test case (the Ant/Jenkins JUnit form that
GitHub, GitLab and Jenkins read).

One ``testsuite`` per case of the campaign; a test case per (run, criterion), named after the
metric and its limit, with class name ``<campaign>.<case>.<run id>``. A failure carries the
measured value, the limit and the rule it comes from; a run that could not be simulated or
analysed is an ``error``. With a baseline, a ``baseline`` suite has one test case per compared
run that fails when any of its metrics regressed. Times are 0: no wall clock in the outputs.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from brakelab.report.baseline import Comparison
from brakelab.report.results import CampaignResults, RunResult, fmt_value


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


def _run_cases(suite: ET.Element, classname: str, run: RunResult) -> None:
    if run.status != "done" or (run.error and not run.verdicts):
        case = _testcase(suite, classname, "run")
        what = "simulation" if run.status != "done" else "analysis"
        err = ET.SubElement(
            case, "error", {"type": f"{what} error", "message": f"{run.label()}: {run.error or run.status}"}
        )
        err.text = run.error or run.status
        return
    if not run.verdicts:
        _testcase(suite, classname, "run (no criteria)")
        return
    for v in run.verdicts:
        case = _testcase(suite, classname, f"{v.name} {v.limit}")
        source = f" ({v.source})" if v.source else ""
        if v.status == "pass":
            ET.SubElement(case, "system-out").text = f"measured {fmt_value(v.value, 6)}, limit {v.limit}{source}"
            continue
        message = (
            f"{v.metric} is unavailable, limit {v.limit}{source}"
            if v.status == "unavailable"
            else f"{v.metric} = {fmt_value(v.value, 6)}, limit {v.limit}{source}"
        )
        fail = ET.SubElement(
            case, "failure", {"type": "unavailable" if v.status == "unavailable" else "criterion", "message": message}
        )
        fail.text = (
            f"run {run.id}: {run.label()}\nmetric: {v.name}\nmeasured: {fmt_value(v.value, 6)}\n"
            f"limit: {v.limit}\nsource: {v.source or 'campaign criterion'}\n{v.message}"
        )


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
        _run_cases(suite, f"{results.name}.{run.case}.{run.id}", run)
    if comparison is not None:
        suite = _suite(root, f"{results.name}.baseline")
        by_run: dict[str, list] = {}
        for d in comparison.regressions:
            by_run.setdefault(d.run_id, []).append(d)
        for run in results.runs:
            if run.label() in comparison.missing_in_baseline:
                continue
            case = _testcase(suite, f"{results.name}.baseline.{run.id}", f"{run.label()} against the baseline")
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
