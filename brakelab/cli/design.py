"""``brakelab design ...``: the brake design diagrams of the seed (Fig. 2.1-2.3, eq. 2.13-2.17).

Each command prints its numbers as tables and, with ``--out DIR``, writes the figures as PNG
and SVG (existing files are kept unless ``--force``).
"""

from __future__ import annotations

from pathlib import Path


import typer
from rich.markup import escape
from rich.table import Table

from brakelab.cli.common import console, handle_errors, parse_overrides
from brakelab.units import kmh_to_mps

from brakelab.lazy import lazy_module

_diagrams = lazy_module("brakelab.design.diagrams")
_plots = lazy_module("brakelab.design.plots")
_vehicle_file = lazy_module("brakelab.io.vehicle_file")
_files = lazy_module("brakelab.io.files")
_plotting = lazy_module("brakelab.plotting")

design_app = typer.Typer(help="Brake design diagrams (seed chapter 2).", no_args_is_help=True)

VehicleOpt = typer.Option("fenice", "--vehicle", help="Built-in vehicle name or vehicle file.")
SetOpt = typer.Option(None, "--set", help="Override a vehicle parameter, e.g. brakes.balance_front=0.7.")
OutOpt = typer.Option(None, "--out", help="Directory for the figures (PNG and SVG).")
ForceOpt = typer.Option(False, "--force", help="Replace figure files that already exist in --out.")


def _print_table(title: str, frame: "pandas.DataFrame") -> None:
    table = Table(title=escape(title), title_justify="left", header_style="bold")
    for col in frame.columns:
        table.add_column(escape(str(col)), justify="left" if frame[col].dtype == object else "right")
    for row in frame.itertuples(index=False):
        table.add_row(*(escape(f"{v:.4g}" if isinstance(v, float) else str(v)) for v in row))
    console.print(table)


def _check_out(out: Path | None, stems: list[str], force: bool) -> None:
    """Fail before any work when a figure file exists and ``--force`` is not given."""
    if out is not None:
        _files.check_writable(out, [f"{s}.{fmt}" for s in stems for fmt in ("png", "svg")], overwrite=force)


def _write_figures(out: Path | None, figures: dict, force: bool) -> None:
    if out is None:
        return
    files = {}
    for stem, fig in figures.items():
        for fmt in ("png", "svg"):
            files[f"{stem}.{fmt}"] = _plotting.render(fig, fmt)
    for path in _files.write_files(out, files, overwrite=force):
        console.print(f"wrote {path}", highlight=False)


