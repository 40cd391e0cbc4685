"""The report answers the campaign's question (issue 12): the report: section, each view on a
real (small) campaign, the four statuses with reasons and uncertainties in every output,
JUnit names and collapsed failures, and the report of a 2,000-run campaign directory that
stays small, collapsed and fast to load (issue 13 item 5; its runs SYNTHETIC, made from the
real ones by benchmarks/synthetic_campaign.py). Campaigns are simulated, logged, read and
analysed by the real pipeline."""

from __future__ import annotations

import json
import math
import warnings
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError

from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.campaign.schema import Campaign
from brakelab.criteria import Criterion, evaluate_criteria
from brakelab.errors import BrakelabInputError
from brakelab.report import questions
from brakelab.report.build import MAX_RUN_VIEWS, compose_report, write_report
from brakelab.report.results import CampaignResults, CriterionResult, RunResult, results_csv
from brakelab.report.stats import rank_effect, wilson_interval

REPO = Path(__file__).resolve().parents[1]


def _run(tmp: Path, spec: dict, name: str) -> Path:
    src = tmp / f"{name}.yaml"
    src.write_text(yaml.safe_dump(spec, sort_keys=False))
    out = tmp / name
    run_campaign(plan_campaign(src), out, force=True, report=False)
    return out


# --- the report: section ------------------------------------------------------------------------


def test_every_bundled_campaign_declares_its_question():
    views = {}
    for f in sorted((REPO / "brakelab" / "campaigns").glob("*.yaml")):
        plan = plan_campaign(f)
        assert plan.campaign.report is not None, f.name
        views[f.stem] = plan.campaign.report.view
    assert views["brake_balance_sweep"] == "sweep"
    assert views["regen_strategies"] == "comparison"
    assert views["brake_fade"] == "fade"
    assert views["fs_ebs_test"] == "rule_check"
    assert views["fs_ebs_monte_carlo"] == "monte_carlo"
    mc = plan_campaign(REPO / "brakelab" / "campaigns" / "fs_ebs_monte_carlo.yaml")
    assert len(mc.runs) == 1000 and {r.case for r in mc.runs} == {"dry", "wet"}
    assert {"brakes.pad_friction", "initial_speed_kmh"} <= set(mc.runs[0].parameters)


@pytest.mark.parametrize(
    ("report", "match"),
    [
        ({"view": "histogram"}, "view"),
        ({"view": "sweep"}, "needs x"),
        ({"view": "sweep", "x": "brakes.balance_front", "y": ["stoping_distance_m"]}, "unknown metric"),
        ({"view": "sweep", "x": "brakes.balance_front", "colour": "surface"}, "Extra inputs"),
        ({"view": "sweep", "x": "brakes.balance_rear"}, "no case of the campaign sets or sweeps"),
        ({"view": "rule_check", "limit_c": 800}, "fade view only"),
        ({"view": "sweep", "x": "surface", "group": ["surface"]}, "both x and a group"),
    ],
)
def test_report_section_is_validated_strictly(report, match):
    spec = yaml.safe_load((REPO / "brakelab" / "campaigns" / "brake_balance_sweep.yaml").read_text())
    spec["report"] = report
    with pytest.raises(ValidationError, match=match):
        Campaign.model_validate(spec)


def test_report_section_reaches_the_manifest(tmp_path):
    spec = {
        "name": "declared",
        "seed": 1,
        "report": {"view": "rule_check", "question": "Does it stop?"},
        "cases": [{"name": "ebs", "manoeuvre": "ebs", "initial_speed_kmh": 30,
                   "criteria": {"stopping_distance_m": {"max": 10}}}],
    }
    out = _run(tmp_path, spec, "declared")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["campaign"]["report"] == {"view": "rule_check", "question": "Does it stop?"}
    outcome = write_report(out, formats="md,json")
    data = json.loads((out / "report" / "results.json").read_text())
    assert data["answer"]["view"] == "rule_check" and data["answer"]["declared"] is True
    assert "Does it stop?" in outcome.summary_markdown


# --- statistics against closed forms ---------------------------------------------------------------


def test_wilson_interval_matches_published_values():
    # Newcombe (1998), Table I, method 3 (score interval without continuity correction)
    assert wilson_interval(81, 263) == pytest.approx((0.2553, 0.3662), abs=1e-4)
    assert wilson_interval(15, 148) == pytest.approx((0.0624, 0.1605), abs=1e-4)
    assert wilson_interval(0, 20) == pytest.approx((0.0, 0.1611), abs=1e-4)
    assert wilson_interval(1, 29) == pytest.approx((0.0061, 0.1718), abs=1e-4)
    lo, hi = wilson_interval(0, 0)
    assert (lo, hi) == (0.0, 1.0)


