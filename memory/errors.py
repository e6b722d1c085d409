"""Errors of the memory layer. Each message says what the person can do about it.

The memory must not import ``skills``, so these derive from a base of their own,
:class:`MemoryStoreError`; the CLI catches it beside ``skills.errors.PgaError``.
"""

from __future__ import annotations


class MemoryStoreError(Exception):
    """Base of every error the memory raises on purpose."""


class MemoryVersionError(MemoryStoreError):
    """The database was written by a newer ``pga`` than this one; it is left untouched."""


class MemoryCorruptError(MemoryStoreError):
    """The database file is damaged or is not a database; it is never rewritten or repaired."""


class NotAMemoryError(MemoryStoreError):
    """The file is a healthy SQLite database, but not a ``pga`` memory."""


class UnknownRecordError(MemoryStoreError, LookupError):
    """A user, object, image, node, model or teach session id that the memory does not hold."""


class DuplicateNameError(MemoryStoreError, ValueError):
    """The owner already has an object (or the memory a user) with that name."""


class AmbiguousObjectError(MemoryStoreError, LookupError):
    """A name or paraphrase matches several of the owner's objects."""

    def __init__(self, message: str, candidates: tuple[int, ...]) -> None:
        super().__init__(message)
        self.candidates = candidates


class TeachStateError(MemoryStoreError, ValueError):
    """A teach session cannot move to the state asked for (it only moves forward)."""


class MemoryExistsError(MemoryStoreError, FileExistsError):
    """Restore or import would replace an existing memory and ``overwrite`` was not given."""