@design_app.command("forces")
@handle_errors
def forces(
    mu: list[float] = typer.Option([1.8], "--mu", help="Peak friction of the surface; repeat for several."),
    speed_kmh: float = typer.Option(80.0, "--speed-kmh", help="Speed for the regen limit [km/h]."),
    soc: float | None = typer.Option(
        None, "--soc", help="State of charge for the charge limit (default: the vehicle's)."
    ),
    vehicle: str = VehicleOpt,
    set_: list[str] | None = SetOpt,
    out: Path | None = OutOpt,
    force: bool = ForceOpt,
) -> None:
    """Maximum axle braking forces (Fig. 2.2) and the front-vs-rear force diagram (Fig. 2.3)."""
    _check_out(out, [f"axle_forces_mu{u:g}" for u in mu] + ["force_diagram"], force)
    veh = _vehicle_file.load_vehicle(vehicle, parse_overrides(set_))
    axle = [_diagrams.axle_force_limits(veh, u) for u in mu]
    fd = _diagrams.force_diagram(veh, tuple(mu), kmh_to_mps(speed_kmh), soc)
    for a in axle:
        _print_table(f"Maximum axle braking forces, mu {a.mu:g} (seed eq. 2.13, Fig. 2.2)", a.table())
        e = _diagrams.effective_lockup(veh, a.mu)
        console.print(
            f"quasi-static (eq. 2.13-2.17, F = T/r, no load sensitivity): balance {a.balance_front:.3f}, "
            f"{a.lockup_axle} axle locks first at {a.lockup_decel_mps2:.2f} m/s^2, braking efficiency "
            f"{a.efficiency:.3f} (eq. 2.17)\n"
            f"effective (load sensitivity, wheel and rotor spin inertia, installed valve and limits; what the "
            f"simulator does): {e.axle} axle locks first at {e.decel_mps2:.2f} m/s^2, ground balance "
            f"{e.ground_balance:.3f}, efficiency {e.efficiency:.3f} (D / mu g), {e.efficiency_attainable:.3f} of the "
            f"{e.attainable_decel_mps2:.2f} m/s^2 the tyres allow at their loads",
            highlight=False,
        )
    _print_table("Installed distribution against the lock-up boundaries (eq. 2.14, Fig. 2.3)", fd.table())
    r = fd.regen
    console.print(
        f"regen limit at {speed_kmh:g} km/h, SOC {r.soc:.2f}: {r.force_n:.0f} N ({r.decel_mps2:.2f} m/s^2, "
        f"{r.power_w / 1e3:.1f} kW at the wheels), limited by {r.limited_by}; motor envelope {r.motor_force_n:.0f} N "
        f"at {r.motor_speed_rpm:.0f} rpm, charge {r.charge_current_a:.1f} A x {r.pack_voltage_v:.0f} V = "
        f"{r.charge_power_w / 1e3:.1f} kW",
        highlight=False,
    )
    figures = {f"axle_forces_mu{a.mu:g}": _plots.axle_forces_figure(a) for a in axle}
    figures["force_diagram"] = _plots.force_diagram_figure(fd)
    _write_figures(out, figures, force)


@design_app.command("balance")
@handle_errors
def balance(
    mu_range: tuple[float, float] = typer.Option((0.6, 1.8), "--mu-range", help="Lowest and highest peak friction."),
    vehicle: str = VehicleOpt,
    set_: list[str] | None = SetOpt,
    out: Path | None = OutOpt,
    force: bool = ForceOpt,
) -> None:
    """Ideal balance against mu (eq. 2.16), braking efficiency of the installed balance
    (eq. 2.17), and the balance that maximises the worst-case efficiency over the range."""
    _check_out(out, ["balance"], force)
    veh = _vehicle_file.load_vehicle(vehicle, parse_overrides(set_))
    bd = _diagrams.balance_diagram(veh, *mu_range)
    _print_table("Ideal balance and braking efficiency against mu (seed eq. 2.16, 2.17; 'eff. effective': the "
                 "installed distribution with load sensitivity and spin inertia, D / mu g)", bd.table())
    console.print(
        f"installed balance {bd.balance_front:.3f}: worst efficiency {bd.installed_worst_efficiency:.3f} over mu "
        f"{mu_range[0]:g}..{mu_range[1]:g}; best balance {bd.best_balance:.3f}: worst efficiency "
        f"{bd.best_worst_efficiency:.3f}",
        highlight=False,
    )
    _write_figures(out, {"balance": _plots.balance_figure(bd)}, force)


@design_app.command("slip-curves")
@handle_errors
def slip_curves(
    surface: list[str] | None = typer.Option(None, "--surface", help="Surface name (repeat); default all."),
    out: Path | None = OutOpt,
    force: bool = ForceOpt,
) -> None:
    """Friction against slip of the surfaces (Fig. 2.1)."""
    _check_out(out, ["slip_curves"], force)
    sc = _diagrams.slip_curves(tuple(surface or ()))
    _print_table("Friction against slip, Burckhardt model (seed Fig. 2.1)", sc.table())
    _write_figures(out, {"slip_curves": _plots.slip_curves_figure(sc)}, force)


def register(app: typer.Typer) -> None:
    app.add_typer(design_app, name="design")
