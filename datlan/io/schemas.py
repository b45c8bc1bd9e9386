"""Schemas of the artifacts: parquet tables and MCAP messages, registered by name.

One small type vocabulary serves both formats, so a column reads the same in a table and in
a log message:

==================  ======================  ==============================================
type string         arrow type              JSON schema
==================  ======================  ==============================================
``int64``           ``int64``               ``{"type": "integer"}``
``float64``         ``double``              ``{"type": "number"}``
``string``          ``string``              ``{"type": "string"}``
``bool``            ``bool``                ``{"type": "boolean"}``
``list<T>``         ``list<T>``             ``{"type": "array", "items": T}``
``T?``              nullable ``T``          ``T``, the field optional (absent when null)
==================  ======================  ==============================================

Message schemas keep to what Foxglove's JSON-schema parser reads (docs/artifacts.md, "MCAP
conventions"): an object of typed properties, each a scalar or an array of scalars. So a
message field is never a nullable union (``T?`` leaves the field out of ``required`` and the
writer omits it when null) and never an array of arrays (``list<list<T>>`` is refused when a
:class:`MessageSchema` is defined: log one message per step instead).

Adding an artifact kind is one call::

    register_table(TableSchema("rollouts", 1, "what one row is", (
        Column("seed", "int64", "root seed of the run"),
        Column("state", "list<float64>", "(d,) full environment state"),
    )))

Adding a column to a kind already in use means bumping its ``version``: files written under
the old version are then refused on read with a message saying to remake them.

Shapes: ``d`` state dims, ``A`` actions of the domain, ``T`` steps of an episode, ``K`` skill
ids of the source, ``H`` width of the DANN feature space.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import pyarrow as pa

__all__ = [
    "Column",
    "TableSchema",
    "MessageSchema",
    "register_table",
    "register_message",
    "table_schema",
    "message_schema",
    "TABLE_SCHEMAS",
    "MESSAGE_SCHEMAS",
    "arrow_type",
    "DESCRIPTION_KEY",
]

#: The Arrow field-metadata key of a column's one-line description (:attr:`TableSchema.arrow`).
DESCRIPTION_KEY = b"description"

_SCALARS = {
    "int64": (pa.int64(), "integer"),
    "float64": (pa.float64(), "number"),
    "string": (pa.string(), "string"),
    "bool": (pa.bool_(), "boolean"),
}
_LIST = re.compile(r"^list<(.+)>$")


def _parse(type_string: str) -> tuple[pa.DataType, dict[str, Any]]:
    if type_string in _SCALARS:
        arrow, json_type = _SCALARS[type_string]
        return arrow, {"type": json_type}
    match = _LIST.match(type_string)
    if match:
        arrow, json_schema = _parse(match.group(1))
        return pa.list_(arrow), {"type": "array", "items": json_schema}
    raise ValueError(
        f"unknown column type {type_string!r}; use one of {sorted(_SCALARS)}, list<T>, "
        "with a trailing '?' for nullable"
    )


def arrow_type(type_string: str) -> pa.DataType:
    """The arrow type of a type string (without the nullable mark).

    >>> arrow_type("list<float64>")
    ListType(list<item: double>)
    """
    return _parse(type_string.removesuffix("?"))[0]


@dataclass(frozen=True)
class Column:
    """One column of a table, or one field of a log message.

    Parameters
    ----------
    name : str
        Column name.
    type : str
        A type string of the vocabulary above, e.g. ``"list<float64>"`` or ``"int64?"``.
    doc : str
        What the values mean, with units or shapes (printed by ``datlan.inspect``).
    """

    name: str
    type: str
    doc: str

    def __post_init__(self) -> None:
        arrow_type(self.type)  # fail at definition time on a typo

    @property
    def nullable(self) -> bool:
        """Whether the column may hold nulls (type string ends with ``?``)."""
        return self.type.endswith("?")

    @property
    def arrow(self) -> pa.DataType:
        """The arrow type of the column."""
        return arrow_type(self.type)

    @property
    def json_schema(self) -> dict[str, Any]:
        """The JSON schema of the field's values, with its doc as ``description``.

        A nullable column has its base type here (no ``null`` union): in a message, null is
        spelled by leaving the field out (:attr:`MessageSchema.json_schema` does not require it).
        """
        schema = dict(_parse(self.type.removesuffix("?"))[1])
        schema["description"] = self.doc
        return schema


@dataclass(frozen=True)
class _RecordSchema:
    name: str
    version: int
    doc: str
    columns: tuple[Column, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.version, int) or self.version < 1:
            raise ValueError(f"schema {self.name!r}: version must be an integer >= 1, got {self.version!r}")
        names = [c.name for c in self.columns]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"schema {self.name!r}: duplicate columns {duplicates}")

    @property
    def names(self) -> tuple[str, ...]:
        """Column names in schema order."""
        return tuple(c.name for c in self.columns)

    def column(self, name: str) -> Column:
        """The column called ``name``."""
        for c in self.columns:
            if c.name == name:
                return c
        raise KeyError(f"schema {self.name!r} has no column {name!r}; columns: {list(self.names)}")


@dataclass(frozen=True)
class TableSchema(_RecordSchema):
    """The columns of one kind of parquet table.

    Parameters
    ----------
    name : str
        Registry name, stored in each file's metadata as ``datlan.schema``.
    version : int
        Stored as ``datlan.schema_version``; bump it when the columns change.
    doc : str
        What one row is.
    columns : tuple of Column
        In file order.
    """

    @property
    def arrow(self) -> pa.Schema:
        """The arrow schema: each field carries its column's doc as field metadata
        ``description`` (:data:`DESCRIPTION_KEY`), so that a parquet file describes its columns
        in any Arrow reader (``pq.read_schema(path).field("seed").metadata``); no schema-level
        metadata (the writer adds it)."""
        return pa.schema([pa.field(c.name, c.arrow, nullable=c.nullable, metadata={DESCRIPTION_KEY: c.doc.encode()})
                          for c in self.columns])


@dataclass(frozen=True)
class MessageSchema(_RecordSchema):
    """The fields of one kind of MCAP message (JSON encoded).

    Parameters
    ----------
    name : str
        Registry name; the MCAP schema record is called ``datlan.<name>``.
    version : int
        Stored in the JSON schema as ``version``.
    doc : str
        What one message is.
    columns : tuple of Column
        The message's fields: scalars or lists of scalars (no ``list<list<T>>``); all required
        but the nullable ones (``T?``), which are absent from a message when null.
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        for c in self.columns:
            outer = _LIST.match(c.type.removesuffix("?"))
            if outer and _LIST.match(outer.group(1)):
                raise ValueError(
                    f"message schema {self.name!r} field {c.name!r}: type {c.type!r} is an array of arrays, "
                    "which Foxglove's JSON-schema parser cannot read; log one message per step "
                    "(a list<float64> state each) or one flat list per dimension"
                )

    @property
    def required(self) -> tuple[str, ...]:
        """The fields every message holds (the non-nullable ones)."""
        return tuple(c.name for c in self.columns if not c.nullable)

    @property
    def mcap_name(self) -> str:
        """The name of the MCAP schema record."""
        return f"datlan.{self.name}"

    @property
    def json_schema(self) -> dict[str, Any]:
        """The JSON schema (draft 2020-12) of one message."""
        return {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": self.mcap_name,
            "description": self.doc,
            "version": self.version,
            "type": "object",
            "properties": {c.name: c.json_schema for c in self.columns},
            "required": list(self.required),
            "additionalProperties": False,
        }

    def json_schema_bytes(self) -> bytes:
        """The JSON schema as canonical bytes (sorted keys), as written into MCAP files."""
        return json.dumps(self.json_schema, sort_keys=True, separators=(",", ":")).encode()


