"""Turn pydantic validation errors into BrakelabInputError that names file, field and expectation."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ValidationError

from brakelab.errors import BrakelabInputError, did_you_mean


def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """Walk the model along ``loc`` and return the sub-model that owns the last key."""
    current: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", None)
        if not fields or part not in fields:
            return None
        ann = fields[part].annotation
        # unwrap list[X] / Optional[X]
        args = getattr(ann, "__args__", None)
        if args:
            ann = next((a for a in args if isinstance(a, type) and issubclass(a, BaseModel)), ann)
        current = ann
    return current if isinstance(current, type) and issubclass(current, BaseModel) else None


def raise_for_validation(
    err: ValidationError, model: type[BaseModel], *, file: str | None, line_of=None
) -> None:
    """Raise a BrakelabInputError for the most telling error of ``err``.

    An unknown key comes first: a misspelt key is also reported by pydantic as its correct
    name missing, and the unknown key is the one that can say "did you mean". Then wrong values,
    then missing keys. ``line_of`` is an optional callable mapping a location tuple to a line
    number or to a (line, column) pair.
    """
    rank = {"extra_forbidden": 0, "missing": 2}
    first = min(err.errors(), key=lambda e: rank.get(e.get("type", ""), 1))
    loc = tuple(first.get("loc", ()))
    field = ".".join(str(p) for p in loc) or "(top level)"
    kind = first.get("type", "")
    where = line_of(loc) if line_of else None
    line, column = where if isinstance(where, tuple) else (where, None)
    if kind == "extra_forbidden":
        owner = _model_at(model, loc)
        choices = list(owner.model_fields) if owner else []
        suggestion = did_you_mean(str(loc[-1]), choices)
        if not suggestion and choices:
            suggestion = "valid keys: " + ", ".join(choices)
        raise BrakelabInputError("unknown key", file=file, field=field, suggestion=suggestion, line=line,
                                 column=column) from None
    if kind == "missing":
        raise BrakelabInputError("required key is missing", file=file, field=field, line=line, column=column) from None
    msg = first.get("msg", "invalid value")
    ctx = first.get("ctx") or {}
    expected = None
    for key, text in (("gt", "> {}"), ("ge", ">= {}"), ("lt", "< {}"), ("le", "<= {}")):
        if key in ctx:
            expected = text.format(ctx[key])
    found = first.get("input")
    if isinstance(found, (dict, list)):
        found = None
    if kind.startswith("value_error"):
        msg = msg.removeprefix("Value error, ")
    if expected is None and found is not None and kind.endswith("_type"):  # "a valid string (found 123)"
        msg += f" (found {found!r})"
    raise BrakelabInputError(msg, file=file, field=field, expected=expected, found=found, line=line,
                             column=column) from None
