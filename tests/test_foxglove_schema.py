"""brakelab logs open in Foxglove and Lichtblick: their JSON-Schema rules, applied to every schema.

Foxglove Studio and Lichtblick turn a channel's ``jsonschema`` into message definitions with
``parseJsonSchema`` (``packages/mcap-support/src/parseJsonSchema.ts``, public, MPL-2.0); a
schema it throws on leaves the channel unplottable. :func:`parse_json_schema` restates its
rules (not its code): the schema is an object (``"type": "object"``); each property is either a
``oneOf`` of numeric ``const`` values (an enum) or has ``type`` one of ``boolean``, ``string``
(``contentEncoding`` absent or ``base64``), ``number``, ``integer``, ``object`` (walked the same
way) or ``array`` whose ``items`` have type ``boolean``, ``string`` (no ``contentEncoding``),
``number``, ``integer`` or ``object``; anything else, ``"null"`` and type lists such as
``["number", "null"]`` included, throws "Unsupported type". Numbers become ``float64``;
integers ``int32`` (``uint32`` with a non-negative ``minimum`` / ``exclusiveMinimum``, as
Lichtblick; Foxglove Studio always ``uint32``).

The messages are then checked against the definitions as a plot would read them: every value
of a ``float64`` field is a JSON number, never null (a missing number is absent, as
``docs/log-format.md`` says), and so on.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader
from test_sensors import analytic_stop

from brakelab.api import write_run_log
from brakelab.io.log_schema import ALL_TOPICS, json_schema
from brakelab.simulation.scenario import Scenario

REPO = Path(__file__).resolve().parents[1]


class UnsupportedSchema(ValueError):
    pass


def _integer_type(schema: dict) -> str:
    non_negative = any(isinstance(schema.get(k), (int, float)) and schema[k] >= 0
                       for k in ("minimum", "exclusiveMinimum"))
    return "uint32" if non_negative else "int32"


def parse_json_schema(schema: dict, type_name: str) -> dict[str, list[dict]]:
    """Message definitions {type name: [field]} by the rules of mcap-support's parseJsonSchema."""
    datatypes: dict[str, list[dict]] = {}

    def add(schema: dict, name: str, key_path: list[str]) -> None:
        if schema.get("type") != "object":
            raise UnsupportedSchema(f'Expected "type": "object" for schema {name}, got {json.dumps(schema.get("type"))}')
        fields: list[dict] = []
        for field, sub in (schema.get("properties") or {}).items():
            where = ".".join([*key_path, field])
            if isinstance(sub.get("oneOf"), list):
                if not all(isinstance(alt.get("const"), (int, float)) for alt in sub["oneOf"]):
                    raise UnsupportedSchema(f"Unsupported type for {where}: oneOf alternatives must have number values")
                fields += [{"name": alt.get("title"), "type": "uint32", "constant": alt["const"]} for alt in sub["oneOf"]]
                fields.append({"name": field, "type": "uint32"})
                continue
            kind = sub.get("type")
            if kind == "boolean":
                fields.append({"name": field, "type": "bool"})
            elif kind == "string":
                encoding = sub.get("contentEncoding")
                if encoding is None:
                    fields.append({"name": field, "type": "string"})
                elif encoding == "base64":
                    fields.append({"name": field, "type": "uint8", "array": True})
                else:
                    raise UnsupportedSchema(f"Unsupported contentEncoding {json.dumps(encoding)} in {where}")
            elif kind == "number":
                fields.append({"name": field, "type": "float64"})
            elif kind == "integer":
                fields.append({"name": field, "type": _integer_type(sub)})
            elif kind == "object":
                add(sub, f"{name}.{field}", [*key_path, field])
                fields.append({"name": field, "type": f"{name}.{field}", "complex": True})
            elif kind == "array":
                items = sub.get("items")
                item_kind = items.get("type") if isinstance(items, dict) else None
                if item_kind == "boolean":
                    fields.append({"name": field, "type": "bool", "array": True})
                elif item_kind == "string":
                    if items.get("contentEncoding") is not None:
                        raise UnsupportedSchema(f"Unsupported contentEncoding for array item {where}")
                    fields.append({"name": field, "type": "string", "array": True})
                elif item_kind == "number":
                    fields.append({"name": field, "type": "float64", "array": True})
                elif item_kind == "integer":
                    fields.append({"name": field, "type": _integer_type(items), "array": True})
                elif item_kind == "object":
                    add(items, f"{name}.{field}", [*key_path, field])
                    fields.append({"name": field, "type": f"{name}.{field}", "complex": True, "array": True})
                else:
                    raise UnsupportedSchema(f"Unsupported type {json.dumps(item_kind)} for array item {where}")
            else:  # "null", a list of types, or none
                raise UnsupportedSchema(f"Unsupported type {json.dumps(kind)} for {where}")
        datatypes[name] = fields

    add(schema, type_name, [])
    return datatypes


_PRIMITIVE = {
    "float64": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "int32": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "uint32": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0,
    "uint8": lambda v: isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 256,
    "bool": lambda v: isinstance(v, bool),
    "string": lambda v: isinstance(v, str),
}


