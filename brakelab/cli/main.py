"""The ``brakelab`` command. Each area registers its commands from its own module."""

from __future__ import annotations

import importlib

import typer

from brakelab import __version__
from brakelab.cli.choices import install_choice_suggestions

install_choice_suggestions()

app = typer.Typer(
    name="brakelab",
    help="Braking test tool for Formula Student electric driverless cars.",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # help text is plain: "[km/h]" is a unit, not rich markup
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"brakelab {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version."),
) -> None:
    """brakelab: simulate, run campaigns, analyse logs and report on braking."""


# Each module defines register(app). Order = order in --help.
_COMMAND_MODULES = (
    "brakelab.cli.simulate",
    "brakelab.cli.vehicle",
    "brakelab.cli.campaign",
    "brakelab.cli.inspect",
    "brakelab.cli.analyse",
    "brakelab.cli.report",
    "brakelab.cli.design",
    "brakelab.cli.accumulator",
)

for _name in _COMMAND_MODULES:
    try:
        _mod = importlib.import_module(_name)
    except ModuleNotFoundError as _exc:  # an area not built yet
        if _exc.name != _name:
            raise
        continue
    _mod.register(app)


if __name__ == "__main__":
    app()
