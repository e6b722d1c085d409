"""The personal memory graph: SQLite (stdlib) plus image and embedding files beside it.

Imports only the standard library and numpy. ``import memory`` itself loads nothing heavy;
the names below are loaded on first use::

    from memory import Memory
    with Memory.open() as mem:           # $PGA_MEMORY or ~/.local/share/pga/memory
        anna = mem.ensure_user("Anna")
        wallet = mem.add_object(anna.id, "wallet", ["my purse"])

See ``docs/memory.md`` for the schema, the files, backups and crash safety.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from memory.errors import (
        AmbiguousObjectError,
        DuplicateNameError,
        MemoryCorruptError,
        MemoryExistsError,
        MemoryStoreError,
        MemoryVersionError,
        NotAMemoryError,
        TeachStateError,
        UnknownRecordError,
    )
    from memory.nodes import NO_LABEL, NodeTable
    from memory.paths import default_memory_dir
    from memory.records import (
        ForgetReport,
        ImageRecord,
        MemoryStats,
        ModelRecord,
        ObjectRecord,
        ObjectStats,
        TeachSession,
        UserRecord,
        VoiceLearningRecord,
        VoiceProfileRecord,
    )
    from memory.schema import MIGRATIONS, Migration
    from memory.store import Memory

_EXPORTS = {
    "Memory": "memory.store",
    "NodeTable": "memory.nodes",
    "NO_LABEL": "memory.nodes",
    "default_memory_dir": "memory.paths",
    "Migration": "memory.schema",
    "MIGRATIONS": "memory.schema",
    **dict.fromkeys(
        (
            "AmbiguousObjectError",
            "DuplicateNameError",
            "MemoryCorruptError",
            "MemoryExistsError",
            "MemoryStoreError",
            "MemoryVersionError",
            "NotAMemoryError",
            "TeachStateError",
            "UnknownRecordError",
        ),
        "memory.errors",
    ),
    **dict.fromkeys(
        (
            "ForgetReport",
            "ImageRecord",
            "MemoryStats",
            "ModelRecord",
            "ObjectRecord",
            "ObjectStats",
            "TeachSession",
            "UserRecord",
            "VoiceLearningRecord",
            "VoiceProfileRecord",
        ),
        "memory.records",
    ),
}

__all__ = [
    "MIGRATIONS",
    "NO_LABEL",
    "AmbiguousObjectError",
    "DuplicateNameError",
    "ForgetReport",
    "ImageRecord",
    "Memory",
    "MemoryCorruptError",
    "MemoryExistsError",
    "MemoryStats",
    "MemoryStoreError",
    "MemoryVersionError",
    "Migration",
    "ModelRecord",
    "NodeTable",
    "NotAMemoryError",
    "ObjectRecord",
    "ObjectStats",
    "TeachSession",
    "TeachStateError",
    "UnknownRecordError",
    "UserRecord",
    "VoiceLearningRecord",
    "VoiceProfileRecord",
    "default_memory_dir",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'memory' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
