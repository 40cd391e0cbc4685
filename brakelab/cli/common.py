"""Shared CLI helpers: error handling and exit codes.

Exit codes: 0 success, 1 criteria or regressions failed, 2 bad input or usage.
"""

from __future__ import annotations

import functools

import typer
from rich.console import Console

from brakelab.errors import BrakelabDataError, BrakelabInputError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2

console = Console()
err_console = Console(stderr=True)


def parse_overrides(items: list[str] | None) -> dict[str, str]:
    """``["brakes.balance_front=0.7", ...]`` -> dict. A malformed item is a usage error."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise BrakelabInputError(
                "override must look like section.key=value", field="--set", found=item
            )
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def handle_errors(func):
    """Turn a user's mistake into a clear message and exit code 2 (no traceback)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (BrakelabInputError, BrakelabDataError) as exc:
            err_console.print(f"[bold red]error:[/bold red] {exc}", highlight=False, soft_wrap=True)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except KeyboardInterrupt:
            err_console.print("interrupted", highlight=False)
            raise typer.Exit(130) from None

    return wrapper


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    err_console.print(f"[bold red]error:[/bold red] {message}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def is_ci() -> bool:
    """True when the CI environment variable is set to a true value."""
    import os

    return os.environ.get("CI", "").lower() not in ("", "0", "false", "no")
