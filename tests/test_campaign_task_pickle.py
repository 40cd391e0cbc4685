"""A campaign task's pickle (issue 13): its vehicle's sections and its scenario's profiles go as
their own pickles, made once per object in the client and loaded once per distinct pickle in a
worker (``executors.RunTask.__reduce__``). The task loaded must be the one a plain pickle of its
fields gives: every model of the same class with the same state (``__dict__`` values, the fields
set, extra and private), for the runs of several campaigns, in the client's process and in
another process (a worker's caches), with the caches warm and cleared.
"""

from __future__ import annotations

import dataclasses
import pickle
import subprocess
import sys
from multiprocessing.reduction import ForkingPickler
from pathlib import Path

import pytest
from pydantic import BaseModel

import brakelab.campaign.executors as ex
import brakelab.campaign.runner as runner
from brakelab.campaign.expand import plan_campaign

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))
from bench_campaign import monte_carlo_campaign  # noqa: E402


def state(value):
    """Everything pickle keeps of a value, models recursively (class, __dict__, fields set, extra, private)."""
    if isinstance(value, BaseModel):
        st = value.__getstate__()
        return (type(value), {k: state(v) for k, v in st["__dict__"].items()}, sorted(st["__pydantic_fields_set__"]),
                st["__pydantic_extra__"], st["__pydantic_private__"])
    if isinstance(value, (tuple, list)):
        return (type(value), [state(v) for v in value])
    if isinstance(value, dict):
        return (dict, {k: state(v) for k, v in value.items()})
    if isinstance(value, float):
        return (float, value.hex())
    return (type(value), value)


def task_state(task) -> list:
    return [state(getattr(task, f.name)) for f in dataclasses.fields(task)]


def plain(task):
    """The task as a plain pickle of its fields loads it."""
    return ex.RunTask(*[pickle.loads(pickle.dumps(getattr(task, f.name))) for f in dataclasses.fields(task)])


@pytest.fixture(scope="module")
def tasks(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plans")
    spec = folder / "mc.yaml"
    spec.write_text(monte_carlo_campaign(12))
    files = [spec] + [REPO / "brakelab" / "campaigns" / f"{name}.yaml"
                      for name in ("quick", "fs_ebs_test", "brake_balance_sweep", "regen_strategies")]
    out = []
    for path in files:
        for run in plan_campaign(path).runs:
            e = runner._entry(run)
            meta = {k: e[k] for k in ("id", "case", "parameters", "seed", "criteria")}
            out.append(ex.RunTask(run.id, run.vehicle, run.scenario, run.seed, str(folder), meta, "failed"))
    return out


def _clear():
    ex._PART_PICKLES.clear()
    ex._PARTS.clear()


@pytest.mark.parametrize("warm", [False, True])
def test_a_task_loads_as_a_plain_pickle_of_its_fields_loads(tasks, warm):
    if not warm:
        _clear()
    for protocol in (None, pickle.HIGHEST_PROTOCOL):
        for task in tasks:
            data = bytes(ForkingPickler.dumps(task, protocol))  # what a process pool sends
            loaded = pickle.loads(data)
            assert type(loaded) is ex.RunTask and loaded == task
            assert task_state(loaded) == task_state(plain(task)), task.id


def test_parts_are_shared_only_between_equal_pickles(tasks):
    _clear()
    loaded = [pickle.loads(pickle.dumps(t)) for t in tasks]
    for a, b, ta, tb in zip(loaded, loaded[1:], tasks, tasks[1:]):
        for name in type(ta.vehicle).model_fields:
            if not isinstance(getattr(ta.vehicle, name), BaseModel):
                continue
            same_source = getattr(ta.vehicle, name) is getattr(tb.vehicle, name)
            if getattr(a.vehicle, name) is getattr(b.vehicle, name):  # shared in the worker ...
                # ... only when the client's pickles of the two are the same bytes
                assert state(getattr(ta.vehicle, name)) == state(getattr(tb.vehicle, name)), name
            elif same_source:
                pytest.fail(f"{name}: one section object in the client, two in the worker")
    assert len(ex._PARTS) <= ex._CACHED_PARTS and len(ex._PART_PICKLES) <= ex._CACHED_PARTS


def test_a_task_loads_the_same_in_another_process(tasks, tmp_path):
    sample = tasks[:: max(1, len(tasks) // 25)]
    blobs = tmp_path / "tasks.pkl"
    blobs.write_bytes(pickle.dumps([bytes(ForkingPickler.dumps(t)) for t in sample]))
    states = tmp_path / "states.pkl"
    code = ("import pickle, sys; sys.path.insert(0, sys.argv[3]); import test_campaign_task_pickle as t; "
            "blobs = pickle.load(open(sys.argv[1], 'rb')); "
            "pickle.dump([t.task_state(pickle.loads(b)) for b in blobs], open(sys.argv[2], 'wb'))")
    subprocess.run([sys.executable, "-c", code, str(blobs), str(states), str(Path(__file__).parent)], check=True,
                   cwd=REPO)
    theirs = pickle.loads(states.read_bytes())
    assert theirs == [task_state(plain(t)) for t in sample]


def test_a_task_of_other_models_pickles_them_plainly(tasks):
    task = dataclasses.replace(tasks[0], vehicle=None, entry=None)
    assert pickle.loads(pickle.dumps(task)) == task
