"""Cases of the independent bench: ``make_case`` (model -> faults -> both log formats) and
``matrix`` (the cases x faults to run)."""

from __future__ import annotations

import functools
import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

from . import model
from .faults import FaultSpec, Timing, apply_faults
from .model import CaseSpec, TyreCurve
from .writers import (ROS_START_NS, vehicle_description, vehicle_values, write_brakelab_log, write_mapping,
                      write_ros2_bag, write_vehicle_file)


@dataclass
class Case:
    """One case on disk: both logs, the mapping and vehicle file of the bag, and the truth."""

    name: str
    spec: CaseSpec
    faults: FaultSpec
    seed: int
    folder: Path
    brakelab_log: Path
    ros_bag: Path
    mapping: Path
    vehicle_file: Path
    truth: dict                       # model.truth_metrics (times on the model clock)
    # model time of each format's t = 0 (brakelab: the log epoch; ROS: the earliest log time)
    time_zero_s: dict[str, float] = field(default_factory=dict)
    run: model.Run | None = None

    def summary(self) -> dict:
        return {"name": self.name, "seed": self.seed, "spec": self.spec.as_dict(), "faults": self.faults.as_dict(),
                "truth": self.truth, "time_zero_s": self.time_zero_s}


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """Hash of the bench's own sources (model, faults, writers, bench) and of the FENICE vehicle
    file its vehicle description starts from: a reused case must come from the same inputs
    (hashed once per process, as the code was loaded)."""
    from .writers import FENICE_YAML

    h = hashlib.sha256()
    for path in [Path(__file__).parent / n for n in ("model.py", "faults.py", "writers.py", "bench.py")] + [FENICE_YAML]:
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _slug(text: str) -> str:
    """A file name of a case name: ``+`` -> ``p``, ``%`` -> ``pct`` (``+3%`` and ``-3%`` stay apart)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text.replace("+", "p").replace("%", "pct")).strip("_")


def make_case(spec: CaseSpec, faults: FaultSpec, seed: int, folder: str | Path, *, keep_run: bool = False,
              truth_topic: bool = True, reuse: bool = False) -> Case:
    """Simulate ``spec`` with the model, apply ``faults`` (seeded), write both logs into ``folder``.
    ``reuse``: return the case already in ``folder`` when it was made from the same spec, faults,
    seed and bench sources (the logs do not depend on brakelab: an estimator can be rerun on them)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    name = _slug(f"{spec.name}__{faults.name}__s{seed}")
    files = {k: folder / f"{name}{ext}" for k, ext in (("bl", ".mcap"), ("bag", ".ros2.mcap"), ("map", ".mapping.yaml"),
                                                          ("veh", ".vehicle.yaml"), ("json", ".case.json"))}
    if reuse and not keep_run and all(p.exists() for p in files.values()):
        old = json.loads(files["json"].read_text())
        new = json.loads(json.dumps({"spec": spec.as_dict(), "faults": faults.as_dict(), "seed": seed,
                                     "source": source_hash(), "truth_topic": truth_topic}, default=str))
        if {k: old.get(k) for k in new} == new:
            return Case(name=name, spec=spec, faults=faults, seed=seed, folder=folder, brakelab_log=files["bl"],
                        ros_bag=files["bag"], mapping=files["map"], vehicle_file=files["veh"], truth=old["truth"],
                        time_zero_s=old["time_zero_s"])
    run = model.simulate_case(spec)
    samples = apply_faults(run, faults, seed)
    desc = vehicle_description(spec, faults)
    bl = write_brakelab_log(folder / f"{name}.mcap", samples, run, vehicle_values(desc), seed, truth=truth_topic)
    bag = write_ros2_bag(folder / f"{name}.ros2.mcap", samples, faults)
    mapping = write_mapping(folder / f"{name}.mapping.yaml", faults)
    veh = write_vehicle_file(folder / f"{name}.vehicle.yaml", desc)
    first_ros = min(float(s.t_s.min()) for s in samples.values() if len(s.t_s)) + 0.0005
    case = Case(name=name, spec=spec, faults=faults, seed=seed, folder=folder, brakelab_log=bl, ros_bag=bag,
                mapping=mapping, vehicle_file=veh, truth=run.metrics,
                time_zero_s={"brakelab": 0.0, "ros2": first_ros, "ros2_epoch_ns": ROS_START_NS},
                run=run if keep_run else None)
    files["json"].write_text(json.dumps(case.summary() | {"source": source_hash(), "truth_topic": truth_topic},
                                        indent=1, default=str))
    return case


