"""Parquet tables, the data of record: written and read against a registered schema.

Writing checks the columns against the schema (missing, extra, wrong type, nulls where none
are allowed), widens compatible types (``int32`` to ``int64``, ``float32`` to ``float64``,
integers to floats), stores NaN in a float column as null (so a nullable ``value`` has one
spelling of "undefined", and NaN in a non-nullable column is refused), and writes with fixed settings and deterministic metadata, so the same
data always gives the same bytes. Reading checks the file's schema name, version and columns
before returning the table. Every error names the file, the column, the expected and the
found type, and (with ``producer=``) the stage that remakes the file.

Accepted inputs: a :class:`pyarrow.Table`, a :class:`pandas.DataFrame`, or a mapping of
column name to array-like; a 2-D numpy array ``(N, d)`` fills a ``list<float64>`` column
with one length-``d`` list per row.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from datlan.io.atomic import write_bytes
from datlan.io.checksum import CHECKSUM_KEY, PLACEHOLDER, ChecksumError, seal, verify
from datlan.io.errors import CorruptArtifactError, MissingArtifactError, SchemaError
from datlan.io.jsonfile import dumps
from datlan.io.schemas import TableSchema, table_schema

__all__ = [
    "ParquetFormat",
    "SCHEMA_KEY",
    "VERSION_KEY",
    "METADATA_KEY",
    "to_arrow",
    "write_table",
    "read_table",
    "read_frame",
    "read_metadata",
    "file_schema_name",
]

SCHEMA_KEY = b"datlan.schema"
VERSION_KEY = b"datlan.schema_version"
METADATA_KEY = b"datlan.metadata"


@dataclass(frozen=True)
class ParquetFormat:
    """Writer settings; fixed so that the bytes depend on the data only.

    These are properties of the file format, not of the method: changing one changes every
    artifact's bytes (and so invalidates DVC's cache), which is why they are not in ``conf/``.
    """

    compression: str = "zstd"
    compression_level: int = 3  # zstd's own default: fast, and small for repeated states
    row_group_size: int = 1 << 16  # rows; tens of MB at most for the widest tables
    data_page_version: str = "2.0"
    format_version: str = "2.6"
    use_dictionary: bool = True
    write_statistics: bool = True
    write_page_checksum: bool = True  # CRC32 of every page, verified on read (docs/artifacts.md, "Checksums")

    def write_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :func:`pyarrow.parquet.write_table`."""
        kwargs = asdict(self)
        kwargs["version"] = kwargs.pop("format_version")
        return kwargs


_FORMAT = ParquetFormat()


def _kind(t: pa.DataType) -> str:
    if pa.types.is_null(t):
        return "null"
    if pa.types.is_boolean(t):
        return "bool"
    if pa.types.is_integer(t):
        return "int"
    if pa.types.is_floating(t):
        return "float"
    if pa.types.is_string(t) or pa.types.is_large_string(t):
        return "string"
    if pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
        return f"list<{_kind(t.value_type)}>"
    return str(t)


def _castable(found: pa.DataType, expected: pa.DataType) -> bool:
    """Whether ``found`` values widen to ``expected`` without changing their meaning."""
    fk, ek = _kind(found), _kind(expected)
    if fk == "null" or fk == ek:
        return True
    if fk == "int" and ek == "float":
        return True
    if fk.startswith("list<") and ek.startswith("list<"):
        return _castable(found.value_type, expected.value_type)
    return False


def _from_ndarray(values: np.ndarray) -> pa.Array:
    if values.ndim <= 1:
        return pa.array(values)
    inner = _from_ndarray(values.reshape((-1,) + values.shape[2:]))
    offsets = np.arange(0, values.shape[0] * values.shape[1] + 1, values.shape[1], dtype=np.int32)
    return pa.ListArray.from_arrays(pa.array(offsets), inner)


def _column_array(values: Any) -> pa.Array | pa.ChunkedArray:
    if isinstance(values, (pa.Array, pa.ChunkedArray)):
        return values
    if isinstance(values, np.ndarray):
        return _from_ndarray(values)
    if isinstance(values, pd.Series):
        return pa.Array.from_pandas(values)
    return pa.array(values)


