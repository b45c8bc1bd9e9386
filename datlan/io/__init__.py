"""Every file the pipeline reads or writes goes through this package.

=====================  ===========================================================
module                 what it holds
=====================  ===========================================================
:mod:`.atomic`         atomic writes (temporary file, fsync, ``os.replace``)
:mod:`.errors`         missing / corrupt / schema errors naming file and stage
:mod:`.schemas`        registered table and message schemas, one type vocabulary
:mod:`.parquet`        tables of record, checked on write and on read
:mod:`.mcap`           replayable logs, one JSON message per step or DANN checkpoint
:mod:`.graphs`         node-link JSON graphs
:mod:`.models`         safetensors models (pickle refused)
:mod:`.jsonfile`       canonical JSON (``reports/metrics.json``)
:mod:`.csvfile`        CSV views for ``dvc plots``
:mod:`.figures`        reproducible PNG / SVG figures
:mod:`.inspect`        summaries and renders behind ``python -m datlan.inspect``
=====================  ===========================================================

Every writer is atomic and deterministic (same data, same bytes); every reader takes an
optional ``producer="stage"`` so that its errors say ``run `dvc repro stage```.
``docs/artifacts.md`` describes each artifact kind.

The names below load their module on first use (PEP 562 ``__getattr__``): ``from datlan.io
import read_table`` imports pyarrow and pandas, but not matplotlib (:mod:`.figures`), networkx
(:mod:`.graphs`) or the MCAP library, so that each pipeline stage pays the start-up time of the
formats it writes only. :mod:`.inspect` is not exported here (it pulls in every format and
matplotlib); import it directly.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# Cheap and needed by every stage: no third-party imports.
from datlan.io.atomic import atomic_path, atomic_write, write_bytes, write_text
from datlan.io.errors import ArtifactError, CorruptArtifactError, MissingArtifactError, SchemaError, StaleArtifactError

#: The module of each lazily loaded name.
_LAZY = {
    **dict.fromkeys(("read_csv", "write_csv"), "csvfile"),
    **dict.fromkeys(("save_figure",), "figures"),
    **dict.fromkeys(("graph_metadata", "read_graph", "write_graph"), "graphs"),
    **dict.fromkeys(("read_json", "write_json"), "jsonfile"),
    **dict.fromkeys(("LogMessage", "McapWriter", "mcap_info", "read_mcap", "write_mcap"), "mcap"),
    **dict.fromkeys(("load_model", "model_info", "save_model"), "models"),
    **dict.fromkeys(("read_frame", "read_metadata", "read_table", "to_arrow", "write_table"), "parquet"),
    **dict.fromkeys(("Column", "MessageSchema", "TableSchema", "message_schema", "register_message",
                     "register_table", "table_schema"), "schemas"),
}

if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from datlan.io.csvfile import read_csv, write_csv
    from datlan.io.figures import save_figure
    from datlan.io.graphs import graph_metadata, read_graph, write_graph
    from datlan.io.jsonfile import read_json, write_json
    from datlan.io.mcap import LogMessage, McapWriter, mcap_info, read_mcap, write_mcap
    from datlan.io.models import load_model, model_info, save_model
    from datlan.io.parquet import read_frame, read_metadata, read_table, to_arrow, write_table
    from datlan.io.schemas import (
        Column,
        MessageSchema,
        TableSchema,
        message_schema,
        register_message,
        register_table,
        table_schema,
    )


def __getattr__(name: str) -> Any:
    """Import the module that defines ``name`` on first access (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'datlan.io' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"datlan.io.{module}"), name)
    globals()[name] = value  # later accesses skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "atomic_path",
    "atomic_write",
    "write_bytes",
    "write_text",
    "read_csv",
    "write_csv",
    "ArtifactError",
    "CorruptArtifactError",
    "MissingArtifactError",
    "SchemaError",
    "StaleArtifactError",
    "save_figure",
    "graph_metadata",
    "read_graph",
    "write_graph",
    "read_json",
    "write_json",
    "LogMessage",
    "McapWriter",
    "mcap_info",
    "read_mcap",
    "write_mcap",
    "load_model",
    "model_info",
    "save_model",
    "read_frame",
    "read_metadata",
    "read_table",
    "to_arrow",
    "write_table",
    "Column",
    "MessageSchema",
    "TableSchema",
    "message_schema",
    "register_message",
    "register_table",
    "table_schema",
]