# ---------------------------------------------------------------------------------------------
# the matrix

MU12 = TyreCurve(mu_peak=1.2, peak_slip=0.12, locked_ratio=0.75)
MU14 = TyreCurve(mu_peak=1.4, peak_slip=0.10, locked_ratio=0.70, load_sensitivity=0.12)
MU14_HIGH_SLIDE = TyreCurve(mu_peak=1.4, peak_slip=0.10, locked_ratio=0.80)
MU14_SHARP = TyreCurve(mu_peak=1.4, peak_slip=0.08, locked_ratio=0.6, E=-0.5)
MU10_FLAT = TyreCurve(mu_peak=1.0, peak_slip=0.15, locked_ratio=0.9, load_sensitivity=0.12)
MU14_SLIDE078 = TyreCurve(mu_peak=1.4, peak_slip=0.10, locked_ratio=0.78, load_sensitivity=0.12)
MU09 = TyreCurve(mu_peak=0.9, peak_slip=0.12, locked_ratio=0.82)
MU08_WET = TyreCurve(mu_peak=0.8, peak_slip=0.10, locked_ratio=0.8)

# The trigger falls between samples (cruise times off the sample grids). Truth mean
# decelerations spread around the 10 m/s^2 limit and 40 km/h stopping distances around 10 m, so
# that sensor errors can turn verdicts.
CASES: dict[str, CaseSpec] = {c.name: c for c in (
    CaseSpec(name="ebs80_mu12_axle", speed_kmh=80.0, tyre=MU12, cruise_s=2.0137),
    CaseSpec(name="ebs80_mu14_wheel", speed_kmh=80.0, tyre=MU14, brake_layout="wheel", cruise_s=1.9871),
    CaseSpec(name="ebs80_mu14_slide08", speed_kmh=80.0, tyre=MU14_HIGH_SLIDE, cruise_s=2.0213),
    CaseSpec(name="ebs80_mu14_slide078_wheel", speed_kmh=80.0, tyre=MU14_SLIDE078, brake_layout="wheel", cruise_s=2.0041),
    CaseSpec(name="ebs120_coast_mu12", speed_kmh=120.0, tyre=MU12, coast_s=1.5, cruise_s=1.0077),
    CaseSpec(name="ebs40_mu12", speed_kmh=40.0, tyre=MU12, cruise_s=1.9923),
    CaseSpec(name="ebs40_mu09", speed_kmh=40.0, tyre=MU09, cruise_s=2.0051, brake_layout="wheel"),
    CaseSpec(name="ebs60_mu14_sharp_wheel", speed_kmh=60.0, tyre=MU14_SHARP, brake_layout="wheel", ebs_delay_s=0.13,
             cruise_s=2.0311),
    CaseSpec(name="ebs80_mu10_flat_lowp", speed_kmh=80.0, tyre=MU10_FLAT, front_pressure_bar=22.0, rear_pressure_bar=9.0,
             ramp_s=0.15, cruise_s=1.9789),
    CaseSpec(name="ebs80_mu12_lowp_slowramp", speed_kmh=80.0, tyre=MU12, front_pressure_bar=26.0, rear_pressure_bar=11.0,
             ramp_s=0.3, cruise_s=2.0173),
    CaseSpec(name="ebs80_mu08_wet", speed_kmh=80.0, tyre=MU08_WET, front_pressure_bar=60.0, rear_pressure_bar=20.0,
             cruise_s=1.9957),
    CaseSpec(name="ebs120_coast_mu14_wheel", speed_kmh=120.0, tyre=MU14, coast_s=1.5, brake_layout="wheel", cruise_s=1.0119),
)}

