"""MCAP logs a person replays or opens in Foxglove: one JSON message per step or checkpoint.

Each channel (topic) carries one registered :class:`~datlan.io.schemas.MessageSchema`, stored in
the file as a JSON schema (``jsonschema`` encoding, messages ``json``) that Foxglove's parser
reads: typed scalar fields and arrays of scalars, no null unions, no arrays of arrays. An
episode is logged as one message per step (:func:`trajectory_steps`; :func:`episodes` puts it
back together), so a viewer's timeline and plot panels show it step by step.

Time is synthetic: a message's ``log_time`` is its ``index`` on its topic times
:attr:`McapFormat.tick_ns` (one second), from 0, and by default the index counts the topic's
messages. On a topic the episodes follow one another: step ``t`` of the second episode of a
topic whose first episode had 12 steps is at ``12 + t`` seconds. Nothing in the file comes from
the clock, the host or package versions, so the same messages always give the same bytes.

Messages are mappings of field name to value; numpy arrays and scalars are accepted and
checked against the schema (dimension, dtype kind, finiteness). A nullable field (``T?``) is
left out of the JSON when its value is None. :func:`read_mcap` gives the messages back with
list fields as numpy arrays and absent fields as None.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from mcap.reader import NonSeekingReader, SeekingReader
from mcap.records import Schema
from mcap.writer import CompressionType, Writer

from datlan.io.atomic import atomic_write
from datlan.io.checksum import CHECKSUM_KEY, PLACEHOLDER, ChecksumError, seal, verify
from datlan.io.errors import CorruptArtifactError, MissingArtifactError, SchemaError
from datlan.io.jsonfile import dumps
from datlan.io.schemas import MessageSchema, message_schema

__all__ = [
    "McapFormat",
    "LogMessage",
    "McapInfo",
    "McapWriter",
    "write_mcap",
    "read_mcap",
    "mcap_info",
    "encode_message",
    "decode_message",
    "topic",
    "trajectory_steps",
    "trajectory_columns",
    "episodes",
]

_METADATA_NAME = "datlan"


@dataclass(frozen=True)
class McapFormat:
    """Writer settings, fixed so that the bytes depend on the messages only.

    ``tick_ns`` is the synthetic time between consecutive messages of a topic: one second, so
    that a viewer shows message ``i`` of a topic (its ``i``-th step, or DANN checkpoint
    ``i``) at ``t = i s`` and a plot's time axis reads as the step count.
    """

    tick_ns: int = 1_000_000_000
    chunk_size: int = 1 << 20  # bytes of uncompressed messages per chunk (the library's default)
    compression: str = "zstd"  # deterministic for a given input and zstandard version
    library: str = "datlan"  # the header's free-form writer name, deliberately without versions
    profile: str = ""  # no well-known MCAP profile applies to JSON messages


_FORMAT = McapFormat()
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


class LogMessage(NamedTuple):
    """One decoded message.

    Attributes
    ----------
    topic : str
        Channel topic.
    schema : str
        Registered message schema name.
    index : int
        Position on its topic: the step counted over the topic's episodes, or the checkpoint
        number (``log_time // tick_ns``).
    log_time : int
        Synthetic nanoseconds.
    data : dict
        Field name -> value; list fields as numpy arrays, absent nullable fields as None.
    """

    topic: str
    schema: str
    index: int
    log_time: int
    data: dict[str, Any]


def _depth(type_string: str) -> tuple[int, str]:
    depth = 0
    while type_string.startswith("list<"):
        type_string = type_string[len("list<"):-1]
        depth += 1
    return depth, type_string


_KINDS = {"float64": "fiu", "int64": "iu", "bool": "b", "string": "U"}
_DTYPES = {"float64": np.float64, "int64": np.int64, "bool": np.bool_, "string": np.str_}


def _encode_value(value: Any, base: str, depth: int, leaf: str, where: str, name: str) -> Any:
    """``value`` checked against type ``base`` (``depth`` list levels around ``leaf``), as JSON."""
    if value is None:
        raise SchemaError(f"{where} field {name!r}", "is null but the schema does not allow nulls")
    if depth == 0:
        if isinstance(value, np.generic):
            value = value.item()
        if leaf == "bool" and isinstance(value, bool):
            return value
        if leaf == "string" and isinstance(value, str):
            return value
        if leaf == "int64" and isinstance(value, int) and not isinstance(value, bool):
            if not -(2**63) <= value < 2**63:
                raise SchemaError(f"{where} field {name!r}", f"{value} does not fit int64")
            return value
        if leaf == "float64" and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = float(value)
            if not math.isfinite(value):
                raise SchemaError(f"{where} field {name!r}", f"must be finite, got {value}")
            return value
        raise SchemaError(f"{where} field {name!r}", f"should be {base}, found {type(value).__name__} {value!r}")
    try:
        array = np.asarray(value)
    except ValueError as exc:  # ragged nesting
        raise SchemaError(f"{where} field {name!r}", f"should be a rectangular {base}: {exc}") from exc
    if array.size == 0:
        return [] if array.ndim <= depth else array.tolist()
    if array.ndim != depth:
        raise SchemaError(f"{where} field {name!r}", f"should be {base} ({depth}-D), found a {array.ndim}-D array of shape {array.shape}")
    if array.dtype.kind not in _KINDS[leaf]:
        raise SchemaError(f"{where} field {name!r}", f"should be {base}, found dtype {array.dtype}")
    if leaf == "float64":
        array = array.astype(np.float64)
        if not np.isfinite(array).all():
            raise SchemaError(f"{where} field {name!r}", "must be finite (found nan or inf)")
    elif leaf == "int64":
        if array.dtype.kind == "u" and array.max() >= 2**63:
            raise SchemaError(f"{where} field {name!r}", "values do not fit int64")
        array = array.astype(np.int64)
    return array.tolist()


def encode_message(schema: str | MessageSchema, message: Mapping[str, Any], *, where: str = "message") -> bytes:
    """Check ``message`` against ``schema`` and return its canonical JSON bytes.

    Parameters
    ----------
    schema : str or MessageSchema
        Registered message schema.
    message : mapping
        Every field of the schema, no other; numpy values allowed. A nullable field may be
        None or missing: it is then left out of the JSON.
    where : str
        Prefix of error messages (file, topic, index).

    Returns
    -------
    bytes
        UTF-8 JSON with sorted keys and no spaces; floats in Python's shortest round-trip form.

    Raises
    ------
    SchemaError
        A field is missing or extra, or a value does not fit its type.
    """
    spec = message_schema(schema)
    names, required, fields = _fields(spec)
    missing = [n for n in required if n not in message]
    extra = [n for n in message if n not in names]
    if missing or extra:
        raise SchemaError(where, f"fields do not match message schema {spec.name!r}: missing {missing}, unexpected {extra}")
    doc = {name: _encode_value(message[name], base, depth, leaf, where, name)
           for name, base, depth, leaf, nullable in fields if not (nullable and message.get(name) is None)}
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


@functools.lru_cache(maxsize=None)
def _fields(spec: MessageSchema) -> tuple[frozenset[str], tuple[str, ...], tuple[tuple[str, str, int, str, bool], ...]]:
    """A schema's field names, required names and ``(name, base type, depth, leaf, nullable)``
    of each field, computed once per schema (the writer encodes one message per step)."""
    fields = tuple((c.name, c.type.removesuffix("?"), *_depth(c.type.removesuffix("?")), c.nullable) for c in spec.columns)
    return frozenset(spec.names), spec.required, fields


def _decode_value(value: Any, type_string: str) -> Any:
    depth, leaf = _depth(type_string.removesuffix("?"))
    if depth == 0:
        return value
    array = np.asarray(value, dtype=_DTYPES[leaf])
    if array.ndim < depth:  # an empty list at some level
        array = array.reshape(array.shape + (0,) * (depth - array.ndim))
    return array


def decode_message(schema: str | MessageSchema, data: bytes) -> dict[str, Any]:
    """The message encoded by :func:`encode_message`, list fields as numpy arrays.

    An absent nullable field comes back as None; an absent required field or an unknown one is
    an error (``KeyError`` / ``ValueError``), as for a file that does not match its schema.
    """
    spec = message_schema(schema)
    doc = json.loads(data)
    if not isinstance(doc, dict):
        raise ValueError(f"message is a JSON {type(doc).__name__}, not an object")
    extra = sorted(set(doc) - set(spec.names))
    if extra:
        raise ValueError(f"fields {extra} are not in message schema {spec.name!r}")
    return {c.name: None if c.nullable and doc.get(c.name) is None else _decode_value(doc[c.name], c.type)
            for c in spec.columns}


def topic(*parts: str | int) -> str:
    """The topic ``/part/part/...``; each part is a non-empty name without ``/``.

    >>> topic("evaluation", "S1", "gsl", "seed_0")
    '/evaluation/S1/gsl/seed_0'
    """
    names = [str(part) for part in parts]
    bad = [n for n in names if not n or "/" in n]
    if not names or bad:
        raise ValueError(f"topic parts must be non-empty names without '/', got {names!r}")
    return "/" + "/".join(names)


def trajectory_steps(states: Any, actions: Any, rewards: Any, terminated: bool) -> list[dict[str, Any]]:
    """The per-step fields of one episode, for one message per step.

    Parameters
    ----------
    states : (T + 1, d) array
        Visited states, the last one after the final action.
    actions, rewards : (T,) arrays
    terminated : bool
        The episode ended in a terminal state (not the step cap): ``done`` of its last step.

    Returns
    -------
    list of dict
        ``T`` mappings with ``t``, ``state``, ``action``, ``reward``, ``next_state``,
        ``return_so_far`` (the running sum of the rewards) and ``done``. An episode of no step
        gives no message.
    """
    cols = trajectory_columns(states, actions, rewards, terminated)
    return [{"t": t, "state": cols["state"][t], "action": int(cols["action"][t]), "reward": float(cols["reward"][t]),
             "next_state": cols["next_state"][t], "return_so_far": float(cols["return_so_far"][t]),
             "done": bool(cols["done"][t])}
            for t in range(len(cols["t"]))]


def trajectory_columns(states: Any, actions: Any, rewards: Any, terminated: bool) -> dict[str, np.ndarray]:
    """:func:`trajectory_steps` as columns, for :meth:`McapWriter.write_rows`: one row per step.

    >>> cols = trajectory_columns([[0.0], [1.0], [2.0]], [1, 0], [-1.0, 5.0], True)
    >>> cols["return_so_far"].tolist(), cols["done"].tolist(), cols["next_state"].tolist()
    ([-1.0, 4.0], [False, True], [[1.0], [2.0]])
    """
    states = np.asarray(states, dtype=np.float64)
    actions, rewards = np.asarray(actions), np.asarray(rewards, dtype=np.float64)
    n = len(actions)
    if states.ndim != 2 or len(states) != n + 1 or len(rewards) != n:
        raise ValueError(f"an episode needs states (T+1, d), actions (T,), rewards (T,); got shapes "
                         f"{states.shape}, {actions.shape}, {rewards.shape}")
    done = np.zeros(n, dtype=np.bool_)
    if n:
        done[-1] = bool(terminated)
    return {"t": np.arange(n, dtype=np.int64), "state": states[:-1], "action": actions.astype(np.int64),
            "reward": rewards, "next_state": states[1:], "return_so_far": np.cumsum(rewards), "done": done}


def episodes(messages: Iterable[LogMessage], key: str) -> list[dict[str, Any]]:
    """Reassemble per-step messages into episodes: the inverse of :func:`trajectory_steps`.

    On each topic, consecutive messages with the same ``key`` field (``"episode"`` for
    exploration, ``"start"`` for evaluation) and ``t`` counting from 0 make one episode. Topics
    may interleave (as in log-time order); each topic's messages must keep their order.

    Returns
    -------
    list of dict
        Topic by topic (in order of first appearance), each topic's episodes in order:
        ``topic``, the ``key`` value, ``states`` (T + 1, d), ``actions`` (T,) int64, ``rewards``
        (T,) float64, ``terminated`` (``done`` of the last step) and ``fields``, the first
        step's other scalar fields (seed, agent, ...).
    """
    open_steps: dict[str, list[LogMessage]] = {}
    done: dict[str, list[dict[str, Any]]] = {}

    def close(steps: list[LogMessage]) -> dict[str, Any]:
        first, last = steps[0].data, steps[-1].data
        scalar = {k: v for k, v in first.items() if not isinstance(v, np.ndarray)
                  and k not in ("t", "action", "reward", "return_so_far", "done")}
        return {
            "topic": steps[0].topic, key: first[key],
            "states": np.vstack([m.data["state"] for m in steps] + [last["next_state"]]),
            "actions": np.array([m.data["action"] for m in steps], dtype=np.int64),
            "rewards": np.array([m.data["reward"] for m in steps], dtype=np.float64),
            "terminated": bool(last["done"]), "fields": scalar,
        }

    for message in messages:
        steps = open_steps.setdefault(message.topic, [])
        done.setdefault(message.topic, [])
        if steps and (message.data[key] != steps[0].data[key] or message.data["t"] != steps[-1].data["t"] + 1):
            done[message.topic].append(close(steps))
            steps.clear()
        if not steps and message.data["t"] != 0:
            raise ValueError(f"topic {message.topic!r}: {key} {message.data[key]} does not start at t = 0")
        steps.append(message)
    for name, steps in open_steps.items():
        if steps:
            done[name].append(close(steps))
    return [episode for name in done for episode in done[name]]


class McapWriter:
    """Write an MCAP log atomically; use as a context manager.

    Parameters
    ----------
    path : str or os.PathLike
        Destination ``.mcap`` file. It appears only when the ``with`` block ends without error.
    metadata : mapping, optional
        JSON-serialisable facts about the log (scenario, profile, env), stored in one MCAP
        metadata record called ``datlan``, with sorted keys and JSON-encoded values.
    fmt : McapFormat
        Writer settings.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "explore.mcap"
    >>> with McapWriter(out, metadata={"env": "env1"}) as log:
    ...     for t, action in enumerate([3, 1]):
    ...         log.write("/explore/env1/seed_0", "exploration_step", {"seed": 0, "episode": 0,
    ...                   "t": t, "state": [0.0, t], "action": action, "reward": -1.0,
    ...                   "next_state": [0.0, t + 1.0], "done": False})
    >>> [(m.index, m.log_time, m.data["action"]) for m in read_mcap(out)]
    [(0, 0, 3), (1, 1000000000, 1)]
    """

    def __init__(self, path: str | os.PathLike, *, metadata: Mapping[str, Any] | None = None, fmt: McapFormat = _FORMAT):
        self.path = Path(path)
        self.metadata = dict(metadata or {})
        self.fmt = fmt
        self._stack: contextlib.ExitStack | None = None
        self._writer: Writer | None = None
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._next_index: dict[str, int] = {}

    def __enter__(self) -> McapWriter:
        self._stack = contextlib.ExitStack()
        self._stream = self._stack.enter_context(atomic_write(self.path, "wb"))
        self._buffer = io.BytesIO()
        self._writer = Writer(
            self._buffer,
            chunk_size=self.fmt.chunk_size,
            compression=_COMPRESSION[self.fmt.compression],
            enable_crcs=True,
            # The whole-file checksum (below) covers the data section; its own CRC would cover the
            # checksum's placeholder and so could not hold (0 means "not computed" in MCAP).
            enable_data_crcs=False,
        )
        self._writer.start(profile=self.fmt.profile, library=self.fmt.library)
        if CHECKSUM_KEY in self.metadata:
            raise ValueError(f"metadata key {CHECKSUM_KEY!r} is reserved for the file's checksum")
        encoded = {str(k): dumps(v, indent=None).rstrip("\n") for k, v in sorted(self.metadata.items())}
        encoded[CHECKSUM_KEY] = PLACEHOLDER  # sealed in __exit__ (datlan.io.checksum)
        self._writer.add_metadata(_METADATA_NAME, dict(sorted(encoded.items())))
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        stack, self._stack = self._stack, None
        writer, self._writer = self._writer, None
        if exc_type is not None:  # the atomic write discards the temporary file
            return stack.__exit__(exc_type, exc, tb)
        with stack:
            writer.finish()
            self._buffer.seek(0)
            sealed = seal(self._buffer.getvalue())  # the metadata record's datlan_sha256: whole-file hash
            self._stream.seek(0)
            self._stream.write(sealed)
        return False

    def _channel(self, topic: str, spec: MessageSchema) -> int:
        if topic in self._channels:
            channel_id, name = self._channels[topic]
            if name != spec.name:
                raise SchemaError(self.path, f"topic {topic!r} carries schema {name!r}, cannot write a {spec.name!r} message to it")
            return channel_id
        if spec.name not in self._schema_ids:
            self._schema_ids[spec.name] = self._writer.register_schema(spec.mcap_name, "jsonschema", spec.json_schema_bytes())
        channel_id = self._writer.register_channel(topic, "json", self._schema_ids[spec.name])
        self._channels[topic] = (channel_id, spec.name)
        return channel_id

    def write(self, topic: str, schema: str | MessageSchema, message: Mapping[str, Any], *, index: int | None = None) -> None:
        """Check and append one message.

        Parameters
        ----------
        topic : str
            Channel, e.g. ``"/explore/env1/seed_3"`` (:func:`topic`); all its messages share
            one schema.
        schema : str or MessageSchema
            Registered message schema of the topic.
        message : mapping
            The fields (see :func:`encode_message`).
        index : int, optional
            Position giving the synthetic time (``index x tick_ns``); by default one more than
            the topic's previous message (0 for the first), so steps and episodes follow each
            other one tick apart.
        """
        if self._writer is None or self._stack is None:
            raise RuntimeError("McapWriter.write outside its `with` block")
        spec = message_schema(schema)
        if index is None:
            index = self._next_index.get(topic, 0)
        if not isinstance(index, (int, np.integer)) or index < 0:
            raise ValueError(f"index must be a non-negative integer, got {index!r}")
        index = int(index)
        data = encode_message(spec, message, where=f"{self.path}: topic {topic!r} message {index}")
        channel_id = self._channel(topic, spec)
        log_time = index * self.fmt.tick_ns
        self._writer.add_message(channel_id, log_time=log_time, data=data, publish_time=log_time, sequence=index)
        self._next_index[topic] = index + 1

    def write_rows(self, topic: str, schema: str | MessageSchema, columns: Mapping[str, Any],
                   constant: Mapping[str, Any] | None = None) -> None:
        """Append ``n`` messages at once: message ``i`` has ``columns[k][i]`` and every ``constant`` field.

        The same bytes as ``n`` calls of :meth:`write` (one per row, default indices), checked a
        column at a time instead of a value at a time: the replay logs write one message per
        step, tens of thousands per file, and checking each value alone took most of the time of
        writing them (docs/developing.md, "Where the paper profile's time goes").

        Parameters
        ----------
        topic : str
            Channel (:func:`topic`).
        schema : str or MessageSchema
            Registered message schema of the topic.
        columns : mapping
            Field name -> array of ``n`` rows (a field of type ``list<T>`` is an ``(n, k)`` array).
        constant : mapping, optional
            Field name -> the value every message carries (for example the run's ``seed``).

        Raises
        ------
        SchemaError
            The fields do not match the schema, a column's rows differ in number, or a value does
            not fit its type (the error names the column, not the message).
        """
        if self._writer is None or self._stack is None:
            raise RuntimeError("McapWriter.write_rows outside its `with` block")
        spec = message_schema(schema)
        constant = dict(constant or {})
        both = sorted(set(columns) & set(constant))
        if both:
            raise ValueError(f"fields {both} are given both as columns and as constants")
        names, required, fields = _fields(spec)
        given = {**constant, **columns}
        where = f"{self.path}: topic {topic!r}"
        missing = [n for n in required if n not in given]
        extra = [n for n in given if n not in names]
        if missing or extra:
            raise SchemaError(where, f"fields do not match message schema {spec.name!r}: missing {missing}, unexpected {extra}")
        lengths = {name: len(column) for name, column in columns.items()}
        if len(set(lengths.values())) > 1:
            raise SchemaError(where, f"columns differ in length: {lengths}")
        n = next(iter(lengths.values()), 0)
        fixed: dict[str, Any] = {}
        rows: dict[str, list] = {}
        for name, base, depth, leaf, nullable in fields:
            if name in constant:
                if not (nullable and constant[name] is None):
                    fixed[name] = _encode_value(constant[name], base, depth, leaf, where, name)
            elif name in columns:
                if nullable and any(value is None for value in columns[name]):
                    raise SchemaError(where, f"column {name!r} mixes null and values; give a null field as a constant")
                rows[name] = _encode_value(columns[name], f"list<{base}>", depth + 1, leaf, where, f"{name} (column)")
        channel_id = self._channel(topic, spec)
        first = self._next_index.get(topic, 0)
        order = sorted(set(fixed) | set(rows))  # json.dumps(sort_keys=True) order, as write() gives
        for i in range(n):
            doc = {name: rows[name][i] if name in rows else fixed[name] for name in order}
            data = json.dumps(doc, separators=(",", ":"), allow_nan=False).encode()
            log_time = (first + i) * self.fmt.tick_ns
            self._writer.add_message(channel_id, log_time=log_time, data=data, publish_time=log_time, sequence=first + i)
        self._next_index[topic] = first + n


def write_mcap(
    path: str | os.PathLike,
    messages: Iterable[tuple[str, str | MessageSchema, Mapping[str, Any]]],
    *,
    metadata: Mapping[str, Any] | None = None,
    fmt: McapFormat = _FORMAT,
) -> Path:
    """Write ``(topic, schema, message)`` triples to an MCAP log atomically.

    Each topic's messages get indices 0, 1, 2, ... in order. See :class:`McapWriter` to choose
    the indices or to stream from a loop.
    """
    with McapWriter(path, metadata=metadata, fmt=fmt) as log:
        for topic, schema, message in messages:
            log.write(topic, schema, message)
    return Path(path)


def _check_file(path: Path, producer: str | None):
    """The summary of an MCAP file, after checking both magics and the footer."""
    if not path.is_file():
        raise MissingArtifactError(path, "file not found", producer)
    raw = path.read_bytes()
    if _FORMAT.library.encode() in raw[:64]:  # written by datlan.io: the whole-file checksum must hold
        try:
            verify(raw)
        except ChecksumError as exc:
            raise CorruptArtifactError(path, f"corrupt: {exc}", producer) from None
    try:
        with io.BytesIO(raw) as f:
            reader = SeekingReader(f, validate_crcs=True)
            header = reader.get_header()
            summary = reader.get_summary()
    except Exception as exc:  # the mcap reader raises McapError, struct.error, UnicodeDecodeError, ...
        raise CorruptArtifactError(path, f"not a complete MCAP file ({type(exc).__name__}: {exc})", producer) from exc
    if summary is None or summary.statistics is None:
        raise CorruptArtifactError(path, "MCAP file has no summary section (not written by datlan.io)", producer)
    return header, summary


def _schema_name(path: Path, schema: Schema | None, producer: str | None) -> str:
    if schema is None or not schema.name.startswith("datlan."):
        raise CorruptArtifactError(path, f"channel schema {getattr(schema, 'name', None)!r} is not a datlan message schema", producer)
    name = schema.name.removeprefix("datlan.")
    try:
        spec = message_schema(name)
    except KeyError as exc:
        raise SchemaError(path, str(exc.args[0]), producer) from None
    if schema.data != spec.json_schema_bytes():
        found = json.loads(schema.data).get("version")
        raise SchemaError(path, f"message schema {name!r} in the file (version {found}) differs from the registered one (version {spec.version})", producer)
    return name


def read_mcap(
    path: str | os.PathLike,
    *,
    topics: Iterable[str] | None = None,
    producer: str | None = None,
    fmt: McapFormat = _FORMAT,
) -> Iterator[LogMessage]:
    """Yield the messages of an MCAP log in file order, decoded and checked.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.mcap`` file.
    topics : iterable of str, optional
        Only these topics.
    producer : str, optional
        DVC stage that makes the file, named in errors.
    fmt : McapFormat
        Must match the writer's (for ``index``).

    Yields
    ------
    LogMessage

    Raises
    ------
    MissingArtifactError, CorruptArtifactError, SchemaError
        The file is absent; truncated, garbage or failing a CRC; or its schemas differ from the
        registered ones. Truncation is detected before the first message is yielded.
    """
    path = Path(path)
    _check_file(path, producer)
    wanted = None if topics is None else set(topics)
    names: dict[int, str] = {}
    try:
        with open(path, "rb") as f:
            # the linear reader checks every chunk's CRC and the data section's CRC
            # file order (each topic's messages as written), without loading the file to sort it
            for schema, channel, message in NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False):
                if wanted is not None and channel.topic not in wanted:
                    continue
                if channel.id not in names:
                    names[channel.id] = _schema_name(path, schema, producer)
                name = names[channel.id]
                try:
                    data = decode_message(name, message.data)
                except (ValueError, KeyError, TypeError) as exc:
                    raise CorruptArtifactError(path, f"topic {channel.topic!r}: message does not decode ({exc})", producer) from exc
                yield LogMessage(channel.topic, name, message.log_time // fmt.tick_ns, message.log_time, data)
    except (SchemaError, CorruptArtifactError):
        raise
    except Exception as exc:
        raise CorruptArtifactError(path, f"MCAP data cannot be read ({type(exc).__name__}: {exc})", producer) from exc


@dataclass(frozen=True)
class McapInfo:
    """What an MCAP log holds, from its summary section (no message is decoded).

    Attributes
    ----------
    library, profile : str
        Header fields.
    topics : dict
        topic -> ``{"schema": name, "messages": count}``, in channel order.
    message_count : int
    start_time, end_time : int
        Synthetic nanoseconds of the first and last message.
    metadata : dict
        The mapping given to the writer.
    chunk_count : int
    compression : str
    """

    library: str
    profile: str
    topics: dict[str, dict[str, Any]]
    message_count: int
    start_time: int
    end_time: int
    metadata: dict[str, Any] = field(default_factory=dict)
    chunk_count: int = 0
    compression: str = ""


def mcap_info(path: str | os.PathLike, *, producer: str | None = None) -> McapInfo:
    """Summarise an MCAP log from its header, summary and metadata records."""
    path = Path(path)
    header, summary = _check_file(path, producer)
    stats = summary.statistics
    topics = {}
    for channel_id, channel in sorted(summary.channels.items()):
        schema = summary.schemas.get(channel.schema_id)
        topics[channel.topic] = {
            "schema": schema.name.removeprefix("datlan.") if schema else None,
            "messages": stats.channel_message_counts.get(channel_id, 0),
        }
    metadata: dict[str, Any] = {}
    try:
        with open(path, "rb") as f:
            for record in SeekingReader(f).iter_metadata():
                if record.name == _METADATA_NAME:
                    metadata = {k: json.loads(v) for k, v in record.metadata.items() if k != CHECKSUM_KEY}
    except Exception as exc:
        raise CorruptArtifactError(path, f"MCAP metadata cannot be read ({type(exc).__name__}: {exc})", producer) from exc
    compressions = sorted({c.compression or "none" for c in summary.chunk_indexes})
    return McapInfo(
        library=header.library,
        profile=header.profile,
        topics=topics,
        message_count=stats.message_count,
        start_time=stats.message_start_time,
        end_time=stats.message_end_time,
        metadata=metadata,
        chunk_count=stats.chunk_count,
        compression=",".join(compressions),
    )
