"""Criteria: the model and evaluate_criteria (pass, fail, unavailable)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from brakelab.criteria import Criterion, evaluate_criteria


def crit(**kw) -> Criterion:
    return Criterion.model_validate(kw)


def statuses(criteria, metrics):
    return {v.metric: v.status for v in evaluate_criteria(criteria, metrics)}


def test_max_min_and_band_limits_are_inclusive():
    criteria = {"stopping_distance_m": crit(max=10), "mean_decel_mps2": crit(min=10), "mfdd_mps2": crit(min=5, max=8)}
    assert statuses(criteria, {"stopping_distance_m": 10.0, "mean_decel_mps2": 10.0, "mfdd_mps2": 8.0}) == {
        "stopping_distance_m": "pass", "mean_decel_mps2": "pass", "mfdd_mps2": "pass"}
    assert statuses(criteria, {"stopping_distance_m": 10.01, "mean_decel_mps2": 9.99, "mfdd_mps2": 4.9}) == {
        "stopping_distance_m": "fail", "mean_decel_mps2": "fail", "mfdd_mps2": "fail"}


def test_missing_none_and_nan_are_unavailable_and_do_not_pass():
    criteria = {"reaction_time_s": crit(max=0.2)}
    for metrics in [{}] + [{"reaction_time_s": v} for v in (None, math.nan, np.float64("nan"))]:
        (verdict,) = evaluate_criteria(criteria, metrics)
        assert verdict.status == "unavailable"
        assert not verdict.passed


def test_equals_shorthand_and_booleans_are_not_numbers():
    criteria = {"all_wheels_locked": Criterion.model_validate(True)}
    assert criteria["all_wheels_locked"].equals is True
    assert statuses(criteria, {"all_wheels_locked": True}) == {"all_wheels_locked": "pass"}
    assert statuses(criteria, {"all_wheels_locked": np.bool_(True)}) == {"all_wheels_locked": "pass"}
    assert statuses(criteria, {"all_wheels_locked": False}) == {"all_wheels_locked": "fail"}
    # 1 == True in Python, but a count is not a flag
    assert statuses(criteria, {"all_wheels_locked": 1}) == {"all_wheels_locked": "fail"}
    # a flag is not a number either
    assert statuses({"mean_decel_mps2": crit(min=1)}, {"mean_decel_mps2": True}) == {"mean_decel_mps2": "fail"}


def test_numpy_scalars_are_judged_as_numbers():
    (verdict,) = evaluate_criteria({"mean_decel_mps2": crit(min=10)}, {"mean_decel_mps2": np.float32(12.5)})
    assert verdict.passed and verdict.value == 12.5


def test_verdicts_keep_the_order_of_the_criteria_and_the_source():
    criteria = {"b_metric": crit(max=1, source="rule B"), "a_metric": crit(min=0, source="rule A")}
    verdicts = evaluate_criteria(criteria, {"a_metric": 1, "b_metric": 0})
    assert [v.metric for v in verdicts] == ["b_metric", "a_metric"]
    assert [v.criterion.source for v in verdicts] == ["rule B", "rule A"]


@pytest.mark.parametrize("bad", [{}, {"equals": 1, "max": 2}, {"min": 3, "max": 2}, {"max": 1, "maximum": 2},
                                 {"max": "ten"}])
def test_malformed_criteria_are_rejected(bad):
    with pytest.raises(ValidationError):
        Criterion.model_validate(bad)


def test_every_known_metric_is_defined_in_the_docs():
    from pathlib import Path

    from brakelab.criteria import KNOWN_METRICS

    docs = (Path(__file__).resolve().parents[1] / "docs" / "metrics.md").read_text()
    missing = [m for m in KNOWN_METRICS if f"`{m}`" not in docs and m.split("_fl")[0] not in docs]
    assert not missing


def test_an_unknown_uncertainty_is_never_a_pass():
    """A std that is NaN, or None as NaN reads back from JSON, leaves the value unjudged; a metric
    that carries no std at all (a boolean, a count) is judged on its value."""
    c = {"stopping_distance_m": Criterion(max=10.0)}
    for std in (float("nan"), None, float("inf")):
        (v,) = evaluate_criteria(c, {"stopping_distance_m": 5.0, "stopping_distance_m_std": std})
        assert v.status == "unavailable" and not v.passed and "uncertainty" in v.reason
    (v,) = evaluate_criteria(c, {"stopping_distance_m": 5.0})
    assert v.status == "pass"
