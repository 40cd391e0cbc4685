"""The committed sample logs open, analyse, and are what the current simulator makes."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from brakelab.analysis.pipeline import analyse_log
from brakelab.campaign.expand import plan_campaign
from brakelab.campaign.runner import run_campaign
from brakelab.io.log_reader import read_log

REPO = Path(__file__).resolve().parents[1]
SAMPLES = {"ebs_dry": "quick_ebs_dry_40kmh", "ebs_wet": "quick_ebs_wet_40kmh",
           "series_regen": "quick_series_regen_60kmh", "abs_wet": "quick_abs_wet_60kmh"}


@pytest.mark.parametrize("name", sorted(SAMPLES.values()))
def test_sample_log_analyses_to_one_event(name):
    log = read_log(REPO / "sample_logs" / f"{name}.mcap")
    assert log.source == "brakelab" and not log.warnings
    result = analyse_log(log)
    assert len(result.events) == 1


def test_sample_logs_are_current(tmp_path):
    outcome = run_campaign(plan_campaign(REPO / "brakelab" / "campaigns" / "quick.yaml"), tmp_path / "quick", report=False)
    for run in outcome.manifest["runs"]:
        sample = REPO / "sample_logs" / f"{SAMPLES[run['case']]}.mcap"
        assert hashlib.sha256(sample.read_bytes()).hexdigest() == run["log_sha256"], (
            f"{sample.name} is stale: regenerate the sample logs (sample_logs/README.md)")
