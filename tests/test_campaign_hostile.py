"""Hostile campaign files: each one gives exit 2 with ``file:line:column: message``, no traceback,
in a few seconds and bounded memory (issue 10, finding 5).

The corpus is generated here from a list of cases: (id, the campaign file, the line the message
must name, a piece of the message). Cases that need a vehicle file of their own give it as
``VEHICLE`` edits of the bundled FENICE file.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import pytest
from typer.testing import CliRunner

from brakelab.campaign.expand import count_runs, load_campaign, plan_campaign
from brakelab.cli.main import app
from brakelab.errors import BrakelabInputError
from brakelab.io.safe_yaml import MAX_DEPTH, MAX_FILE_BYTES, parse_yaml_text

runner = CliRunner()
FENICE = resources.files("brakelab.vehicle").joinpath("data", "fenice.yaml").read_text()
HEAD = "name: t\ncases:\n  - name: a\n"  # a case's keys start on line 4, indented 4


def laughs(levels: int = 9, width: int = 10) -> str:
    """A "billion laughs" file: each level a list of ``width`` aliases of the one above."""
    out = ["name: t", 'l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        out.append(f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * width) + "]")
    out.append(f"cases: [{{name: a, sweep: {{mode: zip, parameters: {{grade_pct: *l{levels - 1}}}}}}}]")
    return "\n".join(out) + "\n"


def product(n_lists: int, n: int, repeats: int = 1) -> str:
    lists = ", ".join(f"{key}: {list(range(1, n + 1))}" for key in ("initial_speed_kmh", "grade_pct", "payload_kg",
                                                                     "trigger_time_s", "hold_time_s")[:n_lists])
    return HEAD + f"    repeats: {repeats}\n    sweep: {{mode: product, parameters: {{{lists}}}}}\n"


def vehicle_case(edit: tuple[str, str] | None, text: str | None = None) -> dict[str, str | bytes]:
    vehicle = text if text is not None else FENICE.replace(*edit)
    return {"c.yaml": "name: t\nvehicle: veh.yaml\ncases:\n  - name: a\n", "veh.yaml": vehicle}


# (id, file text (or bytes, or {name: content}), line named, piece of the message)
CASES: list[tuple[str, object, int, str]] = [
    # --- YAML itself: bombs, nesting, bytes, encodings
    ("billion-laughs", laughs(), 6, "more than 50,000 values once aliases are expanded"),
    ("laughs-in-criteria", "name: t\nx: &x [[1, 1, 1, 1, 1, 1, 1, 1, 1, 1]]\n" + "".join(
        f"x{k}: &x{k} [" + ", ".join([f"*x{'' if k == 0 else k - 1}"] * 10) + "]\n" for k in range(6))
     + "cases: [{name: a, criteria: {stopped: *x5}}]\n", 6, "aliases are expanded"),
    ("alias-loop", "name: t\ncases: &c [{name: a}, *c]\n", 2, "an alias refers to the node that contains it"),
    ("alias-loop-mapping", "name: t\nd: &d\n  e: *d\ncases: [{name: a}]\n", 2, "an alias refers to the node"),
    ("undefined-alias", "name: t\ncases: *nothing\n", 2, "found undefined alias"),
    ("nul-in-value", b"name: t\x00x\ncases: [{name: a}]\n", 1, "a NUL byte in the file"),
    ("nul-in-comment", b"name: t\n# a \x00 comment\ncases: [{name: a}]\n", 2, "a NUL byte"),
    ("bell-character", b"name: t\ncases: [{name: a\x07}]\n", 2, "control character U+0007"),
    ("escape-character", b"name: t\x1b[31m\ncases: [{name: a}]\n", 1, "control character U+001B"),
    ("5000-brackets", "name: t\ncases: " + "[" * 5000 + "\n", 2, f"nested more than {MAX_DEPTH} levels"),
    ("5000-braces", "name: t\ncases: " + "{a: " * 5000 + "\n", 2, f"nested more than {MAX_DEPTH} levels"),
    ("deep-block-nesting", "name: t\ncases:\n" + "".join("  " * k + f"- k{k}:\n" for k in range(1, 120)), 52,
     "nested more than"),
    ("latin-1", b"name: t\ndescription: caf\xe9\ncases: [{name: a}]\n", 2, "not UTF-8 text"),
    ("utf-16", "name: t\ncases: [{name: a}]\n".encode("utf-16"), 1, "not UTF-8 text"),
    ("truncated-utf8", b"name: t\ncases: [{name: \xe2\x82}]\n", 2, "not UTF-8 text"),
    ("tab-indent", "name: t\ncases:\n\t- name: a\n", 3, "not valid YAML"),
    ("unclosed-list", "name: t\ncases: [{name: a}\n", 3, "not valid YAML"),
    ("unclosed-quote", 'name: "t\ncases: [{name: a}]\n', 3, "not valid YAML"),
    ("two-documents", "name: t\ncases: [{name: a}]\n---\nname: u\n", 3, "expected a single document"),
    ("python-tag", "name: !!python/object/apply:os.system [ls]\ncases: [{name: a}]\n", 1, "could not determine a constructor"),
    ("custom-tag", "name: !secret t\ncases: [{name: a}]\n", 1, "could not determine a constructor"),
    ("float-tag-on-text", HEAD + "    hold_time_s: !!float abc\n", 4, "not a number: 'abc'"),
    ("int-tag-on-text", HEAD + "    repeats: !!int many\n", 4, "not an integer: 'many'"),
    ("huge-integer", HEAD + "    repeats: 1" + "0" * 40 + "\n", 4, "number too large"),
    ("file-too-large", "name: t\ncases: [{name: a}]\n" + "# padding padding padding\n" * (MAX_FILE_BYTES // 26 + 10),
     MAX_FILE_BYTES // 26 + 2, "larger than 2 MB"),
    ("wide-flat-list", HEAD + "    sweep: {mode: zip, parameters: {grade_pct: [" + "1, " * 60_000 + "]}}\n", 4,
     "more than 50,000 values"),
    ("empty", "", 1, "the campaign file is empty"),
    ("only-comments", "# nothing\n", 1, "the campaign file is empty"),
    ("a-list", "- name: a\n", 1, "must be a mapping"),
    ("a-scalar", "just text\n", 1, "must be a mapping"),
    # --- keys
    ("null-key", "name: t\n~: 1\ncases: [{name: a}]\n", 2, "a key must be text, found null"),
    ("None-key-in-case", HEAD + "    null: 3\n", 4, "a key must be text, found null"),
    ("integer-key", "name: t\ncriteria:\n  1: {max: 3}\ncases: [{name: a}]\n", 3, "a key must be text, found a number"),
    ("boolean-key", "name: t\ntrue: 1\ncases: [{name: a}]\n", 2, "a key must be text, found a boolean"),
    ("list-key", "name: t\n? [a, b]\n: 1\ncases: [{name: a}]\n", 2, "a key must be text, found a list"),
    ("duplicate-top-key", "name: t\nname: u\ncases: [{name: a}]\n", 2, "key 'name' given twice (first on line 1)"),
    ("duplicate-case-key", HEAD + "    surface: dry\n    surface: wet\n", 5, "key 'surface' given twice"),
    # --- non-finite numbers, wherever they are
    ("nan-hold-time", HEAD + "    hold_time_s: .nan\n", 4, "not a finite number: .nan"),
    ("inf-cool-down", HEAD + "    cool_down_s: .inf\n", 4, "not a finite number: .inf"),
    ("nan-demand-value", HEAD + "    manoeuvre: demand\n    demand_profile: [{t_s: 0, value: .nan}]\n", 5,
     "not a finite number"),
    ("neg-inf-demand-time", HEAD + "    demand_profile:\n      - {t_s: -.inf, value: 1}\n", 5, "not a finite number"),
    ("inf-from-x", HEAD + "    surface_changes: [{from_x_m: .inf, surface: wet}]\n", 4, "not a finite number"),
    ("nan-criterion-max", HEAD + "    criteria: {stopping_distance_m: {max: .nan}}\n", 4, "not a finite number"),
    ("inf-criterion-min", "name: t\ncriteria:\n  mean_decel_mps2: {min: -.Inf}\ncases: [{name: a}]\n", 3,
     "not a finite number"),
    ("nan-criterion-equals", HEAD + "    criteria: {mu_peak_est: .NaN}\n", 4, "not a finite number"),
    ("nan-sweep-value", HEAD + "    sweep: {mode: zip, parameters: {grade_pct: [1, .nan]}}\n", 4, "not a finite number"),
    ("inf-spread-std", HEAD + "    spread: {grade_pct: {normal_std: .inf}}\n", 4, "not a finite number"),
    ("inf-spread-uniform", HEAD + "    spread: {grade_pct: {uniform: [0, .inf]}}\n", 4, "not a finite number"),
    ("inf-vehicle-override", "name: t\nvehicle_overrides: {chassis.mass_kg: .inf}\ncases: [{name: a}]\n", 2,
     "not a finite number"),
    ("overflowing-float", HEAD + "    initial_speed_kmh: 1e999\n", 4, "not a finite number: 1e999"),
    ("explicit-nan-tag", HEAD + "    grade_pct: !!float nan\n", 4, "not a finite number"),
    ("nan-initial-soc", "name: t\ndefaults: {initial_soc: .nan}\ncases: [{name: a}]\n", 2, "not a finite number"),
    # --- size of the expansion, counted before expanding
    ("product-10^7", product(5, 25) .replace("repeats: 1", "repeats: 1000"), 2,
     "expands to 9,765,625,000 runs, more than the limit of 100,000"),
    ("product-10^6", product(3, 100), 2, "expands to 1,000,000 runs"),
    ("repeats-times-sweep", product(1, 200, repeats=1000), 2, "expands to 200,000 runs"),
    # --- schema
    ("missing-name", "cases: [{name: a}]\n", 1, "name: required key is missing"),
    ("missing-cases", "name: t\n", 1, "cases: required key is missing"),
    ("empty-cases", "name: t\ncases: []\n", 2, "cases: List should have at least 1 item"),
    ("cases-mapping", "name: t\ncases: {a: 1}\n", 2, "cases: Input should be a valid list"),
    ("unknown-top-key", "name: t\ncasez: []\ncases: [{name: a}]\n", 2, "unknown key"),
    ("speed-as-text", HEAD + "    initial_speed_kmh: fast\n", 4, "Input should be a valid number"),
    ("speed-1e6", HEAD + "    initial_speed_kmh: 1e6\n", 4, "less than or equal to 130"),
    ("negative-seed", "name: t\nseed: -1\ncases: [{name: a}]\n", 2, "seed: Input should be greater than or equal to 0"),
    ("fractional-repeats", HEAD + "    repeats: 1.5\n", 4, "valid integer"),
    ("repeats-zero", HEAD + "    repeats: 0\n", 4, "greater than or equal to 1"),
    ("sweep-mode", HEAD + "    sweep: {mode: cross, parameters: {grade_pct: [1]}}\n", 4, "sweep.mode"),
    ("zip-lengths", HEAD + "    sweep: {mode: zip, parameters: {grade_pct: [1, 2], payload_kg: [1]}}\n", 4,
     "zip needs lists of one length"),
    ("uniform-reversed", HEAD + "    spread: {grade_pct: {uniform: [5, 1]}}\n", 4,
     "uniform needs [low, high] with low < high, got [5.0, 1.0]"),
    ("unknown-metric", HEAD + "    criteria: {stoping_distance_m: {max: 1}}\n", 4, "did you mean 'stopping_distance_m'"),
    ("duplicate-case-name", "name: t\ncases:\n  - name: a\n  - name: a\n", 4, "case name 'a' is also used"),
    ("unknown-surface", HEAD + "    surface: lava\n", 4, "unknown surface"),
    ("surface-changes-order", HEAD + "    surface_changes: [{from_x_m: 5, surface: wet}, {from_x_m: 2, surface: dry}]\n",
     4, "increasing from_x_m"),
    ("release-above-initial", HEAD + "    initial_speed_kmh: 40\n    release_speed_kmh: 50\n", 5,
     "release_speed_kmh must be below initial_speed_kmh"),
    ("demand-time-decreasing", HEAD + "    demand_profile: [{t_s: 1, value: 1}, {t_s: 0, value: 2}]\n", 4,
     "t_s must not decrease"),
    ("pedal-above-one", HEAD + "    pedal_profile: [{t_s: 0, value: 2}]\n", 4, "pedal travel between 0 and 1"),
    ("unknown-manoeuvre", HEAD + "    manoeuvre: brake\n", 4, "manoeuvre"),
    ("empty-case-name", "name: t\ncases:\n  - name: ''\n", 3, "at least 1 character"),
    ("sweep-unknown-field", HEAD + "    sweep: {mode: zip, parameters: {initial_sped_kmh: [1]}}\n", 4,
     "did you mean 'initial_speed_kmh'"),
    ("spread-on-text", HEAD + "    spread: {surface: {normal_std: 1}}\n", 4, "normal_std needs a numeric nominal value"),
    ("identical-runs", "name: t\ncases:\n  - name: a\n    sweep: {mode: zip, parameters: {grade_pct: [1, 1.0]}}\n", 3,
     "identical to run 1"),
    ("payload-below-mass", HEAD + "    payload_kg: -200\n    vehicle_overrides: {chassis.mass_kg: 150}\n", 4,
     "vehicle mass plus payload must be positive"),
    ("unknown-vehicle-override", "name: t\nvehicle_overrides: {brakes.balanse_front: 0.6}\ncases: [{name: a}]\n", 2,
     "unknown vehicle parameter"),
    ("tiny-wheel-inertia", "name: t\nvehicle_overrides: {wheels.spin_inertia_front_kgm2: 0.00001}\ncases: [{name: a}]\n",
     2, "wheel spin inertia too small"),
    ("override-as-list", "name: t\nvehicle_overrides: {chassis.mass_kg: [1, 2]}\ncases: [{name: a}]\n", 2,
     "chassis.mass_kg"),
    # --- the vehicle file: named at the campaign's vehicle: line, with the vehicle file's own position
    ("vehicle-missing", "name: t\nvehicle: nowhere.yaml\ncases: [{name: a}]\n", 2, "no such vehicle file"),
    ("vehicle-inf-mass", vehicle_case(("mass_kg: {value: 277.0", "mass_kg: {value: .inf")), 2,
     "veh.yaml:13:20: chassis.mass_kg.value: not a finite number: .inf"),
    ("vehicle-nan-radius", vehicle_case(("rolling_radius_front_m: {value: 0.203", "rolling_radius_front_m: {value: .nan")),
     2, "not a finite number: .nan"),
    ("vehicle-negative-mass", vehicle_case(("mass_kg: {value: 277.0", "mass_kg: {value: -5")), 2,
     "veh.yaml:13:3: chassis.mass_kg: Input should be greater than 0"),
    ("vehicle-alias-bomb", vehicle_case(None, laughs()), 2, "aliases are expanded"),
    ("vehicle-nul", vehicle_case(None, FENICE[:200] + "\x00" + FENICE[200:]), 2, "a NUL byte"),
    ("vehicle-not-mapping", vehicle_case(None, "- 1\n- 2\n"), 2, "must be a mapping"),
    ("vehicle-latin-1", vehicle_case(None, "") | {"veh.yaml": FENICE.encode().replace(b"FENICE", b"F\xc9NICE", 1)}, 2,
     "not UTF-8"),
]


def _materialise(tmp_path: Path, content) -> Path:
    files = content if isinstance(content, dict) else {"c.yaml": content}
    for name, body in files.items():
        (tmp_path / name).write_bytes(body if isinstance(body, bytes) else body.encode())
    return tmp_path / "c.yaml"


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 60
    assert len({case[0] for case in CASES}) == len(CASES)


@pytest.mark.parametrize(("content", "line", "piece"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_hostile_campaign_exits_2_with_file_line_column(tmp_path, content, line, piece):
    path = _materialise(tmp_path, content)
    # CPU time, not wall time: a guard against a blow-up (minutes), blind to other load on the machine
    start = time.process_time()
    result = runner.invoke(app, ["campaign", "validate", str(path)])
    elapsed = time.process_time() - start
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit), result.exception  # no traceback: a clean exit
    assert "Traceback" not in result.output
    message = result.output.strip()
    assert re.match(r"^error: " + re.escape(f"{path}:{line}:") + r"\d+: ", message), message
    assert piece in message, message
    assert elapsed < 10.0, f"{elapsed:.1f} s"


HEAVY = ("billion-laughs", "laughs-in-criteria", "5000-brackets", "file-too-large", "wide-flat-list", "product-10^7",
         "vehicle-alias-bomb")
_MEMORY_SCRIPT = """
import re, resource, sys
from typer.testing import CliRunner
from brakelab.cli.main import app
runner = CliRunner()
runner.invoke(app, ["campaign", "validate", sys.argv[1]])  # warm up: imports, numba
status = open("/proc/self/status").read()
size = int(re.search(r"VmSize:\\s+(\\d+) kB", status).group(1)) * 1024
limit = size + 150 * 1024 * 1024  # address space: what the imports took plus 150 MB
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
for path in sys.argv[2:]:
    result = runner.invoke(app, ["campaign", "validate", path])
    print(path, result.exit_code, type(result.exception).__name__)
