"""Read campaign files (YAML), keeping the position of every key so errors can point at it.

The file is read by :func:`brakelab.io.safe_yaml.read_yaml_file` (guards against alias bombs,
deep nesting, NUL bytes, bad encodings, non-finite numbers; YAML 1.2 numbers): the node tree
gives each key path its line and column, the constructed document the plain values.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from brakelab.errors import BrakelabInputError
from brakelab.io.safe_yaml import KeyPath, Position, read_yaml_file

__all__ = ["CampaignSource", "KeyPath", "read_campaign_file"]


@dataclass(frozen=True)
class CampaignSource:
    """A campaign file as read: its values, the position of each key path and its hash."""

    path: Path
    data: dict
    sha256: str
    positions: dict[KeyPath, Position] = field(repr=False)

    @property
    def label(self) -> str:
        """The file name used in error messages."""
        return str(self.path)

    @property
    def lines(self) -> dict[KeyPath, int]:
        """The line of each key path (1-based)."""
        return {key: pos[0] for key, pos in self.positions.items()}

    def position_of(self, loc: Sequence[Any]) -> Position | None:
        """(line, column) of the longest prefix of ``loc`` that is in the file, or None."""
        parts = tuple(loc)
        for end in range(len(parts), -1, -1):  # () is the document itself
            pos = self.positions.get(parts[:end])
            if pos is not None:
                return pos
        return None

    def line_of(self, loc: Sequence[Any]) -> int | None:
        """Line (1-based) of the longest prefix of ``loc`` that is in the file, or None."""
        pos = self.position_of(loc)
        return pos[0] if pos else None

    def error(self, message: str, loc: Sequence[Any], **details: Any) -> BrakelabInputError:
        """A BrakelabInputError naming this file, the key path ``loc`` and its line and column."""
        pos = self.position_of(loc)
        return BrakelabInputError(
            message, file=self.label, field=".".join(str(p) for p in loc) or None,
            line=pos[0] if pos else None, column=pos[1] if pos else None, **details,
        )


def read_campaign_file(path: str | Path, what: str = "campaign file") -> CampaignSource:
    """Read and parse a campaign file; the values are not validated here. A campaign file
    (``what`` left as is) may be a bundled campaign's bare name (``quick``)."""
    if what == "campaign file":
        from brakelab.io.bundled_campaigns import resolve_campaign

        path = resolve_campaign(path)
    source = read_yaml_file(path, what)
    data = source.data
    keys = "name, vehicle, cases, ..." if what == "campaign file" else "metric: {max: ..., min: ...}"
    if data is None:
        raise BrakelabInputError(f"the {what} is empty", file=source.label, line=1, column=1, expected=keys)
    if not isinstance(data, dict):
        raise BrakelabInputError(
            f"a {what} must be a mapping of keys ({keys})",
            file=source.label, line=1, column=1, expected="mapping", found=type(data).__name__,
        )
    return CampaignSource(path=source.path, data=data, sha256=hashlib.sha256(source.raw).hexdigest(),
                          positions=source.positions)