def to_arrow(data: Any, schema: str | TableSchema, *, path: str | os.PathLike = "<table>") -> pa.Table:
    """Check ``data`` against ``schema`` and return it as an arrow table in schema order.

    Parameters
    ----------
    data : pyarrow.Table, pandas.DataFrame or mapping of str to array-like
        The rows to check. Column order does not matter.
    schema : str or TableSchema
        Registered schema name (see :mod:`datlan.io.schemas`).
    path : str or os.PathLike
        Named in error messages.

    Returns
    -------
    pyarrow.Table
        Columns in schema order, types exactly the schema's, one chunk per column.

    Raises
    ------
    SchemaError
        A column is missing or extra, has a type that does not widen to the schema's, or holds
        nulls where the schema allows none.
    """
    spec = table_schema(schema)
    if isinstance(data, pa.Table):
        columns = {name: data.column(name) for name in data.column_names}
    elif isinstance(data, pd.DataFrame):
        columns = {str(name): data[name] for name in data.columns}
    elif isinstance(data, Mapping):
        columns = dict(data)
    else:
        raise TypeError(f"{os.fspath(path)}: expected a pyarrow.Table, DataFrame or mapping, got {type(data).__name__}")
    _check_names(path, spec, list(columns))
    arrays = []
    for column in spec.columns:
        try:
            array = _column_array(columns[column.name])
        except (pa.ArrowException, ValueError, TypeError) as exc:
            raise SchemaError(path, f"column {column.name!r} cannot be converted to {column.arrow} ({exc})") from exc
        if not _castable(array.type, column.arrow):
            raise SchemaError(path, f"column {column.name!r} of schema {spec.name!r} should be {column.arrow}, found {array.type}")
        try:
            array = array.cast(column.arrow, safe=True)
        except pa.ArrowException as exc:
            raise SchemaError(path, f"column {column.name!r} does not fit {column.arrow}: {exc}") from exc
        if pa.types.is_floating(column.arrow):
            # one spelling of "undefined" whatever the input form (pandas turns NaN into null, numpy does not)
            array = pc.if_else(pc.is_nan(array), pa.scalar(None, column.arrow), array)
        if array.null_count and not column.nullable:
            raise SchemaError(path, f"column {column.name!r} of schema {spec.name!r} holds {array.null_count} null or NaN values but is not nullable")
        arrays.append(array)
    lengths = {len(a) for a in arrays}
    if len(lengths) > 1:
        found = {c.name: len(a) for c, a in zip(spec.columns, arrays)}
        raise SchemaError(path, f"columns have different lengths: {found}")
    return pa.Table.from_arrays(arrays, schema=spec.arrow).combine_chunks()


def _check_names(path, spec: TableSchema, found: Sequence[str], producer: str | None = None) -> None:
    missing = [n for n in spec.names if n not in found]
    extra = [n for n in found if n not in spec.names]
    if missing or extra:
        parts = []
        if missing:
            parts.append("missing " + ", ".join(f"{n!r} ({spec.column(n).arrow})" for n in missing))
        if extra:
            parts.append("unexpected " + ", ".join(repr(n) for n in extra))
        raise SchemaError(path, f"columns do not match schema {spec.name!r} v{spec.version}: {'; '.join(parts)}", producer)


def _file_metadata(spec: TableSchema, metadata: Mapping[str, Any] | None) -> dict[bytes, bytes]:
    meta = {SCHEMA_KEY: spec.name.encode(), VERSION_KEY: str(spec.version).encode(),
            CHECKSUM_KEY.encode(): PLACEHOLDER.encode()}
    if metadata:
        meta[METADATA_KEY] = dumps(dict(metadata), indent=None).rstrip("\n").encode()
    return meta


def write_table(
    path: str | os.PathLike,
    data: Any,
    schema: str | TableSchema,
    *,
    metadata: Mapping[str, Any] | None = None,
    fmt: ParquetFormat = _FORMAT,
) -> Path:
    """Check ``data`` against ``schema`` and write it to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination ``.parquet`` file; its folder is created.
    data : pyarrow.Table, pandas.DataFrame or mapping of str to array-like
        The rows (see :func:`to_arrow`).
    schema : str or TableSchema
        Registered schema name, stored in the file with its version.
    metadata : mapping, optional
        JSON-serialisable extra facts (e.g. ``{"scenario": "S3", "profile": "smoke"}``),
        stored with sorted keys; read back with :func:`read_metadata`.
    fmt : ParquetFormat
        Writer settings; the default keeps every artifact comparable.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "m.parquet"
    >>> _ = write_table(out, {"scenario": ["S1"], "agent": ["gsl"], "seed": [0],
    ...                       "metric": ["jumpstart"], "value": [1.5]}, "metrics")
    >>> read_table(out, "metrics").num_rows
    1
    """
    spec = table_schema(schema)
    table = to_arrow(data, spec, path=path)
    table = table.replace_schema_metadata(_file_metadata(spec, metadata))
    buffer = io.BytesIO()
    pq.write_table(table, buffer, **fmt.write_kwargs())
    write_bytes(path, seal(buffer.getvalue(), last=True))  # the footer's datlan_sha256: whole-file hash
    return Path(path)