def test_rank_effect_is_spearman():
    x = [1.0, 2.0, 3.0, 4.0, 5.0]
    assert rank_effect("p", "m", x, [v**3 for v in x]).rho == pytest.approx(1.0)
    assert rank_effect("p", "m", x, [5, 6, 7, 8, 7]).rho == pytest.approx(0.8207826816681233)  # ties
    assert math.isnan(rank_effect("p", "m", x, [1, 1, 1, 1, 1]).rho)


def test_statistics_equal_scipy_stats():
    """The report computes with scipy.special (a lighter import): the same numbers as scipy.stats."""
    import numpy as np
    from scipy import stats as st

    from brakelab.report.stats import average_ranks, summarise, t_quantile

    rng = np.random.default_rng(7)
    for dof in (1, 2, 5, 29, 999, 9999):
        assert t_quantile(0.975, dof) == pytest.approx(float(st.t.ppf(0.975, dof)), rel=1e-12, abs=0)
    values = rng.normal(3.0, 0.4, 40)
    s = summarise(values)
    half = float(st.t.ppf(0.975, 39)) * float(np.std(values, ddof=1)) / math.sqrt(40)
    assert (s.ci_low, s.ci_high) == pytest.approx((values.mean() - half, values.mean() + half), rel=1e-12)
    z = float(st.norm.ppf(0.975))
    lo, hi = wilson_interval(7, 50)
    p, n = 7 / 50, 50
    centre, spread = (p + z * z / (2 * n)) / (1 + z * z / n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert (lo, hi) == pytest.approx((centre - spread / (1 + z * z / n), centre + spread / (1 + z * z / n)), rel=1e-12)
    cases = [
        (rng.normal(size=1000), None),  # continuous, no ties
        (rng.integers(0, 7, 300).astype(float), None),  # many ties
        (rng.normal(size=3), None),  # the fewest pairs
        (np.arange(50.0), "same"),  # rho = 1 exactly
        (np.arange(50.0), "reversed"),  # rho = -1
    ]
    for x, how in cases:
        y = x.copy() if how == "same" else -x if how == "reversed" else 0.3 * x + rng.normal(size=x.size)
        if x.size > 100:
            y = np.round(y, 1)  # ties on the other side as well
        ours = rank_effect("p", "m", x, y)
        ref = st.spearmanr(x, y)
        assert np.array_equal(average_ranks(x), st.rankdata(x))
        assert ours.rho == pytest.approx(float(ref.statistic), rel=1e-12, abs=1e-15)
        assert ours.p_value == pytest.approx(float(ref.pvalue), rel=1e-12, abs=1e-300)
        assert ours.n == x.size


# --- Monte Carlo ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def monte_carlo(tmp_path_factory):
    """The bundled Monte Carlo campaign with 14 repeats per surface instead of 500."""
    spec = yaml.safe_load((REPO / "brakelab" / "campaigns" / "fs_ebs_monte_carlo.yaml").read_text())
    for case in spec["cases"]:
        case["repeats"] = 14
    out = _run(tmp_path_factory.mktemp("mc"), spec, "mc")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # no matplotlib warning leaks (issue 13 item 7)
        outcome = write_report(out)
    return out, outcome


def test_monte_carlo_answer(monte_carlo):
    out, outcome = monte_carlo
    data = json.loads((out / "report" / "results.json").read_text())
    answer = data["answer"]
    assert answer["view"] == "monte_carlo" and answer["declared"]
    runs = outcome.results.runs
    for row in answer["p_fail"]:
        case_runs = [r for r in runs if r.case == row["case"]]
        failed = sum(any(not v.passed for v in r.verdicts if v.metric == row["metric"]) or r.in_error
                     for r in case_runs)
        assert (row["n"], row["failed"]) == (len(case_runs), failed)
        assert (row["wilson_low"], row["wilson_high"]) == pytest.approx(wilson_interval(failed, len(case_runs)))
    wet = next(r for r in answer["p_fail"] if r["case"] == "wet" and r["metric"] == "stopping_distance_m")
    assert 0 < wet["failed"] < wet["n"]  # at 36..46 km/h on a wet track some runs stop beyond 10 m
    # the entry speed drives the stopping distance: energy goes with v^2 (physics, not a fit)
    ranking = next(t for t in answer["tables"] if t["title"].startswith("Spread parameters"))
    rho = {(c, m, p): float(r) for c, m, p, r, *_ in ranking["rows"]}
    assert rho[("wet", "stopping_distance_m", "initial_speed_kmh")] > 0.9
    assert rho[("dry", "stopping_distance_m", "initial_speed_kmh")] > 0.9
    assert abs(rho[("dry", "stopping_distance_m", "brakes.pad_friction")]) < 0.6
    # the run table is collapsed: failing and extreme runs, not every run
    table = next(t for t in answer["tables"] if t["title"] == "Failing and extreme runs")
    assert len(table["rows"]) < len(runs)
    failing = {r.id for r in runs if not r.passed}
    assert failing <= {row[1] for row in table["rows"]}
    html = (out / "report" / "report.html").read_text()
    assert "P(fail)" in html and "Wilson" in html
    assert html.index('id="answer-ecdf"') < html.index('id="verdicts"')  # the question comes first
    assert html.count('<h3 id="run-') <= MAX_RUN_VIEWS


def test_junit_names_units_and_collapsed_summary(monte_carlo):
    out, outcome = monte_carlo
    root = ET.parse(out / "report" / "junit.xml").getroot()
    names = [c.get("name") for c in root.iter("testcase")]
    assert all(not n.startswith(("run ", "run(")) for n in names)
    assert "wet (brakes.pad_friction=" in names[-1] and "stopping_distance_m <= 10 m" in names[-1]
    assert any(n.endswith("reaction_time_s <= 0.2 s") for n in names)
    for fail in root.iter("failure"):
        assert " m" in fail.get("message") and "limit <= 10 m" in fail.get("message")
    md = (out / "report" / "summary.md").read_text()
    section = md.split("## Failed criteria")[1].split("\n## ")[0]
    failed_rows = [line for line in section.splitlines() if line.startswith("| wet | stopping_distance_m")]
    assert len(failed_rows) == 1  # one row for all failing runs of the case and criterion, with the count
    n_failed = sum(not r.passed for r in outcome.results.runs if r.case == "wet")
    assert f"| {n_failed} of 14 |" in failed_rows[0]


# --- four statuses, reasons and uncertainties in every output --------------------------------------


def test_statuses_reasons_and_std_in_every_output(monte_carlo, tmp_path):
    out, outcome = monte_carlo
    run = outcome.results.runs[0]
    # judge the run's own metrics with the real rule, adding an uncertainty and a damaged metric
    metrics = dict(run.metrics, stopping_distance_m_std=0.4)
    limit = run.metrics["stopping_distance_m"] + 0.5  # within 2 sigma: marginal
    criteria = {
        "stopping_distance_m": Criterion(max=limit, source="test"),
        "mean_decel_mps2": Criterion(min=10.0, marginal="pass"),
        "reaction_time_s": Criterion(max=0.2),
    }
    verdicts = evaluate_criteria(criteria, metrics, unavailable={"reaction_time_s": "a gap of 0.4 s in the IMU"})
    assert [v.status for v in verdicts] == ["marginal", "pass", "unavailable"]
    judged = replace(run, verdicts=[CriterionResult(v.metric, v.criterion.describe(), v.criterion.source, v.value,
                                                    v.status, v.message, None, v.std, v.reason, v.criterion.marginal)
                                    for v in verdicts])
    broken = replace(outcome.results.runs[1], error="log not readable: chunk CRC mismatch", verdicts=[])
    results = CampaignResults(outcome.results.campaign, "test", [judged, broken])
    files, md = compose_report(results, [], None, ("html", "md", "csv", "junit", "json"))
    html = files["report.html"].decode()
    junit = files["junit.xml"].decode()
    csv = files["results.csv"].decode()
    for text in (html, md, junit):
        assert "+- 0.4 m" in text  # the uncertainty beside the judged value, with its unit
        assert "a gap of 0.4 s in the IMU" in text  # the reason of the unavailable verdict
        assert "lies within 2 sigma" in text  # the reason of the marginal one
        assert "chunk CRC mismatch" in text  # the run in error, with its reason
    assert "marginal" in html and "unavailable" in html and "ERROR" in html
    assert '<span class="badge pass">PASS</span>' not in html
    assert "marginal" in csv.splitlines()[1] and "a gap of 0.4 s in the IMU" in csv
    data = json.loads(files["results.json"])
    assert data["summary"]["overall"] == "ERROR"
    v = data["runs"][0]["verdicts"][0]
    assert (v["status"], v["std"], v["unit"], v["passed"]) == ("marginal", 0.4, "m", False)
    from brakelab.report.build import ReportOutcome
    from brakelab.report.text import outcome_lines

    lines = "\n".join(outcome_lines(ReportOutcome(out, (), results, None, 1, 2, 0)))
    assert lines.startswith(f"{results.name}: ERROR")
    assert "1 marginal, 1 unavailable" in lines and "+- 0.4 m" in lines and "a gap of 0.4 s in the IMU" in lines
    assert "MARGINAL" in lines and "UNAVAILABLE" in lines and "ERROR" in lines and "chunk CRC mismatch" in lines
    root = ET.fromstring(files["junit.xml"])
    assert len(root.findall(".//error")) == 1
    kinds = sorted(f.get("type") for f in root.iter("failure"))
    assert kinds == ["marginal", "unavailable"]  # marginal fails in CI (marginal: fail, the default)


# --- sweep, comparison, fade on small real campaigns ---------------------------------------------


def test_balance_sweep_shows_the_first_axle_and_no_pass_without_criteria(tmp_path):
    spec = yaml.safe_load((REPO / "brakelab" / "campaigns" / "brake_balance_sweep.yaml").read_text())
    spec["cases"][0]["sweep"]["parameters"] = {"brakes.balance_front": [0.55, 0.85], "surface": ["dry"],
                                               "initial_speed_kmh": [50]}
    out = _run(tmp_path, spec, "sweep")
    outcome = write_report(out)
    data = json.loads((out / "report" / "results.json").read_text())
    table = data["answer"]["tables"][0]
    row = dict(zip(table["head"], table["rows"][0]))
    assert row["ideal balance (eq. 2.16)"] == "0.700"  # FENICE on mu 1.8 (shared/reference/fenice.md)
    # the design tool's first axle agrees with the simulated one at both ends of the sweep
    first = {r.parameters["brakes.balance_front"]: r.metrics["first_axle_locked"] for r in outcome.results.runs}
    assert first == {0.55: "rear", 0.85: "front"}
    assert row["first axle to lock switches between"] == "0.55..0.85"
    # efficiency as the campaign defines it: peak deceleration over mu g
    r = outcome.results.runs[1]
    mu = questions.surface_mu("dry")
    assert questions.quantity(r, "efficiency_peak") == pytest.approx(r.metrics["peak_decel_mps2"] / (mu * 9.80665))
    # no criteria: no PASS anywhere, no JUnit test cases
    html = (out / "report" / "report.html").read_text()
    assert "NO CRITERIA" in html and ">PASS<" not in html
    assert (out / "report" / "summary.md").read_text().splitlines()[0].endswith("NO CRITERIA")
    root = ET.parse(out / "report" / "junit.xml").getroot()
    assert root.get("tests") == "0" and not list(root.iter("testcase"))


def test_comparison_warns_when_decelerations_differ(tmp_path):
    spec = {
        "name": "strategies",
        "seed": 4,
        "defaults": {"manoeuvre": "demand", "initial_speed_kmh": 40,
                     "demand_profile": [{"t_s": 0, "value": 0}, {"t_s": 0.3, "value": 3}]},
        "report": {"view": "comparison", "x": "strategy", "y": ["energy_regen_kj", "regen_share"]},
        "cases": [{"name": "series", "strategy": "series"}, {"name": "one_pedal", "strategy": "one-pedal"}],
    }
    out = _run(tmp_path, spec, "cmp")
    outcome = write_report(out, formats="json,html")
    decel = {r.case: r.metrics["mean_decel_mps2"] for r in outcome.results.runs}
    answer = json.loads((out / "report" / "results.json").read_text())["answer"]
    differ = abs(decel["series"] - decel["one_pedal"]) > 0.1 * 3
    assert differ == any("reach different decelerations" in w for w in answer["warnings"])
    assert differ  # one-pedal adds the motor's drag torque to the demand (issue 12: 4.0-4.5 for 3)
    html = (out / "report" / "report.html").read_text()
    assert "kJ" in html and "Wh" in html and "95 % CI" not in html


def test_fade_draws_limits_onset_and_warns_of_a_hot_disc(tmp_path):
    spec = {
        "name": "fade_small",
        "seed": 5,
        "defaults": {"manoeuvre": "demand", "strategy": "friction", "max_duration_s": 400},
        "report": {"view": "fade", "y": ["mean_decel_mps2"], "limit_c": 500},
        "cases": [{"name": "one_g", "initial_speed_kmh": 100, "release_speed_kmh": 40, "stops": 8, "cool_down_s": 0,
                   "drive_accel_mps2": 8,
                   "demand_profile": [{"t_s": 0, "value": 0}, {"t_s": 0.2, "value": 9.81}],
                   "criteria": {"mean_decel_mps2": {"min": 7.38, "source": "80 % of the cold stop"}}}],
    }
    out = _run(tmp_path, spec, "fade")
    outcome = write_report(out, formats="json,html,junit")
    answer = json.loads((out / "report" / "results.json").read_text())["answer"]
    row = dict(zip(answer["tables"][0]["head"], answer["tables"][0]["rows"][0]))
    hottest = float(row["hottest disc [degC]"])
    assert hottest > 500  # 8 hard stops without cooling
    assert any("500 degC" in w and "material limit" in w for w in answer["warnings"])
    onset = row["fade onset at stop"]
    assert onset != "none" and row["limit [m/s^2]"] == "7.38"
    # the stops keep their deceleration until the disc passes the pad's fade onset (450 degC)
    run = outcome.results.runs[0]
    first_fail = min((v.event for v in run.verdicts if not v.passed), default=None)
    assert first_fail is None or first_fail + 1 >= int(onset)
    # one JUnit test case for the criterion over all stops, failing with the count
    root = ET.parse(out / "report" / "junit.xml").getroot()
    criterion_cases = [c for c in root.iter("testcase") if "mean_decel_mps2" in c.get("name")]
    assert len(criterion_cases) == 1
    if first_fail is not None:
        assert "braking events" in criterion_cases[0].find("failure").get("message")
    # a run in error (e.g. a log that ends inside the last stop) is an error test case besides it
    assert len(root.findall(".//error")) == int(run.in_error)


# --- scale: a campaign directory of 2,000 runs ------------------------------------------------------


def _synthetic():
    import importlib.util

    spec = importlib.util.spec_from_file_location("synthetic_campaign",
                                                  REPO / "benchmarks" / "synthetic_campaign.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.browser
@pytest.mark.skipif(__import__("shutil").which("chromium") is None, reason="needs Debian's chromium")
def test_a_report_of_2000_runs_is_small_collapsed_and_loads_fast(monte_carlo, tmp_path):
    """The report of a campaign directory of 2,000 runs (SYNTHETIC: the campaign's own plan of
    2,000 runs, the metrics of the fixture's real runs moved along their fitted slopes, the
    criteria judged again, the logs hard links to the real ones; benchmarks/synthetic_campaign.py),
    built by write_report from disk as `brakelab report` does. The 10,000-run figures:
    benchmarks/bench_report.py --runs 10000."""
    from test_report import _load_in_chromium

    out, outcome = monte_carlo
    big = _synthetic().make_synthetic_campaign(out, out.parent / "mc.yaml", tmp_path / "big", 2000)
    result = write_report(big)
    runs = result.results.runs
    assert len(runs) == 2000
    assert 0 < sum(not r.passed for r in runs) < 2000  # judged again: some fail, most pass
    html = (big / "report" / "report.html").read_bytes()
    text = html.decode()
    assert len(html) <= 5_000_000, len(html)  # at 10,000 runs too: the page does not grow with the runs
    assert text.count('<h3 id="run-') <= MAX_RUN_VIEWS
    # aggregate views instead of a row per run: P(fail), the ECDF against the limit, the ranking
    for anchor in ("answer-ecdf", "answer-ranking"):
        assert f'id="{anchor}"' in text
    assert "P(fail)" in text and "Wilson" in text
    mentioned = {r.id for r in runs if r.id in text}
    assert len(mentioned) <= 100, len(mentioned)  # failing (at most 20 per table), extreme and drawn runs
    assert '<a href="results.csv">' in text
    # the full table lives in the CSV, and results.json (written piece by piece) holds every run
    assert len((big / "report" / "results.csv").read_bytes().splitlines()) == 2001
    data = json.loads((big / "report" / "results.json").read_bytes())
    assert len(data["runs"]) == 2000 and data["summary"]["runs"] == 2000
    assert [r["id"] for r in data["runs"]] == [r.id for r in runs]
    assert data["answer"]["view"] == "monte_carlo"
    problems, facts = _load_in_chromium((big / "report" / "report.html").resolve().as_uri())
    assert problems == []
    assert facts["images"] and all(complete and width > 0 for complete, width in facts["images"])
    assert facts["load_s"] < 2.0, facts["load_s"]


def test_run_ids_must_exist(monte_carlo):
    out, outcome = monte_carlo
    with pytest.raises(BrakelabInputError, match="no such run"):
        compose_report(outcome.results, [], None, ("md",), runs="nonexistent")
    assert results_csv(CampaignResults({}, "", [])).startswith(b"run_id,")


def test_report_png_is_the_quantised_png_of_the_figure():
    """The run views' PNGs are drawn from the raw canvas (no PNG encoded and decoded on the way):
    the same bytes as quantising the figure's own PNG."""
    import io

    from PIL import Image

    from brakelab.plotting import new_figure, render, style
    from brakelab.report.views import PNG_COLOURS, PNG_ZLIB_LEVEL, report_png

    # 1.4 + 2.3 in (a one-metric ECDF): 3.6999999999999997 in, 480.99999999999994 px, drawn as 481 px
    for width_in, height_in in [(7.0, 4.2), (7.2, 1.4 + 2.3), (8.4, 14.0), (6.3, 2.9)]:
        with style():
            fig = new_figure(width_in, height_in)
            ax = fig.add_subplot()
            ax.plot([0, 1, 2, 3], [3.0, 1.0, 2.5, 0.5], label="speed [m/s]")
            ax.fill_between([0, 1], 0, 3, alpha=0.2)
            ax.legend()
        image = Image.open(io.BytesIO(render(fig, "png"))).convert("RGB")
        quantised = image.quantize(colors=PNG_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
        want = io.BytesIO()
        quantised.save(want, "PNG", compress_level=PNG_ZLIB_LEVEL)
        assert report_png(fig) == want.getvalue(), (width_in, height_in)
        # the zlib level changes the bytes, never the pixels (level 9 was used before)
        best = io.BytesIO()
        quantised.save(best, "PNG", compress_level=9)
        ours = Image.open(io.BytesIO(report_png(fig)))
        ref = Image.open(io.BytesIO(best.getvalue()))
        assert ours.tobytes() == ref.tobytes() and ours.getpalette() == ref.getpalette()


def test_a_case_of_one_run_is_its_own_extreme():
    """A campaign of single-run cases (the quick start's) draws each run; a case of several runs
    draws the ends of each judged metric."""
    from brakelab.report.views import extreme_runs

    def run(rid, case, sd):
        return RunResult(rid, case, {}, 1, "done", None, f"runs/{rid}.mcap", None,
                         metrics={"stopping_distance_m": sd})

    results = CampaignResults({}, "test", [run("a", "dry", 5.0), run("b", "wet", 9.0), run("c", "mc", 7.0),
                                           run("d", "mc", 8.0), run("e", "mc", 7.5)])
    assert extreme_runs(results) == [("a", "the only run of case dry"), ("b", "the only run of case wet"),
                                     ("c", "lowest stopping_distance_m of case mc"),
                                     ("d", "highest stopping_distance_m of case mc")]


def test_energy_figure_legend_follows_the_sinks_and_names_the_slivers():
    """The legend lists the drawn sinks in ENERGY_SINKS order, a sink too thin to see carries its
    value per source, one under 5 J is left out, and the x axis holds every bar and released mark."""
    from brakelab.report.plots import ENERGY_SINKS, EnergyFlow, energy_flow_figure

    flow = EnergyFlow(
        released_j={"analysis (sensors)": 38_500.0, "truth (simulator)": 41_500.0},
        sinks={
            "analysis (sensors)": {"friction heat": 28_800.0, "to accumulator": 9_600.0, "other / unresolved": 100.0},
            "truth (simulator)": {"friction heat": 28_800.0, "driveline": 150.0, "to accumulator": 9_700.0,
                                  "tyre slip": 3_600.0, "other / unresolved": 2.0},
        },
    )
    fig = energy_flow_figure(flow, "t")
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["friction heat", "tyre slip", "driveline (truth 0.15 kJ)", "to accumulator",
                      "other / unresolved (analysis 0.10 kJ)"]
    assert [s for s in ENERGY_SINKS if any(label.startswith(s) for label in labels)] == \
        [label.split(" (")[0] for label in labels]
    ax = fig.axes[0]
    assert ax.get_xlim()[1] >= 28.8 + 0.15 + 9.7 + 3.6  # the truth's bar, longer than its released mark
    values = sorted(t.get_text() for t in ax.texts)
    assert values == ["28.8", "28.8", "3.6", "9.6", "9.7"]
    assert all(t.get_bbox_patch() is not None for t in ax.texts)  # readable on any hatch