_TABLES: dict[str, TableSchema] = {}
_MESSAGES: dict[str, MessageSchema] = {}
#: Read-only views of the registries, name -> schema.
TABLE_SCHEMAS = MappingProxyType(_TABLES)
MESSAGE_SCHEMAS = MappingProxyType(_MESSAGES)


def _register(registry: dict, schema, replace: bool):
    old = registry.get(schema.name)
    if old is not None and old != schema and not replace:
        raise ValueError(f"schema {schema.name!r} is already registered with other columns; pass replace=True")
    registry[schema.name] = schema
    return schema


def register_table(schema: TableSchema, *, replace: bool = False) -> TableSchema:
    """Add a table schema to the registry and return it (re-registering the same one is a no-op)."""
    return _register(_TABLES, schema, replace)


def register_message(schema: MessageSchema, *, replace: bool = False) -> MessageSchema:
    """Add a message schema to the registry and return it."""
    return _register(_MESSAGES, schema, replace)


def _lookup(registry: dict, name: str | _RecordSchema, what: str):
    if isinstance(name, _RecordSchema):
        return name
    try:
        return registry[name]
    except KeyError:
        raise KeyError(f"unknown {what} schema {name!r}; registered: {sorted(registry)} (datlan/io/schemas.py)") from None


def table_schema(name: str | TableSchema) -> TableSchema:
    """The registered table schema called ``name`` (a schema object passes through)."""
    return _lookup(_TABLES, name, "table")


