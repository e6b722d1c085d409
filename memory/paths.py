"""Where a memory lives, and the layout of its directory.

A memory is one directory::

    <root>/memory.sqlite3          the graph (SQLite, WAL mode; -wal/-shm beside it while open)
    <root>/blobs/images/ab/<uuid>.png     image bytes as the caller gave them
    <root>/blobs/crops/ab/<uuid>.png      optional per-node crops
    <root>/blobs/embeddings/ab/<uuid>.npy one (N, D) float32 matrix per ``add_nodes`` call
    <root>/blobs/models/ab/<uuid>.bin     model checkpoints
    <root>/backups/                       automatic copies taken before a schema migration

The database stores blob paths relative to ``<root>``, so the directory can be moved whole.
Nothing here touches the file system at import time.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

#: Environment variable naming the memory directory (the CLI's ``--memory PATH`` beats it).
ENV_VAR = "PGA_MEMORY"
DB_NAME = "memory.sqlite3"
BLOB_DIR = "blobs"
BACKUP_DIR = "backups"
#: Prefix of a database being created; renamed into place only once its schema is complete.
NEW_DB_PREFIX = ".memory-new-"


def default_memory_dir(environ: Mapping[str, str] | None = None) -> Path:
    """``$PGA_MEMORY``, else ``$XDG_DATA_HOME/pga/memory``, else ``~/.local/share/pga/memory``.

    The memory gets its own sub-directory of the ``pga`` data directory so that restore and
    import, which swap the whole memory directory, never touch anything else kept there.
    """
    env = os.environ if environ is None else environ
    explicit = env.get(ENV_VAR, "").strip()
    if explicit:
        return Path(explicit).expanduser()
    xdg = env.get("XDG_DATA_HOME", "").strip()
    base = Path(xdg).expanduser() if xdg else Path.home() / ".local" / "share"
    return base / "pga" / "memory"


def resolve_memory_dir(path: str | os.PathLike[str] | None = None) -> Path:
    """The memory directory for an explicit ``path`` (a directory, or its ``memory.sqlite3``)."""
    if path is None:
        return default_memory_dir()
    p = Path(path).expanduser()
    if p.name == DB_NAME:
        return p.parent
    return p
