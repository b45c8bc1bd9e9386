"""Errors raised when an artifact is missing, corrupt or does not match its schema.

Every message names the file and, when the caller says which pipeline stage makes the file
(``producer="train_dann"``), tells the user how to remake it (``dvc repro train_dann``).
"""

from __future__ import annotations

import os

__all__ = [
    "ArtifactError",
    "MissingArtifactError",
    "CorruptArtifactError",
    "SchemaError",
    "StaleArtifactError",
    "remake_hint",
]


def remake_hint(producer: str | None) -> str:
    """The sentence that tells the user how to remake a file, or ``""`` without a producer.

    >>> remake_hint("explore")
    "it is made by stage 'explore': run `dvc repro explore`"
    """
    if not producer:
        return ""
    return f"it is made by stage '{producer}': run `dvc repro {producer}`"


class ArtifactError(Exception):
    """An artifact could not be used.

    Parameters
    ----------
    path : str or os.PathLike
        The file in question.
    problem : str
        What is wrong with it, as a short clause.
    producer : str, optional
        The DVC stage that makes the file; the message then says how to remake it.
    """

    def __init__(self, path: str | os.PathLike, problem: str, producer: str | None = None):
        self.path = os.fspath(path)
        self.problem = problem
        self.producer = producer
        hint = remake_hint(producer)
        super().__init__(f"{self.path}: {problem}" + (f"; {hint}" if hint else ""))

    def __reduce__(self):
        return (type(self), (self.path, self.problem, self.producer))


class MissingArtifactError(ArtifactError, FileNotFoundError):
    """The file does not exist."""


class CorruptArtifactError(ArtifactError, ValueError):
    """The file exists but cannot be decoded (truncated, garbage, wrong format, pickle)."""


class SchemaError(ArtifactError, ValueError):
    """The data does not match the schema of its artifact kind (on write or on read)."""


class StaleArtifactError(ArtifactError, ValueError):
    """The file was made under another profile, other seeds or another profile config."""
