"""Shared CLI helpers: error handling, exit codes and printing user text safely.

Exit codes: 0 success, 1 criteria or regressions failed, 2 bad input or usage.

Rich reads ``[...]`` as markup: a file ``run[red].mcap`` would print as ``run.mcap`` and
"uniform needs [low, high]" would lose its words. Every message that echoes user input (file
names, keys, values, error texts) goes through :func:`escape` or the helpers below
(:func:`print_error`, :func:`print_warning`, :func:`say`), which style only the prefix.
"""

from __future__ import annotations

import functools
import sys

import typer
from rich.console import Console
from rich.markup import escape

from brakelab.errors import BrakelabDataError, BrakelabInputError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2

def _plain_width() -> int | None:
    """Piped output and CI logs are not 80 columns wide: no wrapping there (None on a terminal)."""
    import os
    import sys

    if sys.stdout.isatty() and os.environ.get("CI", "").lower() not in ("1", "true", "yes"):
        return None
    columns = os.environ.get("COLUMNS", "")
    return int(columns) if columns.isdigit() and int(columns) > 0 else 250


# emoji=False: a ":name:" in a file or run name is printed as written (and rich's emoji table, 3 ms
# of start-up, is never loaded)
console = Console(width=_plain_width(), emoji=False)
err_console = Console(stderr=True, width=_plain_width(), emoji=False)


def table_box():
    """Rounded boxes on a terminal; plain columns when piped or in CI (no box characters)."""
    from rich import box

    return box.ROUNDED if console.is_terminal and not is_ci() else None

__all__ = ["table_box", "EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT", "console", "err_console", "escape", "print_error",
           "print_warning", "say", "handle_errors", "fail", "parse_overrides", "is_ci"]


def print_error(message: object, out: Console | None = None) -> None:
    """``error: <message>`` on stderr; the message is printed as it is (no markup read in it)."""
    (out or err_console).print(f"[bold red]error:[/bold red] {escape(str(message))}", highlight=False, soft_wrap=True)


def print_warning(message: object, out: Console | None = None) -> None:
    """``warning: <message>`` on stderr; the message is printed as it is."""
    (out or err_console).print(f"[yellow]warning:[/yellow] {escape(str(message))}", highlight=False, soft_wrap=True)


def say(text: object, out: Console | None = None) -> None:
    """Print ``text`` as it is (no markup, no highlighting, no wrapping) on stdout or ``out``."""
    (out or console).print(str(text), markup=False, highlight=False, soft_wrap=True)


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
        import signal

        interrupted: list[int] = []

        def on_sigint(signum, frame):  # Python's own handler, remembering that it ran
            interrupted.append(signum)
            signal.default_int_handler(signum, frame)

        # Ctrl-C inside a callback from C (numba's LLVM, ctypes) cannot leave the callback:
        # Python reports it as "Exception ignored ..." with a traceback, and the C code goes on.
        # It is still the user's interrupt: no traceback, and exit 130 once the work returns
        swallowed: list[BaseException] = []
        hook = sys.unraisablehook

        def on_unraisable(unraisable):
            if isinstance(unraisable.exc_value, KeyboardInterrupt):
                swallowed.append(unraisable.exc_value)
            else:
                hook(unraisable)

        previous = None
        try:  # an ignored SIGINT (nohup) stays ignored; a thread other than the main one cannot
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                previous = signal.signal(signal.SIGINT, on_sigint)
        except ValueError:
            previous = None
        sys.unraisablehook = on_unraisable
        try:
            result = func(*args, **kwargs)
        except (BrakelabInputError, BrakelabDataError) as exc:
            print_error(exc)
            raise typer.Exit(EXIT_BAD_INPUT) from None
        except KeyboardInterrupt:
            err_console.print("interrupted", highlight=False)
            raise typer.Exit(130) from None
        except Exception:
            # Ctrl-C inside C++ code (matplotlib's Agg: "ValueError: Invalid bounding box") comes
            # out as another exception: it is still the user's interrupt
            if interrupted:
                err_console.print("interrupted", highlight=False)
                raise typer.Exit(130) from None
            raise
        finally:
            sys.unraisablehook = hook
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        if swallowed:
            err_console.print("interrupted", highlight=False)
            raise typer.Exit(130)
        return result

    return wrapper


def fail(message: str, code: int = EXIT_BAD_INPUT) -> None:
    print_error(message)
    raise typer.Exit(code)


def is_ci() -> bool:
    """True when the CI environment variable is set to a true value."""
    import os

    return os.environ.get("CI", "").lower() not in ("", "0", "false", "no")
