"""A seeded corpus of damaged logs through reading and analysis (issue 10): every damaged log
gives a clear error (exit 2, naming the file) or a result that warns about the damage, and no
criterion passes where the undamaged log fails it.

The corpus and its judging are those of ``benchmarks/fuzz_logs.py`` (which runs 1000 logs and
prints the counts): here a representative sample, every damage type on every base log (an EBS
stop and a demand stop, each with and without a data-section CRC).
"""

from __future__ import annotations

import importlib.util
import sys
from collections import Counter
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "fuzz_logs", Path(__file__).resolve().parents[1] / "benchmarks" / "fuzz_logs.py")
fuzz = importlib.util.module_from_spec(_SPEC)
sys.modules["fuzz_logs"] = fuzz  # (its dataclasses look their module up)
_SPEC.loader.exec_module(fuzz)

SCENARIOS = (fuzz.SCENARIOS[0], fuzz.SCENARIOS[2])
COUNT = 16 * 2 * len(SCENARIOS)  # every damage type on each of the four base logs


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    return fuzz.run(COUNT, 10, tmp_path_factory.mktemp("fuzz"), SCENARIOS)


def test_no_traceback_no_wrong_pass_no_silent_wrong_result(outcomes):
    bases, results = outcomes
    bad = [o for o in results if o.outcome in ("traceback", "wrong pass", "silent wrong")]
    assert not bad, "\n".join(f"{o.outcome}: case {o.case} {o.base} {o.kind} ({o.what}): {o.detail}" for o in bad)
    counts = Counter(o.outcome for o in results)
    assert counts["exit 2"] > 0 and counts["warned"] > len(results) // 2, counts


def test_every_damage_type_is_tried_on_every_base(outcomes):
    bases, results = outcomes
    tried = {(o.base, o.kind) for o in results}
    for base in bases:
        kinds = fuzz._DATA_KINDS + (fuzz._OUTSIDE_KINDS if base.data_crc else ())
        assert {(base.name, k) for k in kinds} <= tried, base.name
    # the undamaged logs fail every criterion of the corpus (so that a pass would be wrong)
    assert all(base.failing == set(base.criteria) for base in bases)


def test_exit_2_names_the_file_and_warnings_name_the_damage(outcomes):
    _, results = outcomes
    for o in results:
        if o.outcome == "exit 2":
            assert o.detail and ".mcap" in o.detail.split(":")[0], o
    chunk_damage = [o for o in results if o.kind in ("chunk:drop", "chunk:dup", "chunk:swap")]
    assert chunk_damage and all(o.outcome == "warned" for o in chunk_damage)


def test_the_corpus_is_deterministic(tmp_path):
    bases = fuzz.make_bases(tmp_path, SCENARIOS[:1])
    first = [(case, kind, what, raw) for case, _, kind, what, raw in fuzz.corpus(bases, 12, 3)]
    again = [(case, kind, what, raw) for case, _, kind, what, raw in fuzz.corpus(bases, 12, 3)]
    assert first == again