NOMINAL = FaultSpec()
REORDERED = ("rr", "fl", "rl", "fr")


def _faults() -> dict[str, FaultSpec]:
    f = NOMINAL
    out = {
        "nominal": f,
        "imu_scale+3%": f.with_(name="imu_scale+3%", imu_scale=0.03),
        "imu_scale-3%": f.with_(name="imu_scale-3%", imu_scale=-0.03),
        "imu_scale+1.5%": f.with_(name="imu_scale+1.5%", imu_scale=0.015),
        "imu_scale-1.5%": f.with_(name="imu_scale-1.5%", imu_scale=-0.015),
        "imu_scale+2%": f.with_(name="imu_scale+2%", imu_scale=0.02),
        "imu_scale-2%": f.with_(name="imu_scale-2%", imu_scale=-0.02),
        "imu_bias+0.3": f.with_(name="imu_bias+0.3", imu_bias_mps2=0.3),
        "imu_bias-0.3": f.with_(name="imu_bias-0.3", imu_bias_mps2=-0.3),
        "imu_pitch+2deg": f.with_(name="imu_pitch+2deg", imu_pitch_deg=2.0),
        "imu_pitch-2deg": f.with_(name="imu_pitch-2deg", imu_pitch_deg=-2.0),
        "imu_height0.3m": f.with_(name="imu_height0.3m", imu_height_m=0.3),
        "radius+2%": f.with_(name="radius+2%", radius_err=(0.02,) * 4),
        "radius-2%": f.with_(name="radius-2%", radius_err=(-0.02,) * 4),
        "latency20ms": f.with_(name="latency20ms", imu=Timing(500.0, latency_s=0.02, quantum=0.002),
                               wheel=Timing(200.0, latency_s=0.02, quantum=0.01),
                               pressure=Timing(500.0, latency_s=0.02, quantum=0.1)),
        "latency_mixed": f.with_(name="latency_mixed", imu=Timing(500.0, latency_s=0.0, quantum=0.002),
                                 wheel=Timing(200.0, latency_s=0.015, quantum=0.01),
                                 pressure=Timing(500.0, latency_s=0.005, quantum=0.1), ebs=Timing(50.0, latency_s=0.01)),
        "rates_low": f.with_(name="rates_low", imu=Timing(100.0, quantum=0.002), wheel=Timing(50.0, quantum=0.01),
                             pressure=Timing(50.0, quantum=0.1), ebs=Timing(10.0)),
        "rates_high": f.with_(name="rates_high", imu=Timing(1000.0, quantum=0.002), wheel=Timing(1000.0, quantum=0.01),
                              pressure=Timing(1000.0, quantum=0.1), ebs=Timing(100.0)),
        "jitter": f.with_(name="jitter", imu=Timing(500.0, jitter_s=0.0004, quantum=0.002),
                          wheel=Timing(200.0, jitter_s=0.001, quantum=0.01), pressure=Timing(500.0, jitter_s=0.0004, quantum=0.1),
                          ebs=Timing(50.0, jitter_s=0.002)),
        "dropouts": f.with_(name="dropouts", imu=Timing(500.0, quantum=0.002, dropouts=2),
                            wheel=Timing(200.0, quantum=0.01, dropouts=2), pressure=Timing(500.0, quantum=0.1, dropouts=1),
                            ebs=Timing(50.0, dropouts=1)),
        "clock_offset": f.with_(name="clock_offset", imu=Timing(500.0, clock_offset_s=0.012, quantum=0.002),
                                wheel=Timing(200.0, clock_offset_s=-0.008, quantum=0.01),
                                pressure=Timing(500.0, clock_offset_s=0.004, quantum=0.1)),
        "coarse_quantum": f.with_(name="coarse_quantum", imu=Timing(500.0, quantum=0.02), wheel=Timing(200.0, quantum=0.1),
                                  pressure=Timing(500.0, quantum=1.0)),
        "ebs10hz": f.with_(name="ebs10hz", ebs=Timing(10.0, phase_s=0.037)),
        # the first sample reading "triggered" 1 ms after the trigger: the change is 99 ms wide
        "ebs10hz_late": f.with_(name="ebs10hz_late", ebs=Timing(10.0, after_trigger_s=0.001)),
        "joint_order": f.with_(name="joint_order", joint_order=REORDERED),
        "wheel_cutoff": f.with_(name="wheel_cutoff", wheel_cutoff_radps=3.0),
    }
    # worst corners: everyday calibration errors together, with the timing of a slow stack; the
    # mounting pitch adds to the bias (a nose-down mount reads -g sin(2 deg) = -0.34 m/s^2)
    slow = dict(imu=Timing(200.0, latency_s=0.01, jitter_s=0.0005, quantum=0.005, dropouts=1),
                wheel=Timing(100.0, latency_s=0.02, jitter_s=0.001, quantum=0.05, dropouts=1),
                pressure=Timing(100.0, latency_s=0.01, quantum=0.5), ebs=Timing(10.0, phase_s=0.061))
    for sc in (0.03, -0.03):
        for b in (0.3, -0.3):
            for rr in (0.02, -0.02):
                nm = f"corner_scale{sc:+.0%}_bias{b:+.1f}_radius{rr:+.0%}"
                out[nm] = f.with_(name=nm, imu_scale=sc, imu_bias_mps2=b, radius_err=(rr,) * 4, imu_pitch_deg=-2.0 if b > 0 else 2.0,
                                  joint_order=REORDERED, **slow)
    return out


