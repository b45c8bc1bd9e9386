"""The schema registry and the type vocabulary shared by parquet and MCAP."""

import json

import pyarrow as pa
import pytest

from datlan.io.schemas import (
    MESSAGE_SCHEMAS,
    TABLE_SCHEMAS,
    Column,
    MessageSchema,
    TableSchema,
    arrow_type,
    message_schema,
    register_table,
    table_schema,
)

PIPELINE_TABLES = {
    "exploration_transitions", "learning_curves", "evaluation_episodes", "samples",
    "skill_ids", "dann_predictions", "kept_samples", "metrics",
}


def test_pipeline_tables_and_messages_are_registered():
    assert PIPELINE_TABLES <= set(TABLE_SCHEMAS)
    assert {"exploration_step", "evaluation_step", "dann_epoch"} <= set(MESSAGE_SCHEMAS)


def test_contract_columns_of_developing_md():
    # docs/developing.md fixes these two tables' columns for every part of the project
    assert table_schema("exploration_transitions").names == (
        "seed", "episode", "t", "state", "action", "reward", "next_state", "done")
    assert table_schema("learning_curves").names == (
        "scenario", "env", "agent", "seed", "episode", "return", "steps", "interactions")


@pytest.mark.parametrize("type_string, expected", [
    ("int64", pa.int64()),
    ("float64", pa.float64()),
    ("string", pa.string()),
    ("bool", pa.bool_()),
    ("list<float64>", pa.list_(pa.float64())),
    ("list<list<int64>>", pa.list_(pa.list_(pa.int64()))),
    ("float64?", pa.float64()),
])
def test_arrow_types(type_string, expected):
    assert arrow_type(type_string) == expected


def test_json_schema_of_a_column():
    assert Column("x", "list<float64>", "d").json_schema == {
        "type": "array", "items": {"type": "number"}, "description": "d"}
    # no null union (Foxglove does not read one): a nullable field is optional in its message
    assert Column("v", "float64?", "d").json_schema == {"type": "number", "description": "d"}


@pytest.mark.parametrize("bad", ["int", "list<float>", "list<>", "float64??", "Float64"])
def test_typo_in_a_type_fails_at_definition(bad):
    with pytest.raises(ValueError, match="unknown column type"):
        Column("c", bad, "doc")


def test_duplicate_columns_and_bad_version_refused():
    with pytest.raises(ValueError, match="duplicate columns"):
        TableSchema("t", 1, "doc", (Column("a", "int64", "a"), Column("a", "bool", "a")))
    with pytest.raises(ValueError, match="version must be"):
        TableSchema("t", 0, "doc", ())


def test_unknown_name_lists_the_registered_ones():
    with pytest.raises(KeyError, match="registered: .*learning_curves"):
        table_schema("learning_curve")
    with pytest.raises(KeyError, match="unknown message schema"):
        message_schema("nope")


def test_registering_is_idempotent_and_conflicts_are_refused():
    schema = TableSchema("_test_registry", 1, "doc", (Column("a", "int64", "a"),))
    assert register_table(schema) is schema
    assert register_table(TableSchema("_test_registry", 1, "doc", (Column("a", "int64", "a"),))) is not None
    with pytest.raises(ValueError, match="already registered"):
        register_table(TableSchema("_test_registry", 2, "doc", (Column("a", "bool", "a"),)))
    assert table_schema("_test_registry").version == 1


def test_message_json_schema_is_canonical_and_complete():
    schema = message_schema("exploration_step")
    decoded = json.loads(schema.json_schema_bytes())
    assert decoded["title"] == "datlan.exploration_step"
    assert decoded["required"] == list(schema.names)
    assert decoded["additionalProperties"] is False
    assert decoded["properties"]["state"] == {"type": "array", "items": {"type": "number"},
                                              "description": "(d,) full state before the action"}
    dann = json.loads(message_schema("dann_epoch").json_schema_bytes())
    assert "validation_accuracy" in dann["properties"] and "validation_accuracy" not in dann["required"]
    assert schema.json_schema_bytes() == MessageSchema(
        schema.name, schema.version, schema.doc, schema.columns).json_schema_bytes()


def test_every_column_is_documented():
    for schema in list(TABLE_SCHEMAS.values()) + list(MESSAGE_SCHEMAS.values()):
        assert schema.doc, schema.name
        for column in schema.columns:
            assert column.doc, (schema.name, column.name)
