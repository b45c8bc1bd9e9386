"""Every registered MCAP message schema uses only what Foxglove's JSON-schema parser reads.

The rules restate that parser (``parseJsonSchema`` of Foxglove's MCAP support): the root and
every nested object is ``"type": "object"`` with ``properties``; a property is a boolean,
string, number, integer, a nested object, or an array whose ``items`` are one of those scalars
or an object. It throws on a type list (``["number", "null"]``, a nullable union), on
``"null"``, on an array of arrays, on a property without a type, and reads no ``anyOf`` /
``allOf`` / ``$ref``; ``oneOf`` only as numeric constants and ``contentEncoding`` only as
base64 strings, neither of which the registry uses, so both are refused here too.
"""

import json

import pytest
from mcap.reader import make_reader

from datlan.io.mcap import McapWriter
from datlan.io.schemas import MESSAGE_SCHEMAS, Column, MessageSchema

SCALARS = {"boolean", "string", "number", "integer"}
UNREAD = ("anyOf", "allOf", "oneOf", "$ref", "not", "if", "contentEncoding")


def foxglove_problems(schema: dict, where: str = "") -> list[str]:
    """What Foxglove's JSON-schema parser refuses or misreads in ``schema``; empty when fine."""
    at = where or "root"
    if schema.get("type") != "object":
        return [f"{at}: an object schema needs \"type\": \"object\", got {schema.get('type')!r}"]
    properties = schema.get("properties")
    if not isinstance(properties, dict):
        return [f"{at}: an object schema needs \"properties\""]
    problems = [f"{at}: required field {name!r} is not a property"
                for name in schema.get("required", []) if name not in properties]
    for name, field in properties.items():
        path = f"{where}.{name}" if where else name
        problems += [f"{path}: {key} is not read" for key in UNREAD if key in field]
        kind = field.get("type")
        if isinstance(kind, list):
            problems.append(f"{path}: union type {kind} (nullable unions are not read)")
        elif kind == "object":
            problems += foxglove_problems(field, path)
        elif kind == "array":
            items = field.get("items")
            item_kind = items.get("type") if isinstance(items, dict) else None
            if item_kind == "array":
                problems.append(f"{path}: array of arrays")
            elif item_kind == "object":
                problems += foxglove_problems(items, f"{path}[]")
            elif not isinstance(item_kind, str) or item_kind not in SCALARS:
                problems.append(f"{path}: array items of type {item_kind!r}")
            else:
                problems += [f"{path}[]: {key} is not read" for key in UNREAD if key in items]
        elif not isinstance(kind, str) or kind not in SCALARS:
            problems.append(f"{path}: type {kind!r}")
    return problems


def _stored_schemas(tmp_path) -> dict[str, dict]:
    """The JSON schemas as the writer stores them in a file, one message of each kind."""
    values = {"int64": 1, "float64": 0.5, "string": "gsl", "bool": True, "list<float64>": [0.0, 1.0], "list<int64>": [2]}
    path = tmp_path / "all.mcap"
    with McapWriter(path) as log:
        for name, spec in sorted(MESSAGE_SCHEMAS.items()):
            log.write(f"/{name}", name, {c.name: values[c.type.removesuffix("?")] for c in spec.columns})
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return {s.name.removeprefix("datlan."): json.loads(s.data) for s in summary.schemas.values()}


def test_every_registered_schema_is_read_by_foxglove(tmp_path):
    stored = _stored_schemas(tmp_path)
    assert set(stored) == set(MESSAGE_SCHEMAS) >= {"exploration_step", "evaluation_step", "dann_epoch"}
    for name, schema in sorted(stored.items()):
        assert foxglove_problems(schema) == [], name
        assert schema == MESSAGE_SCHEMAS[name].json_schema


@pytest.mark.parametrize("name", sorted(MESSAGE_SCHEMAS))
def test_nullable_fields_are_optional_not_unions(name):
    spec = MESSAGE_SCHEMAS[name]
    schema = spec.json_schema
    for column in spec.columns:
        assert isinstance(schema["properties"][column.name]["type"], str), column.name
        assert (column.name in schema["required"]) is not column.nullable, column.name


@pytest.mark.parametrize("field, problem", [
    ({"type": ["number", "null"]}, "x: union type ['number', 'null']"),
    ({"type": "null"}, "x: type 'null'"),
    ({"description": "no type"}, "x: type None"),
    ({"type": "array", "items": {"type": "array", "items": {"type": "number"}}}, "x: array of arrays"),
    ({"type": "array", "items": {"type": ["number", "null"]}}, "x: array items of type ['number', 'null']"),
    ({"type": "array"}, "x: array items of type None"),
    ({"anyOf": [{"type": "number"}, {"type": "null"}]}, "x: anyOf is not read"),
    ({"type": "string", "contentEncoding": "base64"}, "x: contentEncoding is not read"),
    ({"type": "object", "properties": {"y": {"type": ["integer", "null"]}}}, "x.y: union type"),
    ({"type": "array", "items": {"type": "object", "properties": {"y": {"type": "null"}}}}, "x[].y: type 'null'"),
    ({"type": "object"}, "x: an object schema needs \"properties\""),
])
def test_the_rules_catch_what_foxglove_refuses(field, problem):
    problems = foxglove_problems({"type": "object", "properties": {"x": field}})
    assert any(p.startswith(problem) for p in problems), problems


def test_the_rules_accept_what_foxglove_reads():
    good = {"type": "object", "required": ["a"], "properties": {
        "a": {"type": "integer"}, "b": {"type": "number"}, "c": {"type": "string"}, "d": {"type": "boolean"},
        "e": {"type": "array", "items": {"type": "number"}},
        "f": {"type": "object", "properties": {"g": {"type": "array", "items": {"type": "object", "properties": {
            "h": {"type": "boolean"}}}}}},
    }}
    assert foxglove_problems(good) == []
    assert foxglove_problems({"type": "array", "items": {"type": "number"}}) != []  # the root is an object
    assert foxglove_problems({"type": "object", "properties": {}, "required": ["z"]}) == ["root: required field 'z' is not a property"]


def test_an_array_of_arrays_cannot_be_registered():
    with pytest.raises(ValueError, match="field 'states': type 'list<list<float64>>' is an array of arrays.*one message per step"):
        MessageSchema("episode", 1, "one episode", (Column("states", "list<list<float64>>", "(T+1, d) states"),))
    # in a table (parquet) an array of arrays stays allowed: Foxglove never reads those
    from datlan.io.schemas import TableSchema
    assert TableSchema("t", 1, "rows", (Column("m", "list<list<float64>>", "matrix"),)).names == ("m",)
