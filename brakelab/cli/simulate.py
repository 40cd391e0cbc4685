"""``brakelab simulate``: one run of the simulator, recorded to an MCAP log."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from brakelab.cli.choices import Manoeuvre, Strategy, Surface
from brakelab.cli.common import console, escape, handle_errors, parse_overrides, say
from brakelab.errors import BrakelabInputError

from brakelab.lazy import lazy_module

_truth_metrics = lazy_module("brakelab.simulation.truth_metrics")

def _truth_table(result) -> Table:
    m = result.metrics
    table = Table(title=escape(f"{result.scenario.manoeuvre} from {result.scenario.initial_speed_kmh:g} km/h on "
                        f"{result.scenario.surface} ({result.scenario.strategy}) — ground truth"))
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_column("unit")

    def row(label, key, unit, fmt="{:.3f}"):
        value = m.get(key)
        table.add_row(label, "n/a" if value is None else fmt.format(value), unit)

    row("initial speed", "initial_speed_kmh", "km/h", "{:.2f}")
    row("stopping distance", "stopping_distance_m", "m")
    row("time to stop", "time_to_stop_s", "s")
    row("reaction time", "reaction_time_s", "s")
    row("mean deceleration", "mean_decel_mps2", "m/s^2", "{:.2f}")
    row("MFDD (UN R13)", "mfdd_mps2", "m/s^2", "{:.2f}")
    row("peak deceleration", "peak_decel_mps2", "m/s^2", "{:.2f}")
    row("energy absorbed", "energy_absorbed_j", "J", "{:.0f}")
    sources = m.get("energy_sources_j") or 0.0
    if sources > 0:
        # where the energy went: every sink, as a share of what the stop gave up (they sum to 100 %)
        table.add_row("  of it: car's motion / wheel and rotor spin",
                      f"{m['energy_absorbed_j'] - m['energy_rotational_released_j']:.0f} / "
                      f"{m['energy_rotational_released_j']:.0f}", "J")
        if abs(m["energy_drive_j"]) > 1e-3 * sources:
            row("  plus motor drive work", "energy_drive_j", "J", "{:.0f}")
        if m["energy_gravity_j"] > 0:
            row("  plus gravity (downhill)", "energy_gravity_j", "J", "{:.0f}")
        total = 0.0
        for key, label in _truth_metrics.ENERGY_SINKS:
            share = m[f"energy_sink_{key}_share"]
            total += share
            table.add_row(f"  -> {label}", f"{100 * share:.1f}", "%")
        table.add_row("  -> sum", f"{100 * total:.1f}", "%")
    row("max disc temperature", "max_disc_temp_c", "degC", "{:.0f}")
    locked = m.get("lockup_order") or []
    table.add_row("lock-ups (order)", ", ".join(w.upper() for w in locked) or "none", "")
    if result.scenario.abs:
        table.add_row("ABS cycles front / rear", f"{m['abs_cycles_front']} / {m['abs_cycles_rear']}", "")
    return table


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    @handle_errors
    def simulate_cmd(
        vehicle: str = typer.Option("fenice", "--vehicle", help="Built-in vehicle name or vehicle YAML file."),
        set_: list[str] = typer.Option(None, "--set", help="Override a vehicle value: section.key=value (repeatable)."),
        speed_kmh: float = typer.Option(80.0, "--speed-kmh", help="Initial speed [km/h]."),
        surface: Surface = typer.Option(Surface.dry, "--surface", case_sensitive=False, help="Surface (dry and wet: the FS slicks)."),
        manoeuvre: Manoeuvre = typer.Option(Manoeuvre.ebs, "--manoeuvre", case_sensitive=False, help="What the run does."),
        strategy: Strategy = typer.Option(Strategy.friction, "--strategy", case_sensitive=False, help="Brake blending strategy."),
        abs_: bool = typer.Option(False, "--abs/--no-abs", help="Anti-lock braking."),
        grade_pct: float = typer.Option(0.0, "--grade-pct", help="Road grade, uphill positive [%]."),
        decel_mps2: float = typer.Option(8.0, "--decel-mps2", help="demand manoeuvre: requested deceleration [m/s^2]."),
        gnss: bool = typer.Option(False, "--gnss/--no-gnss", help="Log a GNSS speed sensor."),
        seed: int = typer.Option(0, "--seed", help="Seed of the sensor noise."),
        out: Path = typer.Option(Path("run.mcap"), "--out", help="MCAP log to write."),
        force: bool = typer.Option(False, "--force", help="Overwrite an existing log."),
    ) -> None:
        """Simulate one braking run, write its MCAP log and print the ground-truth metrics."""
        from brakelab.api import simulate_to_log

        if out.exists() and not force:
            raise BrakelabInputError("log already exists (use --force to overwrite)", field="--out", found=str(out))
        manoeuvre, surface, strategy = manoeuvre.value, surface.value, strategy.value
        scenario = {
            "manoeuvre": manoeuvre, "initial_speed_kmh": speed_kmh, "surface": surface, "strategy": strategy,
            "abs": abs_, "grade_pct": grade_pct, "gnss": gnss,
        }
        if manoeuvre == "demand":
            scenario["demand_profile"] = [{"t_s": 0.0, "value": 0.0}, {"t_s": 0.2, "value": decel_mps2}]
        result, path = simulate_to_log(vehicle, scenario, seed=seed, out=out, overrides=parse_overrides(set_))
        console.print(_truth_table(result))
        say(f"log written: {path}")
