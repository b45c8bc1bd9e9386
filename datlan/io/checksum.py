"""Whole-file content checksums embedded in the file itself (docs/artifacts.md, "Checksums").

A writer puts the field ``datlan_sha256`` with a placeholder of 64 ``0`` characters into the
file's own metadata (parquet key-value metadata, the safetensors metadata string, an MCAP
metadata record, a JSON field), serialises the file, computes the SHA-256 of those bytes, and
writes the digest over the placeholder: :func:`seal`. Because the digest has the placeholder's
length, no other byte moves. A reader puts the placeholder back and recomputes: :func:`verify`.
Any changed byte, in the data, the metadata, the footer or the digest itself, changes one side of
the comparison; the checksum depends on the content only, so reruns stay byte-identical.
"""

from __future__ import annotations

import hashlib
import re

__all__ = ["CHECKSUM_KEY", "PLACEHOLDER", "seal", "verify", "ChecksumError"]

#: The metadata field that holds the digest.
CHECKSUM_KEY = "datlan_sha256"
#: What the writer puts in the field before the digest is known.
PLACEHOLDER = "0" * 64

# The key, then up to 8 bytes of the container's own framing (quotes, escapes, a colon, thrift or
# MCAP length prefixes), then 64 hex digits.
_FIELD = re.compile(re.escape(CHECKSUM_KEY.encode()) + rb"[^0-9a-f]{1,8}?([0-9a-f]{64})", re.DOTALL)


class ChecksumError(ValueError):
    """The file's checksum field is missing or does not match its bytes."""


def _locate(data: bytes | bytearray, last: bool) -> tuple[int, bytes]:
    matches = list(_FIELD.finditer(data))
    if not matches:
        raise ChecksumError(f"no {CHECKSUM_KEY} checksum field (damaged, or written by another program)")
    match = matches[-1] if last else matches[0]
    return match.start(1), match.group(1)


def seal(data: bytes, *, last: bool = False) -> bytes:
    """``data`` with its placeholder replaced by the SHA-256 of ``data`` (placeholder in place).

    ``last``: the field is the last occurrence (a trailing footer, as in parquet) rather than the
    first (a leading header: safetensors, MCAP, JSON).
    """
    start, value = _locate(data, last)
    if value != PLACEHOLDER.encode():
        raise ValueError(f"the {CHECKSUM_KEY} field must hold the placeholder before sealing")
    digest = hashlib.sha256(data).hexdigest().encode()
    return data[:start] + digest + data[start + 64:]


def verify(data: bytes, *, last: bool = False) -> None:
    """Raise :class:`ChecksumError` unless ``data`` is what :func:`seal` wrote."""
    start, value = _locate(data, last)
    zeroed = bytearray(data)
    zeroed[start : start + 64] = PLACEHOLDER.encode()
    digest = hashlib.sha256(zeroed).hexdigest().encode()
    if digest != value:
        raise ChecksumError(f"checksum mismatch: {CHECKSUM_KEY} is {value.decode()[:12]}..., "
                            f"the bytes hash to {digest.decode()[:12]}... (the file was changed or damaged)")