FAULTS = _faults()

CI_MATRIX = (
    ("ebs80_mu12_axle", "nominal"),
    ("ebs80_mu12_axle", "imu_scale+1.5%"),
    ("ebs80_mu12_axle", "imu_scale-3%"),
    ("ebs80_mu14_wheel", "imu_scale+2%"),
    ("ebs80_mu14_wheel", "radius-2%"),
    ("ebs80_mu14_slide08", "imu_scale-2%"),
    ("ebs80_mu14_slide078_wheel", "imu_scale-1.5%"),
    ("ebs80_mu14_slide078_wheel", "imu_bias+0.3"),
    ("ebs120_coast_mu12", "nominal"),
    ("ebs120_coast_mu12", "imu_pitch-2deg"),
    ("ebs60_mu14_sharp_wheel", "imu_height0.3m"),
    ("ebs40_mu12", "latency20ms"),
    ("ebs40_mu09", "rates_low"),
    ("ebs40_mu09", "latency_mixed"),
    ("ebs60_mu14_sharp_wheel", "jitter"),
    ("ebs60_mu14_sharp_wheel", "dropouts"),
    ("ebs80_mu10_flat_lowp", "clock_offset"),
    ("ebs80_mu12_lowp_slowramp", "coarse_quantum"),
    ("ebs80_mu08_wet", "ebs10hz_late"),
    ("ebs120_coast_mu14_wheel", "corner_scale+3%_bias+0.3_radius-2%"),
)


def matrix(level: str = "ci") -> list[tuple[CaseSpec, FaultSpec, int]]:
    """(case, faults, seed) to run. ``ci``: 20 pairs, each fault type at least once; ``full``:
    every case with every fault (corners included), seeds 1 and 2 for the nominal timing."""
    if level == "ci":
        return [(CASES[c], FAULTS[f], 1 + k) for k, (c, f) in enumerate(CI_MATRIX)]
    if level == "full":
        out = []
        for c in CASES.values():
            for f in FAULTS.values():
                out.append((c, f, 1))
            out.append((c, NOMINAL, 2))
        return out
    raise ValueError(f"level: expected 'ci' or 'full', found {level!r}")