def check_message(message: dict, datatypes: dict[str, list[dict]], name: str) -> None:
    """Every value of ``message`` has the type of its definition (an absent field is fine)."""
    assert isinstance(message, dict)
    fields = {f["name"]: f for f in datatypes[name] if "constant" not in f}
    for key, value in message.items():
        assert key in fields, f"{name}: field {key} not in the schema"
        field = fields[key]
        values = value if field.get("array") else [value]
        assert isinstance(values, list), f"{name}.{key}: {value!r} is not an array"
        for item in values:
            if field.get("complex"):
                check_message(item, datatypes, field["type"])
            else:
                assert _PRIMITIVE[field["type"]](item), f"{name}.{key}: {item!r} is not a {field['type']}"


def channels_of(path: Path):
    """(topic, schema name, schema, messages) of every channel of a log, with the plain mcap reader."""
    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        messages: dict[int, list[dict]] = {}
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            messages.setdefault(channel.id, []).append(json.loads(message.data))
    for cid, channel in summary.channels.items():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema"
        yield channel.topic, schema.name, json.loads(schema.data), messages.get(cid, [])


# ---------------------------------------------------------------------------- the rules themselves


def test_the_rules_refuse_what_foxglove_refuses():
    bad = [
        ({"type": "string"}, 'Expected "type": "object"'),
        ({"type": "object", "properties": {"x": {"type": "null"}}}, 'Unsupported type "null" for x'),
        ({"type": "object", "properties": {"x": {"type": ["number", "null"]}}}, "Unsupported type"),
        ({"type": "object", "properties": {"x": {"type": "array", "items": {"type": ["number", "null"]}}}},
         "for array item x"),
        ({"type": "object", "properties": {"x": {"type": "string", "contentEncoding": "X"}}}, "contentEncoding"),
        ({"type": "object", "properties": {"x": {"oneOf": [{"const": "a"}]}}}, "oneOf alternatives"),
        ({"type": "object", "properties": {"x": {"description": "no type"}}}, "Unsupported type null for x"),
    ]
    for schema, message in bad:
        with pytest.raises(UnsupportedSchema, match=message.replace("[", r"\[")):
            parse_json_schema(schema, "X")


def test_the_rules_accept_what_foxglove_accepts():
    schema = {"type": "object", "properties": {
        "str": {"type": "string"}, "bin": {"type": "string", "contentEncoding": "base64"}, "num": {"type": "number"},
        "int": {"type": "integer"}, "uint": {"type": "integer", "minimum": 0}, "bool": {"type": "boolean"},
        "nums": {"type": "array", "items": {"type": "number"}},
        "bar": {"type": "object", "properties": {"s": {"type": "string"}}},
        "level": {"oneOf": [{"title": "A", "const": 1}, {"title": "B", "const": 2}]},
    }}
    types = parse_json_schema(schema, "Foo")
    assert [(f["name"], f["type"]) for f in types["Foo"]] == [
        ("str", "string"), ("bin", "uint8"), ("num", "float64"), ("int", "int32"), ("uint", "uint32"),
        ("bool", "bool"), ("nums", "float64"), ("bar", "Foo.bar"), ("A", "uint32"), ("B", "uint32"),
        ("level", "uint32"),
    ]
    assert types["Foo.bar"] == [{"name": "s", "type": "string"}]
    assert parse_json_schema({"type": "object"}, "Any") == {"Any": []}


def test_a_null_in_a_number_field_is_caught():
    types = parse_json_schema(json_schema(ALL_TOPICS[0]), "X")
    with pytest.raises(AssertionError, match="is not a float64"):
        check_message({"t_s": 0, "fl_radps": None}, types, "X")


# ---------------------------------------------------------------------------- brakelab's logs


def test_every_topic_schema_parses():
    for topic in ALL_TOPICS:
        types = parse_json_schema(json_schema(topic), topic.name)
        assert [f["name"] for f in types[topic.name]] == ["t_s", *(f.name for f in topic.fields)]


def _logs(tmp_path_factory) -> list[Path]:
    folder = tmp_path_factory.mktemp("fox")
    nan_run = analytic_stop(scenario=Scenario(gnss=True, strategy="series"), duration_s=1.5, seed=2)
    nan_run.channels["v_mps"] = nan_run.channels["v_mps"].copy()
    nan_run.channels["v_mps"][::7] = float("nan")  # left out of those messages
    written = [write_run_log(nan_run, folder / "nan.mcap")]
    return written + sorted((REPO / "sample_logs").glob("*.mcap"))


def test_every_schema_and_message_of_the_logs_follows_the_rules(tmp_path_factory):
    logs = _logs(tmp_path_factory)
    assert len(logs) >= 5
    seen = set()
    for path in logs:
        for topic, name, schema, messages in channels_of(path):
            types = parse_json_schema(schema, name)
            assert messages, (path.name, topic)
            for message in messages:
                check_message(message, types, name)
            seen.add(topic)
    assert seen == {t.name for t in ALL_TOPICS}
