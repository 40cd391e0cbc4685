"""Read campaign files (YAML), keeping the line of every key so errors can point at it.

The file is parsed once with PyYAML's composer: the node tree gives each key path its line
(``node.start_mark``), the constructed document gives the plain values.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from brakelab.errors import BrakelabInputError

KeyPath = tuple[str | int, ...]


@dataclass(frozen=True)
class CampaignSource:
    """A campaign file as read: its values, the line of each key path and its hash."""

    path: Path
    data: dict
    sha256: str
    lines: dict[KeyPath, int] = field(repr=False)

    @property
    def label(self) -> str:
        """The file name used in error messages."""
        return str(self.path)

    def line_of(self, loc: Sequence[Any]) -> int | None:
        """Line (1-based) of the longest prefix of ``loc`` that is in the file, or None."""
        parts = tuple(loc)
        for end in range(len(parts), 0, -1):
            line = self.lines.get(parts[:end])
            if line is not None:
                return line
        return None

    def error(self, message: str, loc: Sequence[Any], **details: Any) -> BrakelabInputError:
        """A BrakelabInputError naming this file, the key path ``loc`` and its line."""
        return BrakelabInputError(
            message, file=self.label, field=".".join(str(p) for p in loc) or None, line=self.line_of(loc), **details
        )


def _map_lines(node: yaml.Node, prefix: KeyPath, lines: dict[KeyPath, int], label: str) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key_node, value_node in node.value:
            key = key_node.value
            line = key_node.start_mark.line + 1
            if key in seen:
                raise BrakelabInputError(
                    f"key '{key}' given twice (first on line {seen[key]})",
                    file=label,
                    field=".".join(str(p) for p in prefix + (key,)),
                    line=line,
                )
            seen[key] = line
            lines[prefix + (key,)] = line
            _map_lines(value_node, prefix + (key,), lines, label)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            lines[prefix + (index,)] = item.start_mark.line + 1
            _map_lines(item, prefix + (index,), lines, label)


def read_campaign_file(path: str | Path) -> CampaignSource:
    """Read and parse a campaign file; the values are not validated here."""
    path = Path(path)
    if not path.is_file():
        raise BrakelabInputError("no such campaign file", file=str(path), expected="a YAML file")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BrakelabInputError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", file=str(path)) from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        raise BrakelabInputError(
            f"not valid YAML: {problem}", file=str(path), line=mark.line + 1 if mark else None
        ) from None
    finally:
        loader.dispose()
    if data is None:
        raise BrakelabInputError("the campaign file is empty", file=str(path), expected="name, vehicle, cases, ...")
    if not isinstance(data, dict):
        raise BrakelabInputError(
            "a campaign file must be a mapping of keys (name, vehicle, cases, ...)",
            file=str(path),
            expected="mapping",
            found=type(data).__name__,
        )
    lines: dict[KeyPath, int] = {}
    _map_lines(node, (), lines, str(path))
    return CampaignSource(path=path, data=data, sha256=hashlib.sha256(raw).hexdigest(), lines=lines)
