"""The campaign report on a bundled campaign, made by the real pipeline: simulate
(campaigns/quick.yaml), record, read, analyse, judge, write. HTML in headless Chromium,
JUnit against a JUnit XSD, Markdown tables, determinism, CLI behaviour."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import xmlschema
from markdown_it import MarkdownIt
from typer.testing import CliRunner

from brakelab.campaign.executors import make_backend
from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.cli.main import app
from brakelab.errors import BrakelabInputError
from brakelab.report.build import FILE_NAMES, write_report

REPO = Path(__file__).resolve().parents[1]
XSD = Path(__file__).parent / "data" / "junit.xsd"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick campaign simulated once, and its report. One criterion is made impossible (a
    1 m EBS stop) so that the failure paths of every format are exercised."""
    import yaml

    spec = yaml.safe_load((REPO / "brakelab" / "campaigns" / "quick.yaml").read_text())
    spec["cases"][0]["criteria"]["time_to_stop_s"] = {"max": 0.01, "source": "test: impossible on purpose"}
    src = tmp_path_factory.mktemp("campaign") / "quick.yaml"
    src.write_text(yaml.safe_dump(spec, sort_keys=False))
    out = tmp_path_factory.mktemp("quick")
    run_campaign(plan_campaign(src), out, force=True, report=False)
    outcome = write_report(out)
    assert outcome.failed_criteria >= 1
    return out, outcome


def _files(out: Path) -> dict[str, bytes]:
    return {name: (out / "report" / name).read_bytes() for name in FILE_NAMES.values()}


def test_every_file_is_written_and_the_verdicts_agree(quick):
    out, outcome = quick
    files = _files(out)
    assert set(outcome.outputs) == {f"report/{n}" for n in FILE_NAMES.values()}
    data = json.loads(files["results.json"])
    # each run is one line of compact JSON (the head and the answer are indented)
    lines = [line.strip().rstrip(b",") for line in files["results.json"].splitlines()]
    assert [json.loads(line) for line in lines if line.startswith(b'{"id":')] == data["runs"]
    assert b'\n  "summary": {\n' in files["results.json"]
    verdicts = [v for r in data["runs"] for v in r["verdicts"]]
    assert verdicts, "quick.yaml has criteria on every case"
    failed = [v for v in verdicts if v["status"] != "pass"]
    crit = data["summary"]["criteria"]
    assert crit["fail"] + crit["unavailable"] + crit.get("marginal", 0) == len(failed)
    # the exit code follows the verdicts
    assert outcome.exit_code == (1 if failed or data["summary"]["runs_in_error"] else 0)
    # every manifest run is in the results, in plan order, with its log hash
    manifest = json.loads((out / "manifest.json").read_text())
    assert [r["id"] for r in data["runs"]] == [r["id"] for r in manifest["runs"]]
    assert [r["log_sha256"] for r in data["runs"]] == [r["log_sha256"] for r in manifest["runs"]]
    # a value in the results is the analysis' value: the EBS stop at 40 km/h on a dry track
    ebs = next(r for r in data["runs"] if r["case"] == "ebs_dry")
    assert 3.0 < ebs["metrics"]["stopping_distance_m"] < 10.0
    assert ebs["metrics"]["initial_speed_kmh"] == pytest.approx(40.0, abs=0.5)
    csv_lines = files["results.csv"].decode().splitlines()
    assert csv_lines[0].startswith("run_id,case,")
    assert len(csv_lines) == 1 + sum(max(len(r["events"]), 1) for r in data["runs"])


def test_same_inputs_give_the_same_bytes_in_process_or_on_two_workers(quick, tmp_path):
    out, _ = quick
    first = _files(out)
    copy = tmp_path / "again"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("report"))
    with make_backend(2) as backend:
        write_report(copy, executor=backend.executor)
    assert _files(copy) == first


def test_junit_validates_and_failures_carry_value_limit_and_source(quick):
    out, outcome = quick
    path = out / "report" / "junit.xml"
    xmlschema.XMLSchema(str(XSD)).validate(str(path))
    root = ET.parse(path).getroot()
    cases = root.findall(".//testcase")
    # one test case per run and criterion (the events of a run of several stops collapse into it)
    n_criteria = sum(len({(v.metric, v.limit) for v in r.verdicts}) for r in outcome.results.runs)
    assert len(cases) == int(root.get("tests")) == n_criteria
    failures = root.findall(".//failure")
    failed = [(r, v) for r in outcome.results.runs for v in r.failed_criteria]
    assert int(root.get("failures")) == len(failures) == len({(r.id, v.metric) for r, v in failed}) >= 1
    for run, v in failed:
        # named after the case and parameters, the metric and its limit with the unit
        name = f"{run.label()}: {v.metric} {v.limit_text}"
        case = next(c for c in cases if c.get("classname") == f"quick.{run.case}" and c.get("name") == name)
        text = case.find("failure").text
        assert f"limit: {v.limit_text}" in text and "measured:" in text and "source:" in text
        assert not v.unit or v.limit_text.endswith(f" {v.unit}")
        assert f"run {run.id}" in text
    assert any(v.limit_text == "<= 0.01 s" for _, v in failed)  # the impossible criterion, with its unit