def _open(path, producer: str | None, *, checked: bool = True) -> pq.ParquetFile:
    """The parquet file at ``path``, its whole-file checksum verified (``checked``) and its page
    checksums verified as its pages are read."""
    if not Path(path).is_file():
        raise MissingArtifactError(path, "file not found", producer)
    raw = Path(path).read_bytes()
    if checked and (CHECKSUM_KEY.encode() in raw or SCHEMA_KEY in raw):  # a foreign file has neither
        try:
            verify(raw, last=True)
        except ChecksumError as exc:
            raise CorruptArtifactError(path, f"corrupt: {exc}", producer) from None
    try:
        return pq.ParquetFile(pa.BufferReader(raw), page_checksum_verification=True)
    except (pa.ArrowException, OSError) as exc:
        raise CorruptArtifactError(path, f"not a readable parquet file ({exc})", producer) from exc


def file_schema_name(path: str | os.PathLike, *, producer: str | None = None) -> tuple[str | None, int | None]:
    """The ``(schema name, version)`` stored in a parquet file, ``(None, None)`` if absent."""
    meta = _open(path, producer).schema_arrow.metadata or {}
    name = meta.get(SCHEMA_KEY)
    version = meta.get(VERSION_KEY)
    return (name.decode() if name else None, int(version) if version else None)


def read_metadata(path: str | os.PathLike, *, producer: str | None = None) -> dict[str, Any]:
    """The ``metadata`` mapping given to :func:`write_table` (empty if none)."""
    meta = _open(path, producer).schema_arrow.metadata or {}
    raw = meta.get(METADATA_KEY)
    if raw is None:
        return {}
    try:
        return json.loads(raw)
    except ValueError as exc:
        raise CorruptArtifactError(path, f"metadata is not JSON ({exc})", producer) from exc


def read_table(
    path: str | os.PathLike,
    schema: str | TableSchema,
    *,
    columns: Sequence[str] | None = None,
    producer: str | None = None,
) -> pa.Table:
    """Read a parquet artifact and check it against ``schema``.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.parquet`` file.
    schema : str or TableSchema
        The schema the file must have been written with (name and version).
    columns : sequence of str, optional
        Read only these columns (all by default).
    producer : str, optional
        DVC stage that makes the file, named in errors (``"run `dvc repro <producer>`"``).

    Returns
    -------
    pyarrow.Table
        Columns in schema order (or in ``columns`` order), types exactly the schema's.

    Raises
    ------
    MissingArtifactError
        No such file.
    CorruptArtifactError
        Not a parquet file, truncated, or unreadable.
    SchemaError
        Written under another schema or version, or columns/types differ.
    """
    spec = table_schema(schema)
    pf = _open(path, producer)
    found_schema = pf.schema_arrow
    meta = found_schema.metadata or {}
    name, version = meta.get(SCHEMA_KEY, b"").decode() or None, meta.get(VERSION_KEY)
    if name != spec.name:
        raise SchemaError(path, f"file holds schema {name!r}, expected {spec.name!r}", producer)
    if version is None or int(version) != spec.version:
        found_version = version.decode() if version else "none"
        raise SchemaError(path, f"file holds schema {spec.name!r} version {found_version}, expected version {spec.version}", producer)
    _check_names(path, spec, found_schema.names, producer)
    for column in spec.columns:
        found = found_schema.field(column.name).type
        if found != column.arrow:
            raise SchemaError(path, f"column {column.name!r} should be {column.arrow}, found {found}", producer)
    wanted = list(spec.names) if columns is None else list(columns)
    unknown = [c for c in wanted if c not in spec.names]
    if unknown:
        raise KeyError(f"schema {spec.name!r} has no columns {unknown}; columns: {list(spec.names)}")
    try:
        table = pf.read(columns=wanted)
    except (pa.ArrowException, OSError) as exc:
        raise CorruptArtifactError(path, f"parquet data cannot be read ({exc})", producer) from exc
    return table.select(wanted)


def read_frame(
    path: str | os.PathLike,
    schema: str | TableSchema,
    *,
    columns: Sequence[str] | None = None,
    producer: str | None = None,
) -> pd.DataFrame:
    """:func:`read_table` as a pandas DataFrame.

    List columns hold numpy arrays; nullable integer columns use pandas' ``Int64`` dtype (so
    that a null stays a null instead of turning the column into floats), which lets the frame
    be written back unchanged.
    """
    spec = table_schema(schema)
    table = read_table(path, spec, columns=columns, producer=producer)
    frame = table.to_pandas()
    for name in table.column_names:
        column = spec.column(name)
        if column.nullable and pa.types.is_integer(column.arrow):
            frame[name] = table.column(name).to_pandas(types_mapper={pa.int64(): pd.Int64Dtype()}.get)
    return frame
