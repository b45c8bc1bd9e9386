"""Canonical JSON files: sorted keys, fixed layout, numpy values converted, no NaN.

Used for small artifacts (``reports/metrics.json`` for ``dvc metrics show``, summaries) and by
:mod:`datlan.io.graphs`. The same object always gives the same bytes.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from datlan.io.atomic import write_bytes, write_text
from datlan.io.checksum import CHECKSUM_KEY, PLACEHOLDER, ChecksumError, seal, verify
from datlan.io.errors import CorruptArtifactError, MissingArtifactError

__all__ = ["to_jsonable", "dumps", "write_json", "read_json"]


def to_jsonable(obj: Any) -> Any:
    """``obj`` with numpy arrays and scalars, mappings, sequences, sets and paths as JSON types.

    >>> to_jsonable({"a": np.arange(2), "b": (np.float64(0.5), np.int64(3))})
    {'a': [0, 1], 'b': [0.5, 3]}
    """
    if isinstance(obj, Mapping):  # dict, OmegaConf DictConfig
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (set, frozenset)):  # unordered: sorted for stable bytes
        return sorted(to_jsonable(v) for v in obj)
    if isinstance(obj, Sequence) and not isinstance(obj, (str, bytes)):  # list, tuple, ListConfig
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def dumps(obj: Any, *, indent: int | None = 2) -> str:
    """Canonical JSON text of ``obj`` with a final newline.

    Raises
    ------
    ValueError
        ``obj`` holds NaN or infinity (not valid JSON; store null instead).
    """
    separators = (",", ": ") if indent is not None else (",", ":")
    return json.dumps(to_jsonable(obj), sort_keys=True, indent=indent, separators=separators,
                      allow_nan=False, ensure_ascii=False) + "\n"


def write_json(path: str | os.PathLike, obj: Any, *, indent: int | None = 2, checksum: bool = False) -> Path:
    """Write ``obj`` as canonical JSON to ``path`` atomically.

    ``checksum``: ``obj`` (a mapping) gets the field ``datlan_sha256``, the SHA-256 of the file's
    bytes with that field's placeholder (:mod:`datlan.io.checksum`), verified by :func:`read_json`.
    """
    if not checksum:
        return write_text(path, dumps(obj, indent=indent))
    if not isinstance(obj, dict) or CHECKSUM_KEY in obj:
        raise ValueError(f"a checksummed JSON file holds a mapping without the key {CHECKSUM_KEY!r}")
    text = dumps({**obj, CHECKSUM_KEY: PLACEHOLDER}, indent=indent)
    return write_bytes(path, seal(text.encode("utf-8")))


def read_json(path: str | os.PathLike, *, producer: str | None = None, require_checksum: bool = False) -> Any:
    """Parse a JSON file; a missing, unparsable or checksum-failing file is refused naming the file
    and stage. A ``datlan_sha256`` field is verified and removed; ``require_checksum``: its absence
    is an error too."""
    path = Path(path)
    if not path.is_file():
        raise MissingArtifactError(path, "file not found", producer)
    raw = path.read_bytes()
    if require_checksum or CHECKSUM_KEY.encode() in raw:
        try:
            verify(raw)
        except ChecksumError as exc:
            raise CorruptArtifactError(path, f"corrupt: {exc}", producer) from None
    try:
        obj = json.loads(raw.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise CorruptArtifactError(path, f"not valid JSON ({exc})", producer) from exc
    if isinstance(obj, dict):
        obj.pop(CHECKSUM_KEY, None)
    return obj