def test_markdown_renders_tables(quick):
    out, outcome = quick
    text = (out / "report" / "summary.md").read_text()
    tokens = MarkdownIt("commonmark").enable("table").parse(text)
    tables = sum(t.type == "table_open" for t in tokens)
    assert tables >= 3  # cases, failed criteria or 'None.', key metrics
    # strict: every row of a table has as many cells as its header
    rows, width = [], None
    for t in tokens:
        if t.type == "table_open":
            width = None
        elif t.type == "tr_open":
            rows.append(0)
        elif t.type in ("th_open", "td_open"):
            rows[-1] += 1
        elif t.type == "tr_close":
            width = rows[-1] if width is None else width
            assert rows[-1] == width
    assert len(text) < 65536  # fits a GitHub PR comment
    verdict = "FAIL" if outcome.exit_code else "PASS"
    assert text.splitlines()[0].endswith(verdict)


def test_html_is_self_contained(quick):
    out, _ = quick
    html = (out / "report" / "report.html").read_text()
    assert "<script" not in html
    for needle in ('src="http', "src='http", 'href="http', "url(http", "@import"):
        assert needle not in html
    n_img = html.count('<img src="data:image/png;base64,')
    assert n_img == html.count("<figure ") >= 1
    # figures are numbered 1..n in order
    numbers = [int(x.split(".")[0]) for x in html.split("<b>Figure ")[1:]]
    assert numbers == list(range(1, n_img + 1))


# --- headless Chromium over the DevTools pipe -------------------------------------------------


def _bench_module(name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_load_in_chromium = _bench_module("chromium_page").load_in_chromium  # shared with bench_report.py


@pytest.mark.browser
@pytest.mark.skipif(shutil.which("chromium") is None, reason="needs Debian's chromium (CI installs it)")
def test_html_report_loads_in_chromium_without_console_errors(quick, tmp_path):
    out, outcome = quick
    problems, facts = _load_in_chromium((out / "report" / "report.html").resolve().as_uri())
    assert problems == []
    assert facts["title"] == f"brakelab report: {outcome.results.name}"
    assert facts["figures"] == len(facts["images"]) >= 1
    assert all(complete and width > 0 for complete, width in facts["images"])  # every PNG decoded
    assert facts["tables"] >= len({r.case for r in outcome.results.runs})
    # the check can fail: a page with a broken image and a script error is caught
    bad = tmp_path / "bad.html"
    bad.write_text('<!DOCTYPE html><img src="data:image/png;base64,AAAA"><script>nope()</script>')
    problems, facts = _load_in_chromium(bad.as_uri())
    assert any(p["method"] == "Runtime.exceptionThrown" for p in problems)
    assert facts["images"][0][1] == 0


# --- CLI ---------------------------------------------------------------------------------------


def test_cli_report_exit_codes_and_github_summary(quick, tmp_path):
    out, outcome = quick
    runner = CliRunner()
    summary = tmp_path / "step_summary.md"
    summary.write_text("earlier step\n")
    res = runner.invoke(
        app,
        ["report", str(out), "--format", "md,json", "--jobs", "1"],
        env={"CI": "true", "GITHUB_STEP_SUMMARY": str(summary)},
    )
    assert res.exit_code == outcome.exit_code, res.output
    assert "\x1b[" not in res.output  # plain in CI
    text = summary.read_text()
    assert text.startswith("earlier step\n")  # appended, not overwritten
    assert "# brakelab report: quick" in text
    bad = runner.invoke(app, ["report", str(out), "--format", "htlm"])
    assert bad.exit_code == 2 and "did you mean 'html'?" in bad.output
    bad = runner.invoke(app, ["report", str(out), "--runs", outcome.results.runs[0].id[:-1] + "x"])
    assert bad.exit_code == 2 and "no such run" in bad.output
    bad = runner.invoke(app, ["report", str(tmp_path)])
    assert bad.exit_code == 2 and "manifest.json" in bad.output


def test_runs_all_draws_every_run_and_a_missing_log_is_an_error(quick, tmp_path):
    out, _ = quick
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("report"))
    manifest = json.loads((copy / "manifest.json").read_text())
    gone = manifest["runs"][1]
    (copy / gone["log"]).unlink()
    outcome = write_report(copy, runs="all", formats="html,json")
    html = (copy / "report" / "report.html").read_text()
    for run in manifest["runs"]:
        assert f'id="run-{run["id"]}"' in html
    victim = next(r for r in outcome.results.runs if r.id == gone["id"])
    assert victim.in_error and "log missing" in victim.error
    assert outcome.exit_code == 1
    with pytest.raises(BrakelabInputError, match="unknown report format"):
        write_report(copy, formats="pdf")


def test_the_report_leaves_the_garbage_collector_as_it_found_it(quick, tmp_path):
    """write_report turns automatic collection off while it works (brakelab.report.build):
    on again after, also when the analysis results are missing and analysed here, and still
    off after when the caller had it off."""
    import gc

    out, _ = quick
    first = _files(out)
    copy = tmp_path / "again"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("report", "analysis"))  # every run analysed again
    assert gc.isenabled()
    write_report(copy)
    assert gc.isenabled()
    assert _files(copy) == first
    gc.disable()
    try:
        write_report(copy, formats="json")
        assert not gc.isenabled()
    finally:
        gc.enable()
