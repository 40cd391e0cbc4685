"""Baseline comparison on real campaigns: an unchanged rerun passes, an injected balance
change is caught, a baseline of another campaign is a usage error, tolerance files apply."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest
from typer.testing import CliRunner

from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.cli.main import app
from brakelab.errors import BrakelabInputError
from brakelab.report.baseline import read_tolerances
from brakelab.report.build import write_report

CAMPAIGN = """\
name: {name}
vehicle: fenice
seed: 7
{overrides}
cases:
  - name: ebs
    manoeuvre: ebs
    initial_speed_kmh: 40
    surface: dry
    criteria:
      stopping_distance_m: {{max: 10, source: "FS EBS inspection: safe state within 10 m"}}
  - name: firm
    manoeuvre: demand
    initial_speed_kmh: 50
    demand_profile: [{{t_s: 0, value: 0}}, {{t_s: 0.3, value: 9}}]
"""


def _campaign(tmp: Path, label: str, name: str = "baseline_check", balance: float | None = None) -> Path:
    overrides = f"vehicle_overrides:\n  brakes.balance_front: {balance}" if balance is not None else ""
    file = tmp / f"{label}.yaml"
    file.write_text(CAMPAIGN.format(name=name, overrides=overrides))
    out = tmp / label
    run_campaign(plan_campaign(file), out)
    return out


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("baseline")
    base = _campaign(tmp, "base")
    write_report(base, formats="json")
    return {
        "tmp": tmp,
        "base": base,
        "same": _campaign(tmp, "same"),
        "changed": _campaign(tmp, "changed", balance=0.60),  # FENICE's is 0.74
        "other": _campaign(tmp, "other", name="another_campaign"),
    }


def test_unchanged_rerun_passes(dirs):
    outcome = write_report(dirs["same"], baseline=dirs["base"], formats="json,md,junit")
    c = outcome.comparison
    assert c.compared_runs == 2 and c.compared_values > 20
    assert c.differences == ()  # same inputs, same seeds: identical metrics
    assert outcome.regressions == 0
    data = json.loads((dirs["same"] / "report" / "results.json").read_text())
    assert data["baseline"]["regressions"] == 0
    assert "0 regressions" in (dirs["same"] / "report" / "summary.md").read_text()


def test_balance_change_is_caught(dirs):
    outcome = write_report(
        dirs["changed"], baseline=dirs["base"] / "report" / "results.json", formats="json,md,junit,html"
    )
    regressions = outcome.comparison.regressions
    assert outcome.exit_code == 1
    moved = {d.metric for d in regressions}
    assert "brake_balance_front" in moved  # the achieved front share follows the installed one
    # on the firm stop no wheel locks: the achieved share moves with the installed one (0.74 -> 0.60;
    # achieved is a little more front-biased, the rears' motors add spin inertia)
    bal = next(d for d in regressions if d.metric == "brake_balance_front" and d.run_label == "firm")
    assert bal.old - bal.new == pytest.approx(0.74 - 0.60, abs=0.04)
    # reported in every output
    md = (dirs["changed"] / "report" / "summary.md").read_text()
    assert "## Regressions against the baseline" in md and "brake_balance_front" in md
    junit = (dirs["changed"] / "report" / "junit.xml").read_text()
    assert 'type="regression"' in junit and "brake_balance_front" in junit
    assert "brake_balance_front" in (dirs["changed"] / "report" / "report.html").read_text()
    # the CLI exits 1
    res = CliRunner().invoke(app, ["report", str(dirs["changed"]), "--baseline", str(dirs["base"]), "--format", "json"])
    assert res.exit_code == 1
    assert "REGRESSION" in res.output


def test_tolerance_file_applies(dirs, tmp_path):
    before = write_report(dirs["changed"], baseline=dirs["base"], formats="json").comparison
    change = max(abs(d.delta) for d in before.regressions if d.metric == "brake_balance_front")
    tol = tmp_path / "tol.yaml"
    tol.write_text(f"metrics:\n  brake_balance_front: {{abs: {2 * change}}}\n")
    after = write_report(
        dirs["changed"], baseline=dirs["base"], formats="json", tolerances=read_tolerances(tol)
    ).comparison
    assert "brake_balance_front" not in {d.metric for d in after.regressions}
    assert len(after.regressions) < len(before.regressions)
    bad = tmp_path / "bad.yaml"
    bad.write_text("metrics:\n  brake_balance_frnt: {abs: 0.1}\n")
    with pytest.raises(BrakelabInputError, match="did you mean 'brake_balance_front'"):
        read_tolerances(bad)
    bad.write_text("metrics:\n  brake_balance_front: {absolute: 0.1}\n")
    with pytest.raises(BrakelabInputError, match="unknown key"):
        read_tolerances(bad)


def test_baseline_of_another_campaign_is_a_usage_error(dirs):
    with pytest.raises(BrakelabInputError, match="baseline is from campaign 'baseline_check'"):
        write_report(dirs["other"], baseline=dirs["base"], formats="json")
    res = CliRunner().invoke(app, ["report", str(dirs["other"]), "--baseline", str(dirs["base"])])
    assert res.exit_code == 2
    assert "not 'another_campaign'" in res.output
    missing = CliRunner().invoke(app, ["report", str(dirs["same"]), "--baseline", str(dirs["tmp"] / "nowhere")])
    assert missing.exit_code == 2 and "no baseline results found" in missing.output
    not_results = dirs["tmp"] / "not_results.json"
    not_results.write_text(textwrap.dedent('{"format": "something else"}'))
    wrong = CliRunner().invoke(app, ["report", str(dirs["same"]), "--baseline", str(not_results)])
    assert wrong.exit_code == 2 and "not a brakelab results file" in wrong.output


# --- issue 12 item 8: each metric once, real tolerance keys, exact booleans, duration bands ----


def test_tolerance_keys_are_metrics_and_every_numeric_metric_has_a_band():
    from brakelab.criteria import KNOWN_METRICS
    from brakelab.report.baseline import DEFAULT_TOLERANCES

    assert set(DEFAULT_TOLERANCES) <= set(KNOWN_METRICS), set(DEFAULT_TOLERANCES) - set(KNOWN_METRICS)
    exact = {"stopped", "mu_observable", "all_wheels_locked", "front_locked", "rear_locked", "first_axle_locked",
             "lockup_order", *(f"locked_{w}" for w in ("fl", "fr", "rl", "rr"))}  # booleans, strings, lists
    # an uncertainty <metric>_std gets its metric's band, widened (Tolerances.of)
    stds = {m for m in KNOWN_METRICS if m.endswith("_std") and m[:-4] in DEFAULT_TOLERANCES}
    assert set(KNOWN_METRICS) - exact - stds - set(DEFAULT_TOLERANCES) == set()
    for w in ("fl", "fr", "rl", "rr"):  # a lock-up duration moves by a few wheel-speed samples
        assert DEFAULT_TOLERANCES[f"lockup_duration_s_{w}"].allows(0.30, 0.31)


def test_each_metric_is_compared_once_and_booleans_exactly(dirs):
    from brakelab.report.baseline import compare, read_baseline
    from brakelab.report.results import event_metric_names

    base = read_baseline(dirs["base"])
    outcome = write_report(dirs["changed"], baseline=dirs["base"], formats="json")
    c = outcome.comparison
    # one braking event per run: its metrics are compared once, never again as "event 0: ..."
    scalars = sum(len([k for k, v in r.events[0].items() if not isinstance(v, (list, dict))])
                  for r in base.runs if len(r.events) == 1)
    assert c.compared_values == scalars
    assert not any(d.metric.startswith("event ") for d in c.differences)
    keys = [(d.run_id, d.metric) for d in c.differences]
    assert len(keys) == len(set(keys))
    # a flipped boolean is a regression whatever the numeric bands say
    edited = read_baseline(dirs["base"])
    run = next(r for r in edited.runs if "mu_observable" in r.events[0])
    run.events[0]["mu_observable"] = not run.events[0]["mu_observable"]
    run.metrics["mu_observable"] = run.events[0]["mu_observable"]
    again = read_baseline(dirs["base"])
    flip = [d for d in compare(again, edited).differences if d.metric == "mu_observable"]
    assert len(flip) == 1 and flip[0].kind == "regression" and flip[0].tolerance == "exact"
    assert "mu_observable" in event_metric_names(edited.runs)
