"""The ``brakelab`` command. Each area registers its commands from its own module."""

from __future__ import annotations

import importlib
import os
import sys

# pydantic scans every installed distribution's entry points for plugins when it builds the first
# model's validator (5-15 ms at each start, with a hundred packages installed). brakelab's
# schemas (vehicle, campaign, mapping, criteria) are not meant to be instrumented by pydantic
# plugins: the command turns their loading off, as typer does for its own adapters. A value
# the user set is kept.
os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "1")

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


# Each module defines register(app). Order = order in --help. Each module is listed with the
# top-level commands it registers.
_COMMAND_MODULES: dict[str, tuple[str, ...]] = {
    "brakelab.cli.simulate": ("simulate",),
    "brakelab.cli.vehicle": ("vehicle",),
    "brakelab.cli.campaign": ("run", "campaign"),
    "brakelab.cli.inspect": ("inspect",),
    "brakelab.cli.analyse": ("analyse",),
    "brakelab.cli.report": ("report",),
    "brakelab.cli.design": ("design",),
    "brakelab.cli.accumulator": ("accumulator",),
}


def _modules_for(argv: list[str], command: bool) -> list[str]:
    """The command modules to import: when this process is the ``brakelab`` command
    (``command``), only the one that defines the command its command line names (``brakelab
    analyse LOG`` does not compile and import the campaign, report or design commands: issue
    12, start-up); else all of them: ``--help``, ``--version``, shell completion, a misspelt
    command (its "Did you mean" needs the list), and ``app`` imported as a library (tests, a
    script that calls ``app([...])`` with arguments of its own)."""
    first = argv[1] if command and len(argv) > 1 else ""
    for module, commands in _COMMAND_MODULES.items():
        if first in commands:
            return [module]
    return list(_COMMAND_MODULES)


def _register(modules: list[str]) -> None:
    for name in modules:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:  # an area not built yet
            if exc.name != name:
                raise
            continue
        mod.register(app)


def _is_the_command() -> bool:
    """True in the ``brakelab`` console script (``brakelab``, ``brakelab.exe``,
    ``brakelab-script.py``) and in ``python -m brakelab.cli.main``."""
    name = os.path.splitext(os.path.basename(sys.argv[0] if sys.argv else ""))[0]
    return __name__ == "__main__" or name.removesuffix("-script") == "brakelab"


_register(_modules_for(sys.argv, _is_the_command()))


if __name__ == "__main__":
    app()