def message_schema(name: str | MessageSchema) -> MessageSchema:
    """The registered message schema called ``name`` (a schema object passes through)."""
    return _lookup(_MESSAGES, name, "message")


# --- the pipeline's tables ---------------------------------------------------------------

_SCENARIO = Column("scenario", "string?", "scenario id S1..S7; null for runs shared by scenarios (source learning, baselines)")
_ENV = Column("env", "string", "environment name (conf/env/)")
_AGENT = Column("agent", "string", "agent name (conf/agent/): sarsa, gsl, scl, datlan_mf, datlan_tf")
_SEED = Column("seed", "int64", "root seed of the run")

register_table(TableSchema("exploration_transitions", 1, "one transition of a random exploration episode", (
    _SEED,
    Column("episode", "int64", "exploration episode index, from 0"),
    Column("t", "int64", "step within the episode, from 0"),
    Column("state", "list<float64>", "(d,) full state before the action"),
    Column("action", "int64", "primitive action index"),
    Column("reward", "float64", "reward of the step"),
    Column("next_state", "list<float64>", "(d,) full state after the action"),
    Column("done", "bool", "the episode ended at this step (goal, death or victory; not the step cap)"),
)))

register_table(TableSchema("learning_curves", 1, "one learning episode of one agent and seed", (
    _SCENARIO, _ENV, _AGENT, _SEED,
    Column("episode", "int64", "learning episode number, from 1 (the random exploration episodes included)"),
    Column("return", "float64", "undiscounted return of the episode"),
    Column("steps", "int64", "primitive steps of the episode"),
    Column("interactions", "int64", "cumulative primitive environment steps up to the end of the episode, sample queries included"),
)))

register_table(TableSchema("episode_outcomes", 1, "whether one learning episode ended in success", (
    _SCENARIO, _ENV, _AGENT, _SEED,
    Column("episode", "int64", "learning episode index, as in the learning_curves table"),
    Column("success", "bool", "the episode ended at the goal (Four Room) or in a victory (Combat)"),
)))

register_table(TableSchema("evaluation_episodes", 1, "one greedy evaluation episode after learning", (
    _SCENARIO, _ENV, _AGENT, _SEED,
    Column("start", "int64", "index of the start state in the environment's fixed evaluation start set"),
    Column("return", "float64", "undiscounted return (no reward noise)"),
    Column("steps", "int64", "primitive steps of the episode"),
)))

register_table(TableSchema("samples", 1, "one DANN sample x of paper eq. 3-4", (
    Column("domain", "string", "'source' or 'target'"),
    _ENV, _SEED,
    Column("index", "int64", "sample index within (domain, seed), from 0"),
    Column("state", "list<float64>", "(d,) full state s the sample is built from"),
    Column("x", "list<float64>", "sample vector <s, then per action a_j: s'_j - s, r_j[, Q_j]>"),
    Column("label", "int64?", "skill id of s (source); null for target samples"),
)))

register_table(TableSchema("skill_ids", 1, "the skill id (accessible region) of one connectivity-graph node", (
    _ENV, _SEED,
    Column("node", "int64", "node index in the connectivity graph"),
    Column("state", "list<float64>", "(d,) full state of the node"),
    Column("skill_id", "int64", "accessible region of the node, from 0"),
)))