"""


def test_hostile_files_stay_within_bounded_memory(tmp_path):
    """The heaviest files are refused within 150 MB more address space than the imports took
    (a child process with RLIMIT_AS set: a blow-up would be a MemoryError, not exit 2)."""
    by_id = {c[0]: c for c in CASES}
    paths = []
    for name in HEAVY:
        folder = tmp_path / re.sub(r"\W", "_", name)
        folder.mkdir()
        paths.append(str(_materialise(folder, by_id[name][1])))
    warm = _materialise(tmp_path, HEAD)
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    out = subprocess.run([sys.executable, "-c", _MEMORY_SCRIPT, str(warm), *paths], capture_output=True, text=True,
                         env=env, timeout=300, check=True).stdout
    rows = [line.rsplit(" ", 2) for line in out.strip().splitlines()]
    assert len(rows) == len(HEAVY), out
    for path, code, exception in rows:
        assert (code, exception) == ("2", "SystemExit"), (path, code, exception)


def test_run_refuses_a_hostile_file_before_touching_the_out_dir(tmp_path):
    path = _materialise(tmp_path, HEAD + "    criteria: {stopping_distance_m: {max: .nan}}\n")
    out = tmp_path / "out"
    result = runner.invoke(app, ["run", str(path), "--out", str(out), "--jobs", "1", "--quiet", "--no-report"])
    assert result.exit_code == 2, result.output
    assert f"{path}:4:" in result.output
    assert not out.exists()


def test_yaml_12_numbers():
    data = parse_yaml_text(b"a: [1e6, 1E-3, .5, -.5, +2.5e+1, 1., 012, 0o17, 0x1f, 1_000, 3]\n"
                           b"b: [2020-01-01, 1:30, '1e6', yes, null, .]\n", "x.yaml").data
    assert data["a"] == [1e6, 1e-3, 0.5, -0.5, 25.0, 1.0, 12, 15, 31, 1000, 3]
    assert [type(v) for v in data["a"]] == [float] * 6 + [int] * 5
    assert data["b"] == ["2020-01-01", "1:30", "1e6", True, None, "."]


def test_scientific_notation_is_a_number_in_a_campaign(tmp_path):
    path = _materialise(tmp_path, HEAD + "    initial_speed_kmh: 4e1\n    hold_time_s: 5E-1\n    trigger_time_s: .25\n")
    (run,) = plan_campaign(path).runs
    assert (run.scenario.initial_speed_kmh, run.scenario.hold_time_s, run.scenario.trigger_time_s) == (40.0, 0.5, 0.25)


def test_merge_keys_still_work_and_an_override_is_not_a_duplicate(tmp_path):
    path = _materialise(tmp_path, "name: t\ndefaults: &d {surface: wet, grade_pct: 2}\n"
                                  "cases:\n  - name: a\n    <<: *d\n    grade_pct: 3\n")
    (run,) = plan_campaign(path).runs
    assert (run.scenario.surface, run.scenario.grade_pct) == ("wet", 3.0)


def test_max_runs_is_counted_before_expanding_and_can_be_raised(tmp_path):
    path = _materialise(tmp_path, product(2, 12))  # 144 runs
    campaign, _ = load_campaign(path)
    assert count_runs(campaign) == 144
    with pytest.raises(BrakelabInputError, match="expands to 144 runs, more than the limit of 100"):
        plan_campaign(path, max_runs=100)
    assert len(plan_campaign(path, max_runs=144).runs) == 144
    refused = runner.invoke(app, ["campaign", "validate", str(path), "--max-runs", "100"])
    assert refused.exit_code == 2 and "--max-runs" in refused.output
    accepted = runner.invoke(app, ["campaign", "show", str(path), "--max-runs", "200"])
    assert accepted.exit_code == 0, accepted.output


def test_a_ten_million_run_product_is_refused_at_once(tmp_path):
    path = _materialise(tmp_path, product(4, 60))  # 12,960,000 runs
    start = time.process_time()  # CPU time: refused before any run is built, whatever the load
    with pytest.raises(BrakelabInputError, match="12,960,000 runs"):
        plan_campaign(path)
    assert time.process_time() - start < 2.0


def test_an_infinite_mass_is_said_as_such_on_the_command_line(tmp_path):
    """``--set chassis.mass_kg=inf`` (text pydantic would read as a number) and a vehicle file
    with ``.inf``: "not a finite number", not a symptom further down (wheel inertia too small)."""
    for value in ("inf", ".inf", "nan", "-Infinity"):
        result = runner.invoke(app, ["simulate", "--set", f"chassis.mass_kg={value}", "--out", str(tmp_path / "x.mcap")])
        assert result.exit_code == 2, result.output
        assert "chassis.mass_kg: not a finite number" in result.output, result.output
    vehicle = tmp_path / "car.yaml"
    vehicle.write_text(FENICE.replace("mass_kg: {value: 277.0", "mass_kg: {value: .inf"))
    result = runner.invoke(app, ["simulate", "--vehicle", str(vehicle), "--out", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2
    assert f"{vehicle}:13:20: chassis.mass_kg.value: not a finite number" in result.output
    assert "inertia" not in result.output
    assert not (tmp_path / "x.mcap").exists()


def test_validate_applies_the_simulators_envelope_check(tmp_path):
    """The simulator's vehicle-envelope check (initial speed above the car's top speed, in
    ``build_params``) is run by ``validate`` for every run, at the key the value came from."""
    from brakelab.simulation import params

    if not hasattr(params, "check_envelope"):
        pytest.skip("the simulator's envelope check is not on this branch yet")
    path = _materialise(tmp_path, HEAD + "    sweep: {mode: zip, parameters: {initial_speed_kmh: [40, 125]}}\n")
    result = runner.invoke(app, ["campaign", "validate", str(path)])
    assert result.exit_code == 2, result.output
    assert f"{path}:4:" in result.output and "top speed" in result.output
    assert '(in the run with {"initial_speed_kmh": 125})' in result.output
