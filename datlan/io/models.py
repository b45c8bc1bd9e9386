"""Models as safetensors files: named tensors plus JSON metadata, never pickle.

A pickle can run arbitrary code when loaded, and a ``torch.save`` file is a zip of pickles;
both are refused by :func:`load_model` with a message saying how to re-save. Metadata (the
DANN's config, input widths, skill ids) is one canonical JSON string under the ``datlan``
key: safetensors would otherwise write its metadata map in a varying order.

Shapes are the tensors' own; a DANN state dict holds e.g. ``adapters.source.weight (H, D_S)``.
torch is imported on first save or load only, so that inspecting a header (and every other
artifact) does not pay its import time.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from safetensors import SafetensorError

from datlan.io.atomic import write_bytes
from datlan.io.checksum import CHECKSUM_KEY, PLACEHOLDER, ChecksumError, seal, verify
from datlan.io.errors import CorruptArtifactError, MissingArtifactError
from datlan.io.jsonfile import dumps

if TYPE_CHECKING:
    import torch

__all__ = ["save_model", "load_model", "model_info"]

_METADATA_KEY = "datlan"
_PICKLE = b"\x80"  # protocol 2+ opcode PROTO
_ZIP = b"PK\x03\x04"  # torch.save since 1.6
_REFUSE = "is a {} file, which can run code when loaded; re-save it with datlan.io.save_model (safetensors)"


def save_model(path: str | os.PathLike, tensors: Mapping[str, torch.Tensor | np.ndarray], *,
               metadata: Mapping[str, Any] | None = None) -> Path:
    """Write named tensors (e.g. ``module.state_dict()``) and metadata to a safetensors file.

    Parameters
    ----------
    path : str or os.PathLike
        Destination, conventionally ``*.safetensors``.
    tensors : mapping of str to torch.Tensor or numpy.ndarray
        Copied to contiguous CPU tensors (tied weights are stored once per name).
    metadata : mapping, optional
        JSON-serialisable facts needed to rebuild the model.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import safetensors.torch
    import torch

    plain = {}
    for name, value in tensors.items():
        tensor = torch.from_numpy(np.ascontiguousarray(value)) if isinstance(value, np.ndarray) else value
        if not isinstance(tensor, torch.Tensor):
            raise TypeError(f"tensor {name!r} must be a torch.Tensor or numpy array, got {type(value).__name__}")
        plain[str(name)] = tensor.detach().to("cpu").contiguous().clone()
    facts = dict(metadata or {})
    if CHECKSUM_KEY in facts:
        raise ValueError(f"metadata key {CHECKSUM_KEY!r} is reserved for the file's checksum")
    facts[CHECKSUM_KEY] = PLACEHOLDER  # the whole-file hash, over header and tensor bytes (datlan.io.checksum)
    header_metadata = {_METADATA_KEY: dumps(facts, indent=None).rstrip("\n")}
    return write_bytes(path, seal(safetensors.torch.save(plain, metadata=header_metadata)))


def _header(path: Path, producer: str | None) -> tuple[bytes, dict[str, Any]]:
    if not path.is_file():
        raise MissingArtifactError(path, "file not found", producer)
    raw = path.read_bytes()
    if raw[:1] == _PICKLE and raw[8:9] != b"{":  # a header length of 128 + 256 k also starts with 0x80
        raise CorruptArtifactError(path, _REFUSE.format("pickle"), producer)
    if raw[:4] == _ZIP:
        raise CorruptArtifactError(path, _REFUSE.format("torch.save (zip of pickles)"), producer)
    if len(raw) < 8:
        raise CorruptArtifactError(path, f"too short for a safetensors file ({len(raw)} bytes)", producer)
    (length,) = struct.unpack("<Q", raw[:8])
    if length > len(raw) - 8:
        raise CorruptArtifactError(path, f"truncated: header of {length} bytes in a file of {len(raw)}", producer)
    try:
        header = json.loads(raw[8 : 8 + length])
    except (ValueError, UnicodeDecodeError) as exc:
        raise CorruptArtifactError(path, f"not a safetensors file (header is not JSON: {exc})", producer) from exc
    if not isinstance(header, dict):
        raise CorruptArtifactError(path, "not a safetensors file (header is not a JSON object)", producer)
    ends = [spec.get("data_offsets", [0, 0])[-1] for name, spec in header.items()
            if name != "__metadata__" and isinstance(spec, dict)]
    if ends and isinstance(max(ends), int) and max(ends) > len(raw) - 8 - length:
        raise CorruptArtifactError(path, f"truncated: the tensors need {max(ends)} bytes after the header, "
                                         f"the file holds {len(raw) - 8 - length}", producer)
    if CHECKSUM_KEY.encode() in raw[8 : 8 + length] or _METADATA_KEY.encode() in raw[8 : 8 + length]:
        try:
            verify(raw)
        except ChecksumError as exc:
            raise CorruptArtifactError(path, f"corrupt: {exc}", producer) from None
    return raw, header


def _metadata(path: Path, header: dict[str, Any], producer: str | None) -> dict[str, Any]:
    text = (header.get("__metadata__") or {}).get(_METADATA_KEY, "{}")
    try:
        facts = json.loads(text)
    except ValueError as exc:
        raise CorruptArtifactError(path, f"metadata is not JSON ({exc})", producer) from exc
    if isinstance(facts, dict):
        facts.pop(CHECKSUM_KEY, None)
    return facts


def load_model(path: str | os.PathLike, *, producer: str | None = None) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
    """Read a file written by :func:`save_model`.

    Returns
    -------
    tensors : dict of str to torch.Tensor
        CPU tensors, ready for ``module.load_state_dict``.
    metadata : dict
        The mapping given to :func:`save_model`.

    Raises
    ------
    MissingArtifactError, CorruptArtifactError
        No such file; a pickle or ``torch.save`` file, truncated, or garbage.
    """
    import safetensors.torch

    path = Path(path)
    raw, header = _header(path, producer)
    try:
        tensors = safetensors.torch.load(raw)
    except (SafetensorError, ValueError, RuntimeError) as exc:
        raise CorruptArtifactError(path, f"safetensors data cannot be read ({exc})", producer) from exc
    return dict(sorted(tensors.items())), _metadata(path, header, producer)


def model_info(path: str | os.PathLike, *, producer: str | None = None) -> dict[str, Any]:
    """Tensor names, dtypes and shapes and the metadata, from the header only.

    Returns
    -------
    dict
        ``{"tensors": {name: {"dtype": str, "shape": list}}, "metadata": dict, "n_parameters": int}``.
    """
    path = Path(path)
    _, header = _header(path, producer)
    tensors = {name: {"dtype": spec["dtype"], "shape": list(spec["shape"])}
               for name, spec in sorted(header.items()) if name != "__metadata__"}
    n_parameters = int(sum(np.prod(t["shape"], dtype=np.int64) for t in tensors.values()))
    return {"tensors": tensors, "metadata": _metadata(path, header, producer), "n_parameters": n_parameters}