register_table(TableSchema("dann_predictions", 1, "the trained DANN's output for one sample", (
    _SCENARIO, _SEED,
    Column("domain", "string", "'source' or 'target'"),
    Column("index", "int64", "sample index, as in the samples table"),
    Column("predicted_skill", "int64", "argmax of the skill predictor"),
    Column("confidence", "float64", "probability of the predicted skill"),
    Column("probabilities", "list<float64>", "(K,) softmax over source skill ids"),
    Column("embedding", "list<float64>", "(H,) shared feature-extractor output"),
)))

register_table(TableSchema("kept_samples", 1, "a target sample kept by the KNN filter, with its inter-task mapping", (
    _SCENARIO, _SEED,
    Column("index", "int64", "target sample index, as in the samples table"),
    Column("predicted_skill", "int64", "DANN skill id of the sample"),
    Column("source_index", "int64", "index of the nearest source sample in feature space"),
    Column("distance", "float64", "feature-space distance to that source sample"),
    Column("action_map", "list<int64>", "(A_target,) source action mapped to each target action"),
)))

register_table(TableSchema("metrics", 1, "one Taylor & Stone metric value (docs/method.md, Metrics)", (
    Column("scenario", "string", "scenario id S1..S7"),
    _AGENT,
    Column("seed", "int64?", "seed; null for a value computed over all seeds"),
    Column("metric", "string", "metric name, e.g. jumpstart, transfer_ratio, time_to_threshold"),
    Column("value", "float64?", "metric value; null when undefined (e.g. threshold not reached)"),
)))

# --- the pipeline's log messages ----------------------------------------------------------
# One message per step (exploration, evaluation) or per checkpoint (DANN), so that each field
# is a scalar or a (d,) state and Foxglove's plot panel draws it against the step (see
# datlan/io/mcap.py for the log time).

_STATE = Column("state", "list<float64>", "(d,) full state before the action")
_NEXT_STATE = Column("next_state", "list<float64>", "(d,) full state after the action")
_T = Column("t", "int64", "step within the episode, from 0")

register_message(MessageSchema("exploration_step", 1, "one step of a random exploration episode (a row of exploration_transitions)", (
    _SEED,
    Column("episode", "int64", "exploration episode index, from 0"),
    _T, _STATE,
    Column("action", "int64", "primitive action index"),
    Column("reward", "float64", "reward of the step"),
    _NEXT_STATE,
    Column("done", "bool", "the episode ended at this step (goal, death or victory; not the step cap)"),
)))

register_message(MessageSchema("evaluation_step", 1, "one step of a greedy evaluation episode after learning", (
    Column("scenario", "string?", "scenario id S1..S7; absent for runs shared by scenarios (source learning, baselines)"),
    _ENV, _AGENT, _SEED,
    Column("start", "int64", "index of the start state in the fixed evaluation start set: one episode per start"),
    _T, _STATE,
    Column("action", "int64", "primitive action taken (options expanded)"),
    Column("reward", "float64", "reward of the step (no reward noise)"),
    _NEXT_STATE,
    Column("return_so_far", "float64", "undiscounted return of the episode up to and including this step"),
    Column("done", "bool", "the episode ended in a terminal state at this step (goal, death or victory; not the step cap)"),
)))

register_message(MessageSchema("dann_epoch", 2, "one DANN training checkpoint (every eval_every steps)", (
    _SEED,
    Column("epoch", "int64", "checkpoint index, from 0"),
    Column("step", "int64", "SGD steps done at the checkpoint"),
    Column("progress", "float64", "training progress p in [0, 1] at the checkpoint"),
    Column("grl_lambda", "float64", "gradient-reversal coefficient lambda_p"),
    Column("learning_rate", "float64", "learning rate mu_p"),
    Column("skill_loss", "float64", "mean skill-predictor cross-entropy on source batches"),
    Column("domain_loss", "float64", "mean domain-classifier cross-entropy"),
    Column("validation_accuracy", "float64?", "skill accuracy on held-out source samples; absent without a validation split"),
    Column("domain_accuracy", "float64", "domain-classifier accuracy"),
)))
