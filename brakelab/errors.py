"""Errors raised for a user's mistakes (bad input or usage).

The CLI turns these into a one-paragraph message and exit code 2, never a traceback.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class BrakelabInputError(Exception):
    """Bad input: names the file, the field, what was expected and what was found."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        field: str | None = None,
        expected: str | None = None,
        found: object = None,
        suggestion: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.field = field
        self.expected = expected
        self.found = found
        self.suggestion = suggestion
        self.line = line
        self.column = column
        super().__init__(self.render())

    def render(self) -> str:
        where = ""
        if self.file:
            where = f"{self.file}"
            if self.line is not None:
                where += f":{self.line}"
                if self.column is not None:
                    where += f":{self.column}"
            where += ": "
        text = where
        if self.field:
            text += f"{self.field}: "
        text += self.message
        if self.expected is not None:
            text += f" (expected {self.expected}"
            if self.found is not None:
                text += f", found {self.found!r}"
            text += ")"
        if self.suggestion:
            text += f"; {self.suggestion}"
        return text


class BrakelabDataError(Exception):
    """A log or data file that cannot be read (not MCAP, damaged beyond salvage)."""


def did_you_mean(name: str, choices: Iterable[str]) -> str | None:
    """Return 'did you mean X?' for the closest of ``choices``, or None."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None
