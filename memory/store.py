"""``Memory``: the personal memory graph of one home, opened from a directory."""

from __future__ import annotations

import logging
import os
import shutil
import weakref
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import ClassVar

from memory.archive import (
    check_archive_source,
    check_backup_source,
    copy_backup,
    extract_archive,
    refuse_existing,
    staging_dir,
    swap_in,
)
from memory.db import connect, create_database, inspect, migrate, pre_migration_backup
from memory.errors import MemoryCorruptError, MemoryStoreError
from memory.graph import NodesMixin
from memory.images import ImagesMixin
from memory.maintenance import MaintenanceMixin
from memory.models import ModelsMixin
from memory.paths import DB_NAME, resolve_memory_dir
from memory.schema import MIGRATIONS, Migration, check_migrations
from memory.teach import TeachMixin
from memory.voices import VoicesMixin

log = logging.getLogger(__name__)

PathLike = str | os.PathLike[str]


class Memory(TeachMixin, ImagesMixin, NodesMixin, ModelsMixin, VoicesMixin, MaintenanceMixin):
    """Users, personal objects, images, object nodes, models, voice profiles and the teach
    journal.

    Open with :meth:`open` (a context manager); every change is one transaction, and
    :meth:`transaction` groups several. Safe to share between threads of one process (calls
    are serialised) and between processes (SQLite locking; writers wait up to 10 s).
    """

    #: Set by :meth:`restore` / :meth:`import_` when an existing memory was moved aside.
    replaced: Path | None = None
    #: Memories open in this process: restore and import refuse to swap one out underneath.
    _open: ClassVar[weakref.WeakSet[Memory]] = weakref.WeakSet()

    @classmethod
    def open(
        cls,
        path: PathLike | None = None,
        *,
        migrations: Sequence[Migration] = MIGRATIONS,
        verify: bool = True,
    ) -> Memory:
        """Open (or create) the memory in directory ``path``.

        ``path`` defaults to ``$PGA_MEMORY``, else ``$XDG_DATA_HOME/pga/memory``, else
        ``~/.local/share/pga/memory``. An older schema is migrated (after a copy of the database
        is put in ``backups/``); a newer one raises :class:`MemoryVersionError` and a damaged
        file :class:`MemoryCorruptError`, both without touching the file. ``verify=False`` skips
        the ``quick_check`` scan on open. ``migrations`` is for tests of future schema versions.
        """
        root = resolve_memory_dir(path)
        known = check_migrations(migrations)
        db = root / DB_NAME
        if root.exists() and not root.is_dir():
            raise MemoryStoreError(f"{root} is a file; a memory is a directory")
        if not db.exists():
            if db.with_name(DB_NAME + "-wal").exists():
                raise MemoryCorruptError(
                    f"{db} is missing but its write-ahead log is there; the database was moved "
                    "or deleted. Put it back, or move the -wal file aside to start afresh."
                )
            create_database(db, migrations)
        version = inspect(db, known, verify=verify)
        conn = connect(db)
        try:
            if version < known:
                if version > 0:
                    saved = pre_migration_backup(conn, db, version)
                    log.info(
                        "memory %s: schema v%d saved to %s before migrating", db, version, saved
                    )
                migrate(conn, migrations, db)
        except BaseException:
            conn.close()
            raise
        memory = cls(root, db, conn)
        Memory._open.add(memory)
        return memory

    def close(self) -> None:
        """Close the database (idempotent). Committed changes are already on disk."""
        if self._closed:
            return
        with self._tx.lock:
            if self._tx.active:
                raise MemoryStoreError("close() inside a transaction")
            self._closed = True
            self._conn.close()
            Memory._open.discard(self)

    def __enter__(self) -> Memory:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Memory({str(self.root)!r}{', closed' if self._closed else ''})"

    # --- bringing a memory in -------------------------------------------------------------

    @classmethod
    def restore(
        cls,
        src: PathLike,
        path: PathLike | None = None,
        *,
        overwrite: bool = False,
        migrations: Sequence[Migration] = MIGRATIONS,
    ) -> Memory:
        """Bring in a backup directory (from :meth:`backup`) as the memory at ``path``.

        The backup itself is only read. An existing memory at ``path`` is refused unless
        ``overwrite``, and then moved aside to ``<path>.replaced-<time>`` (see ``replaced``).
        Close any open ``Memory`` of ``path`` first.
        """
        target = resolve_memory_dir(path)
        source = Path(src).expanduser()
        if source.resolve() == target.resolve():
            raise MemoryStoreError(f"{source} is the memory to restore into; pick another path")
        cls._refuse_open(target)
        check_backup_source(source)  # a mistyped source is named before an existing memory
        refuse_existing(target, overwrite)
        staging = staging_dir(target, "restore")
        try:
            copy_backup(source, staging, check_migrations(migrations))
            return cls._install(staging, target, overwrite, migrations, f"the backup {source}")
        finally:
            shutil.rmtree(staging, ignore_errors=True)

    @classmethod
    def import_(
        cls,
        archive: PathLike,
        path: PathLike | None = None,
        *,
        overwrite: bool = False,
        migrations: Sequence[Migration] = MIGRATIONS,
    ) -> Memory:
        """Bring in an archive written by :meth:`export` as the memory at ``path``.

        Same rules as :meth:`restore`: checked before it replaces anything, and an existing
        memory is only ever moved aside (with ``overwrite``), never deleted.
        """
        target = resolve_memory_dir(path)
        source = Path(archive).expanduser()
        cls._refuse_open(target)
        check_archive_source(source)  # a mistyped source is named before an existing memory
        refuse_existing(target, overwrite)
        staging = staging_dir(target, "import")
        try:
            root = extract_archive(source, staging, check_migrations(migrations))
            return cls._install(root, target, overwrite, migrations, f"the archive {source}")
        finally:
            shutil.rmtree(staging, ignore_errors=True)

    @staticmethod
    def _refuse_open(target: Path) -> None:
        resolved = target.resolve()
        for memory in list(Memory._open):
            if not memory._closed and memory.root.resolve() == resolved:
                raise MemoryStoreError(
                    f"the memory at {target} is open in this process; close it before restoring "
                    "or importing over it (call Memory.restore / Memory.import_ on the class)"
                )

    @classmethod
    def _install(
        cls,
        staged: Path,
        target: Path,
        overwrite: bool,
        migrations: Sequence[Migration],
        source: str,
    ) -> Memory:
        """Open the staged copy (``source`` says what it came from), check it, swap it in."""
        db = staged / DB_NAME
        if not db.is_file():  # open() would make an empty memory and swap that in
            raise MemoryCorruptError(
                f"{source} has no database, so it is not a pga memory; the memory was not changed"
            )
        # errors name what the person gave, not the staging folder (deleted by then)
        inspect(db, check_migrations(migrations), source=source)
        with cls.open(staged, migrations=migrations, verify=False) as staged_memory:
            problems = staged_memory.check()
        if problems:
            raise MemoryCorruptError(
                f"{source} fails its check ({len(problems)} problems; first: "
                f"{problems[0]}); the memory was not changed"
            )
        replaced = swap_in(staged, target, overwrite)
        memory = cls.open(target, migrations=migrations)
        memory.replaced = replaced
        return memory
