"""Read a user's YAML file (campaign, mapping, criteria, vehicle) defensively.

Every problem is a :class:`~brakelab.errors.BrakelabInputError` naming ``file:line:column``,
never a traceback, a MemoryError or a hang:

- size: at most :data:`MAX_FILE_BYTES`;
- encoding: UTF-8 (a BOM is allowed); a bad byte is reported by line and column;
- NUL and other control characters: refused with their position;
- nesting: at most :data:`MAX_DEPTH` levels of mappings and lists;
- aliases: the document, with every alias expanded, has at most :data:`MAX_EXPANDED_NODES`
  nodes (a "billion laughs" file is refused before anything is built), and no alias may refer
  to the node that contains it;
- keys: text only (``null:``, ``1:``, a list as a key are refused), no key twice in a mapping;
- numbers: YAML 1.2 style (``1e6``, ``1E-3``, ``.5``, ``-.5`` are floats; ``012`` is twelve,
  not ten; ``0o17`` is octal), and every number must be finite (``.nan``, ``.inf`` refused).

The result keeps the position of every key path (``("cases", 0, "name")``) for later errors.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from brakelab.errors import BrakelabInputError

MAX_FILE_BYTES = 2 * 1024 * 1024
MAX_DEPTH = 100
MAX_EXPANDED_NODES = 50_000  # values in the document, aliases expanded
MAX_INT_DIGITS = 18

KeyPath = tuple[str | int, ...]
Position = tuple[int, int]  # (line, column), both 1-based

_FLOAT = "tag:yaml.org,2002:float"
_INT = "tag:yaml.org,2002:int"
_STR = "tag:yaml.org,2002:str"
_MERGE = "tag:yaml.org,2002:merge"
_TIMESTAMP = "tag:yaml.org,2002:timestamp"  # not in YAML 1.2: dates stay text

# YAML 1.2 core schema numbers (plus '_' digit separators, accepted as PyYAML always has).
_FLOAT_RE = re.compile(
    r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_INT_RE = re.compile(r"^(?:[-+]?[0-9][0-9_]*|0o[0-7][0-7_]*|0x[0-9a-fA-F][0-9a-fA-F_]*)$")
# C0 controls other than tab, LF and CR; DEL; C1 controls (YAML forbids them unescaped)
_CONTROL_RE = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x84\x86-\x9f]")


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 numbers and a nesting limit."""

    yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag not in (_FLOAT, _INT, _TIMESTAMP)]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    _depth = 0
    _nodes = 0

    def compose_node(self, parent, index):  # noqa: D102 - PyYAML hook
        self._nodes += 1
        if self._nodes > MAX_EXPANDED_NODES:
            raise _Refused(f"too large: more than {MAX_EXPANDED_NODES:,} values", self.peek_event().start_mark)
        if self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent):
            self._depth += 1
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _Refused(f"nested more than {MAX_DEPTH} levels deep", mark)
            try:
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1
        return super().compose_node(parent, index)

    def construct_yaml_int(self, node):  # noqa: D102 - YAML 1.2: 012 is decimal
        value = self.construct_scalar(node).replace("_", "")
        sign = -1 if value.startswith("-") else 1
        value = value.lstrip("+-")
        if value.startswith("0o"):
            return sign * int(value[2:], 8)
        if value.startswith("0x"):
            return sign * int(value[2:], 16)
        return sign * int(value)


_Loader.add_implicit_resolver(_FLOAT, _FLOAT_RE, list("-+0123456789."))
_Loader.add_implicit_resolver(_INT, _INT_RE, list("-+0123456789"))
_Loader.add_constructor(_INT, _Loader.construct_yaml_int)


class _Refused(Exception):
    def __init__(self, message: str, mark) -> None:
        super().__init__(message)
        self.message = message
        self.mark = mark


