"""SYNTHETIC campaign directories of many runs, made from a real analysed campaign: for the
report's scale benchmark (``bench_report.py --runs N``) and its test, without simulating N runs.

What is real and what is not:

- real: the campaign file, its expansion to N runs by brakelab's own planner (run ids, seeds,
  criteria, and the spread parameters drawn from the campaign's own distributions; planned in
  blocks of at most 1000 repeats per case, the schema's limit, each block with the campaign
  seed plus its index), and the
  logs, the vehicle and the analysis of the source campaign's runs;
- SYNTHETIC: each of the N runs takes the analysis results of the source run of its case
  nearest to it in its spread parameters, with every numeric metric moved by the per-case
  least-squares slope of that metric on the spread parameters (fitted over the source runs:
  the campaign's own physics, linearised) times the difference in the parameters; the
  criteria are judged again on the moved metrics by brakelab's rule
  (:func:`brakelab.criteria.evaluate_criteria`). The run's log is a hard link to the source
  run's log (same bytes and sha256, its own path), so the report reads, hashes and draws real
  logs; a run view shows the source run's time series under the synthetic run's label.
  Every synthetic run carries a warning that says so.

``make_synthetic_campaign(source_dir, campaign_file, out_dir, n)`` writes ``out_dir`` with
``manifest.json``, ``analysis/<id>.json`` and ``runs/<id>.mcap`` as a campaign run with
``--keep-logs all`` leaves them; ``brakelab report out_dir`` then builds from them.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from brakelab import __version__
from brakelab.campaign.expand import plan_campaign
from brakelab.criteria import Criterion, evaluate_criteria
from brakelab.io.manifest import (MANIFEST_FORMAT, MANIFEST_FORMAT_VERSION, log_relpath, manifest_dumps,
                                  manifest_text, read_manifest, write_analysis, write_manifest_text)
from brakelab.report import runs as run_data
from brakelab.report.results import CriterionResult, RunResult, plain

SYNTHETIC_NOTE = "SYNTHETIC run (benchmarks/synthetic_campaign.py): metrics moved from run {src} by the fitted slopes"


def _num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))


MAX_REPEATS = 1000  # the campaign schema's limit on a case's repeats


def _planned_runs(campaign_file: Path, n: int, dst: Path) -> tuple[Any, list]:
    """The campaign (the first plan) and its runs scaled to ``n`` by brakelab's planner: each
    case's repeats scaled, planned in blocks of at most MAX_REPEATS repeats per case, each
    block with its own campaign seed (so its own draws and run ids), the repeat index counted
    on over the blocks."""
    spec = yaml.safe_load(campaign_file.read_text())
    cases = spec["cases"]
    want = {c["name"]: n // len(cases) + (1 if k < n % len(cases) else 0) for k, c in enumerate(cases)}
    done = dict.fromkeys(want, 0)
    first, runs, block = None, [], 0
    while any(done[c] < want[c] for c in want):
        block_spec = dict(spec, seed=int(spec.get("seed", 0)) + block,
                          cases=[dict(c, repeats=min(MAX_REPEATS, want[c["name"]] - done[c["name"]]))
                                 for c in cases if want[c["name"]] > done[c["name"]]])
        path = dst / f"block{block}-{campaign_file.name}"
        path.write_text(yaml.safe_dump(block_spec, sort_keys=False))
        plan = plan_campaign(path, max_runs=max(n, 1))
        path.unlink()
        first = first or plan
        for run in plan.runs:
            run.parameters["repeat"] = done[run.case] + int(run.parameters.get("repeat", 0))
        for c in block_spec["cases"]:
            done[c["name"]] += c["repeats"]
        runs.extend(plan.runs)
        block += 1
    order = {c["name"]: k for k, c in enumerate(cases)}
    runs.sort(key=lambda r: (order[r.case], r.parameters["repeat"]))
    return first, runs


def _link(src: Path, dst: Path) -> None:
    try:
        os.link(src, dst)
    except OSError:  # another file system: a copy (costs disk, the same bytes)
        shutil.copyfile(src, dst)


class _CaseModel:
    """The source runs of one case: their spread parameters and the per-metric slopes."""

    def __init__(self, runs: list[run_data.RunData], spreads: list[str]) -> None:
        self.runs = runs
        self.spreads = spreads
        x = np.array([[float(d.result.parameters[p]) for p in spreads] for d in runs], dtype=float)
        self.x = x
        self.scale = np.where(np.ptp(x, axis=0) > 0, np.ptp(x, axis=0), 1.0) if len(x) else np.ones(len(spreads))
        self.slopes: dict[str, np.ndarray] = {}
        names = dict.fromkeys(k for d in runs for k in d.result.metrics)
        design = np.column_stack([np.ones(len(runs)), x]) if len(runs) else None
        for name in names:
            if name.endswith("_std"):
                continue  # an uncertainty stays that of the source run
            y = [d.result.metrics.get(name) for d in runs]
            if len(runs) > len(spreads) + 1 and all(_num(v) for v in y):
                coef, *_ = np.linalg.lstsq(design, np.asarray(y, dtype=float), rcond=None)
                self.slopes[name] = coef[1:]

    def nearest(self, params: dict[str, Any]) -> tuple[run_data.RunData, np.ndarray]:
        p = np.array([float(params[k]) for k in self.spreads], dtype=float)
        k = int(np.argmin((((self.x - p) / self.scale) ** 2).sum(axis=1)))
        return self.runs[k], p - self.x[k]


def make_synthetic_campaign(source_dir: str | Path, campaign_file: str | Path, out_dir: str | Path,
                            n: int) -> Path:
    """Write a SYNTHETIC campaign directory of ``n`` runs into ``out_dir`` (see the module doc)
    from the analysed campaign in ``source_dir`` made from ``campaign_file``."""
    source_dir, out_dir = Path(source_dir), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=False)
    (out_dir / "runs").mkdir()
    (out_dir / "analysis").mkdir()
    manifest = read_manifest(source_dir)
    loaded = [run_data.load_run(source_dir, e) for e in manifest["runs"]]
    by_id = {d.result.id: (d, e) for d, e in zip(loaded, manifest["runs"])}
    plan, planned = _planned_runs(Path(campaign_file), n, out_dir)
    models: dict[str, _CaseModel] = {}
    for case in plan.campaign.cases:
        spreads = sorted(case.spread)
        runs = [d for d in loaded if d.result.case == case.name and d.result.metrics and not d.result.in_error
                and all(_num(d.result.parameters.get(p)) for p in spreads)]
        if not runs:
            raise ValueError(f"no analysed run of case {case.name} in {source_dir}")
        models[case.name] = _CaseModel(runs, spreads)

    lines = []
    for run in planned:
        model = models[run.case]
        src, dx = model.nearest(run.parameters)
        src_entry = by_id[src.result.id][1]
        metrics = dict(src.result.metrics)
        for name, slope in model.slopes.items():
            if _num(metrics.get(name)):
                value = float(metrics[name]) + float(slope @ dx)
                metrics[name] = int(round(value)) if isinstance(metrics[name], int) else value
        criteria = {name: c.model_dump(exclude_defaults=True) for name, c in run.criteria.items()}
        judged = evaluate_criteria({k: Criterion.model_validate(v) for k, v in criteria.items()}, metrics)
        log = log_relpath(run.id)
        _link(source_dir / src_entry["log"], out_dir / log)
        scenario = dict(src.result.scenario)
        scenario.update({k: v for k, v in run.parameters.items() if k in scenario})
        result = RunResult(
            id=run.id, case=run.case, parameters=run.parameters, seed=run.seed, status="done", error=None, log=log,
            log_sha256=src_entry["log_sha256"], scenario=scenario, metrics=plain(metrics), events=[plain(metrics)],
            verdicts=[CriterionResult(v.metric, v.criterion.describe(), v.criterion.source, plain(v.value), v.status,
                                      v.message, None, v.std, v.reason, v.criterion.marginal) for v in judged],
            warnings=[SYNTHETIC_NOTE.format(src=src.result.id), *src.result.warnings],
        )
        entry = {"id": run.id, "case": run.case, "parameters": run.parameters, "seed": run.seed, "status": "done",
                 "error": None, "log": log, "log_sha256": src_entry["log_sha256"], "log_kept": True,
                 "criteria": criteria}
        write_analysis(out_dir, run.id, run_data.cache_record(entry, result))
        lines.append(manifest_dumps(entry))
    head = {
        "format": MANIFEST_FORMAT,
        "format_version": MANIFEST_FORMAT_VERSION,
        "brakelab_version": __version__,
        "campaign": {**manifest["campaign"], "synthetic": f"{len(planned)} runs made from {len(loaded)} real runs "
                                                          "by benchmarks/synthetic_campaign.py"},
        "counts": {"runs": len(planned), "done": len(planned), "failed": 0, "pending": 0},
        "keep_logs": "all",
        "runs": [None] * len(lines),
        "outputs": [],
    }
    write_manifest_text(out_dir, manifest_text(head, lines))
    return out_dir