@dataclass(frozen=True)
class YamlSource:
    """A YAML file as read: its values, the position of each key path, its raw bytes' hash."""

    path: Path
    data: Any
    raw: bytes = field(repr=False)
    positions: dict[KeyPath, Position] = field(repr=False)

    @property
    def label(self) -> str:
        return str(self.path)

    def position_of(self, loc: Sequence[Any]) -> Position | None:
        """(line, column) of the longest prefix of ``loc`` that is in the file, or None."""
        parts = tuple(loc)
        for end in range(len(parts), -1, -1):
            pos = self.positions.get(parts[:end])
            if pos is not None:
                return pos
        return None


def _position(raw: bytes, offset: int) -> Position:
    """(line, column) of byte ``offset`` in ``raw``; the column counts characters."""
    before = raw[:offset]
    line_start = before.rfind(b"\n") + 1
    return before.count(b"\n") + 1, len(before[line_start:].decode("utf-8", errors="replace")) + 1


def _error(label: str, message: str, pos: Position | None) -> BrakelabInputError:
    line, column = pos if pos else (None, None)
    return BrakelabInputError(message, file=label, line=line, column=column)


def _mark_pos(mark) -> Position | None:
    return (mark.line + 1, mark.column + 1) if mark is not None else None


def _decode(raw: bytes, label: str) -> str:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _error(label, f"not UTF-8 text ({exc.reason}: byte 0x{raw[exc.start]:02x}); save the file as UTF-8",
                     _position(raw, exc.start)) from None
    text = text.removeprefix("\ufeff")
    bad = _CONTROL_RE.search(text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        column = bad.start() - (text.rfind("\n", 0, bad.start()) + 1) + 1
        name = "a NUL byte" if bad.group() == "\x00" else f"control character U+{ord(bad.group()):04X}"
        raise _error(label, f"{name} in the file; a YAML file is plain text", (line, column))
    return text


_KIND = {"tag:yaml.org,2002:null": "null", _INT: "a number", _FLOAT: "a number", "tag:yaml.org,2002:bool": "a boolean"}


def _dotted(prefix: KeyPath) -> str | None:
    return ".".join(str(p) for p in prefix) or None


def _number_problem(node: yaml.Node) -> str | None:
    """Why a scalar tagged as a number is not one brakelab takes (not finite, too long), or None."""
    if node.tag == _FLOAT:
        try:
            value = float(node.value.replace("_", "").lower().replace(".nan", "nan").replace(".inf", "inf"))
        except ValueError:
            return f"not a number: {node.value!r}"
        if not math.isfinite(value):
            return f"not a finite number: {node.value} (every number must be finite)"
    elif node.tag == _INT:
        if len(node.value.lstrip("+-")) > MAX_INT_DIGITS:
            return f"number too large: {node.value[:24]}..."
        if not _INT_RE.match(node.value):
            return f"not an integer: {node.value!r}"
    return None


def _check_tree(root: yaml.Node, label: str) -> dict[KeyPath, Position]:
    """Size with aliases expanded, cycles, keys, finite numbers; the positions of key paths."""
    sizes: dict[int, int] = {}
    active: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in active:
            raise _Refused("an alias refers to the node that contains it (a loop)", node.start_mark)
        active.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            for item in node.value:
                total += size(item)
                if total > MAX_EXPANDED_NODES:
                    break
        elif isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                total += size(k) + size(v)
                if total > MAX_EXPANDED_NODES:
                    break
        active.discard(key)
        if total > MAX_EXPANDED_NODES:
            raise _Refused(
                f"too large: more than {MAX_EXPANDED_NODES:,} values once aliases are expanded "
                "(an alias bomb?)", node.start_mark,
            )
        sizes[key] = total
        return total

    size(root)

    positions: dict[KeyPath, Position] = {(): _mark_pos(root.start_mark)}
    seen_nodes: set[int] = set()

    def walk(node: yaml.Node, prefix: KeyPath) -> None:
        # an aliased node is walked once: its keys were checked where it was defined
        if id(node) in seen_nodes:
            return
        seen_nodes.add(id(node))
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for key_node, value_node in node.value:
                if key_node.tag == _MERGE:  # its values are checked; their keys are the merged mapping's
                    walk(value_node, prefix)
                    continue
                pos = _mark_pos(key_node.start_mark)
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag != _STR:
                    kind = "a list or mapping" if not isinstance(key_node, yaml.ScalarNode) else _KIND.get(
                        key_node.tag, key_node.tag)
                    shown = f" '{key_node.value}'" if isinstance(key_node, yaml.ScalarNode) and key_node.value else ""
                    raise _Refused(f"a key must be text, found {kind}{shown} (quote it, or give it a name)",
                                   key_node.start_mark)
                name = key_node.value
                if name in seen:
                    raise BrakelabInputError(
                        f"key '{name}' given twice (first on line {seen[name]})", file=label,
                        field=_dotted(prefix + (name,)), line=pos[0], column=pos[1],
                    )
                seen[name] = pos[0]
                positions.setdefault(prefix + (name,), pos)
                walk(value_node, prefix + (name,))
        elif isinstance(node, yaml.SequenceNode):
            for index, item in enumerate(node.value):
                positions.setdefault(prefix + (index,), _mark_pos(item.start_mark))
                walk(item, prefix + (index,))
        else:
            problem = _number_problem(node)
            if problem:
                pos = _mark_pos(node.start_mark)
                raise BrakelabInputError(problem, file=label, field=_dotted(prefix), line=pos[0], column=pos[1])

    walk(root, ())
    return positions


def read_yaml_file(path: str | Path, what: str = "YAML file") -> YamlSource:
    """Read and parse ``path`` with the guards above; ``what`` names the file kind in messages."""
    path = Path(path)
    label = str(path)
    if not path.is_file():
        raise BrakelabInputError(f"no such {what}", file=label, expected="a YAML file")
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise BrakelabInputError(f"cannot read the {what}: {exc.strerror}", file=label) from None
    if len(raw) > MAX_FILE_BYTES:
        raise _error(label, f"the {what} is larger than {MAX_FILE_BYTES // (1024 * 1024)} MB (reading stopped here)",
                     _position(raw, MAX_FILE_BYTES))
    return parse_yaml_text(raw, label)


def parse_yaml_text(raw: bytes, label: str) -> YamlSource:
    """Parse the bytes of a YAML document (see :func:`read_yaml_file`)."""
    text = _decode(raw, label)
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return YamlSource(path=Path(label), data=None, raw=raw, positions={})
        positions = _check_tree(node, label)
        data = loader.construct_document(node)
    except _Refused as exc:
        raise _error(label, exc.message, _mark_pos(exc.mark)) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        context = getattr(exc, "context", None)
        message = f"not valid YAML: {problem}" + (f" ({context})" if context and mark is not None else "")
        raise _error(label, message, _mark_pos(mark)) from None
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. `!!float abc`
        raise _error(label, f"a value cannot be read: {exc}", None) from None
    except RecursionError:  # pragma: no cover - the depth limit comes first
        raise _error(label, f"nested too deeply (more than {MAX_DEPTH} levels)", None) from None
    finally:
        loader.dispose()
    return YamlSource(path=Path(label), data=data, raw=raw, positions=positions)


def finite_problem(value: Any, prefix: str = "") -> tuple[str, Any] | None:
    """(dotted key, value) of the first non-finite float in a nested dict/list, else None."""
    if isinstance(value, float):
        return None if math.isfinite(value) else (prefix, value)
    if isinstance(value, dict):
        for k, v in value.items():
            found = finite_problem(v, f"{prefix}.{k}" if prefix else str(k))
            if found:
                return found
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            found = finite_problem(v, f"{prefix}[{i}]")
            if found:
                return found
    return None
