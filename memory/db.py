"""Opening the SQLite file safely, migrating it, and one transaction per change.

Opening never writes to a database it has doubts about: the header is read as plain bytes,
then a *read-only* connection runs ``PRAGMA quick_check`` and reads the schema version. A
damaged file raises :class:`MemoryCorruptError`, a newer schema :class:`MemoryVersionError`,
and in both cases the file is left exactly as it was. A new database is built under a temporary
name and linked into place only once its schema is complete, so a crash while creating leaves
either no database or a whole one.
"""

from __future__ import annotations

import logging
import os
import sqlite3
import struct
import threading
import time
import uuid
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from memory.blobs import BlobStore, fsync_dir, make_dirs
from memory.errors import (
    MemoryCorruptError,
    MemoryStoreError,
    MemoryVersionError,
    NotAMemoryError,
)
from memory.paths import BACKUP_DIR, NEW_DB_PREFIX
from memory.schema import APPLICATION_ID, Migration

log = logging.getLogger(__name__)

#: FULL, not NORMAL: in WAL mode NORMAL already survives a killed process, but a commit made
#: just before a power cut may be lost. A robot is unplugged without warning, and what a
#: person taught must still be there when it says "I'll remember"; writes are few (one
#: transaction per teach step or per Reminiscence image), so one fsync per commit is cheap.
SYNCHRONOUS = "FULL"
#: How long a writer waits for another process's transaction [s].
BUSY_TIMEOUT = 10.0

_SQLITE_MAGIC = b"SQLite format 3\x00"
_HEADER_SIZE = 100
_CORRUPT_CODES = {"SQLITE_CORRUPT", "SQLITE_NOTADB"}


#: Longest ``quick_check`` detail quoted in an error about a copy being brought in [chars].
_DETAIL_LENGTH = 120


def _corrupt(db: Path, detail: str, source: str | None = None) -> MemoryCorruptError:
    if source is not None:  # a copy being brought in: advice about `db` would name staging
        short = " ".join(detail.split())  # quick_check rows hold newlines
        short = short if len(short) <= _DETAIL_LENGTH else short[:_DETAIL_LENGTH] + "…"
        return MemoryCorruptError(
            f"the database in {source} is damaged ({short}); the memory was not changed"
        )
    return MemoryCorruptError(
        f"the memory database {db} is damaged ({detail}). It has not been changed. Restore a "
        f"copy (`pga memory import ARCHIVE --memory {db.parent} --force` for an exported "
        f"archive, `pga memory restore BACKUP_FOLDER --memory {db.parent} --force` for a "
        f"backup; the damaged one is kept aside), or move the file aside to start an empty "
        f"memory."
    )


def check_header(db: Path, source: str | None = None) -> None:
    """Reject, from the raw bytes, files that cannot be a whole SQLite database."""
    size = db.stat().st_size
    with open(db, "rb") as f:
        header = f.read(_HEADER_SIZE)
    if size == 0:
        raise _corrupt(db, "the file is empty", source)
    if len(header) < _HEADER_SIZE or not header.startswith(_SQLITE_MAGIC):
        raise _corrupt(db, "not an SQLite database", source)
    (raw_page_size,) = struct.unpack(">H", header[16:18])
    page_size = 65536 if raw_page_size == 1 else raw_page_size
    if page_size < 512 or page_size & (page_size - 1):
        raise _corrupt(db, f"invalid page size {raw_page_size}", source)
    if size % page_size:
        raise _corrupt(
            db, f"its size {size} B is not a whole number of {page_size} B pages", source
        )
    change_counter, page_count = struct.unpack(">II", header[24:32])
    (valid_for,) = struct.unpack(">I", header[92:96])
    wal = db.with_name(db.name + "-wal")
    wal_empty = not wal.exists() or wal.stat().st_size == 0
    # Without a WAL to finish a checkpoint from, the file must hold every page it says it has.
    if wal_empty and valid_for == change_counter and page_count * page_size > size:
        raise _corrupt(db, f"truncated: {size} B of {page_count * page_size} B", source)


def _ro_connect(db: Path) -> sqlite3.Connection:
    return sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True, timeout=BUSY_TIMEOUT)


def inspect(db: Path, known_version: int, *, verify: bool = True, source: str | None = None) -> int:
    """The schema version of an existing database, read without writing to it.

    ``source`` ("the archive a.tar.gz"): the database is a copy being brought in from there,
    so errors name it and say the memory was not changed, instead of advising about ``db``.
    """
    check_header(db, source)
    try:
        conn = _ro_connect(db)
        try:
            if verify:
                problems = [r[0] for r in conn.execute("PRAGMA quick_check(5)")]
                if problems != ["ok"]:
                    raise _corrupt(db, "; ".join(problems), source)
            version = int(conn.execute("PRAGMA user_version").fetchone()[0])
            app_id = int(conn.execute("PRAGMA application_id").fetchone()[0])
            tables = int(conn.execute("SELECT count(*) FROM sqlite_schema").fetchone()[0])
        finally:
            conn.close()
    except sqlite3.DatabaseError as e:
        if getattr(e, "sqlite_errorname", "") in _CORRUPT_CODES:
            raise _corrupt(db, str(e), source) from e
        where = db if source is None else f"the database in {source}"
        raise MemoryStoreError(f"cannot read {where}: {e}") from e
    if app_id != APPLICATION_ID and (app_id != 0 or version != 0 or tables != 0):
        if source is not None:
            raise NotAMemoryError(
                f"the database in {source} is not a pga memory (application_id "
                f"{app_id:#x}); the memory was not changed"
            )
        raise NotAMemoryError(
            f"{db} is an SQLite database but not a pga memory (application_id {app_id:#x}); "
            "point --memory / PGA_MEMORY at a pga memory directory"
        )
    if version > known_version:
        if source is not None:
            raise MemoryVersionError(
                f"the database in {source} has schema version {version}; this pga knows up "
                f"to {known_version}: upgrade pga to bring it in (the memory was not changed)"
            )
        raise MemoryVersionError(
            f"the memory at {db} has schema version {version}, but this pga knows versions up "
            f"to {known_version}. It has not been changed: upgrade pga to use it."
        )
    return version


def connect(db: Path) -> sqlite3.Connection:
    """A read-write connection: WAL, foreign keys on, ``synchronous`` as above, autocommit off
    in Python's sense (transactions are begun explicitly by :class:`Transactions`)."""
    conn = sqlite3.connect(db, timeout=BUSY_TIMEOUT, isolation_level=None, check_same_thread=False)
    try:
        conn.execute("PRAGMA foreign_keys = ON")
        mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()[0]
        if str(mode).lower() != "wal":
            raise MemoryStoreError(f"could not put {db} in WAL mode (got {mode!r})")
        conn.execute(f"PRAGMA synchronous = {SYNCHRONOUS}")
    except BaseException:
        conn.close()
        raise
    return conn


def migrate(conn: sqlite3.Connection, migrations: Sequence[Migration], db: Path) -> int:
    """Apply every migration newer than the database, each in its own transaction."""
    version = int(conn.execute("PRAGMA user_version").fetchone()[0])
    for m in migrations[version:]:
        if m.foreign_keys_off:
            conn.execute("PRAGMA foreign_keys = OFF")
        try:
            conn.execute("BEGIN IMMEDIATE")
            try:
                current = int(conn.execute("PRAGMA user_version").fetchone()[0])
                if current < m.version:  # another process may have migrated meanwhile
                    for statement in m.statements:
                        conn.execute(statement)
                    if m.apply is not None:
                        m.apply(conn)
                    if m.foreign_keys_off and conn.execute("PRAGMA foreign_key_check").fetchall():
                        raise MemoryStoreError("foreign_key_check fails after the migration")
                    conn.execute(f"PRAGMA user_version = {int(m.version)}")
                conn.execute("COMMIT")
            except BaseException as e:
                conn.execute("ROLLBACK")
                if isinstance(e, Exception):
                    raise MemoryStoreError(
                        f"migrating {db} to schema version {m.version} ({m.description}) "
                        f"failed: {e}. The database is unchanged at version {m.version - 1}."
                    ) from e
                raise
        finally:
            if m.foreign_keys_off:
                conn.execute("PRAGMA foreign_keys = ON")
        log.info("memory %s migrated to schema version %d: %s", db, m.version, m.description)
        version = m.version
    return version


def create_database(db: Path, migrations: Sequence[Migration]) -> None:
    """Build a fully migrated database under a temporary name, then link it into place."""
    make_dirs(db.parent)
    tmp = db.with_name(f"{NEW_DB_PREFIX}{uuid.uuid4().hex}.sqlite3")
    conn = sqlite3.connect(tmp, isolation_level=None)
    try:
        conn.execute("PRAGMA foreign_keys = ON")
        conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        migrate(conn, migrations, db)
        conn.execute("INSERT INTO meta(key, value) VALUES ('created', ?)", (repr(time.time()),))
        conn.execute("PRAGMA journal_mode = WAL")
    finally:
        conn.close()
    try:
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        try:
            os.link(tmp, db)  # fails if another process created the memory first: keep theirs
        except FileExistsError:
            pass
        except OSError:  # a file system without hard links
            if not db.exists():
                os.rename(tmp, db)
    finally:
        for leftover in (tmp, tmp.with_name(tmp.name + "-wal"), tmp.with_name(tmp.name + "-shm")):
            leftover.unlink(missing_ok=True)
    fsync_dir(db.parent)


def backup_database(conn: sqlite3.Connection, dest: Path) -> None:
    """A consistent copy of the database through SQLite's online backup API."""
    make_dirs(dest.parent)
    tmp = dest.with_name(f".tmp-{uuid.uuid4().hex}-{dest.name}")
    target = sqlite3.connect(tmp)
    try:
        conn.backup(target)
        target.execute("PRAGMA journal_mode = DELETE")
    finally:
        target.close()
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, dest)
    fsync_dir(dest.parent)


def pre_migration_backup(conn: sqlite3.Connection, db: Path, version: int) -> Path:
    """Copy the database aside before migrating it (``backups/memory-v<N>-<time>.sqlite3``)."""
    stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime())
    dest = db.parent / BACKUP_DIR / f"memory-v{version}-{stamp}.sqlite3"
    backup_database(conn, dest)
    return dest


@dataclass
class _Frame:
    written: list[str] = field(default_factory=list)
    doomed: list[str] = field(default_factory=list)


class Transactions:
    """``with tx() as conn:`` — one ``BEGIN IMMEDIATE … COMMIT``; nested uses become savepoints.

    Blob files written inside are deleted again if the transaction rolls back; files of deleted
    rows (:meth:`delete_after_commit`) are unlinked only after the outermost commit.
    """

    def __init__(self, conn: sqlite3.Connection, blobs: BlobStore) -> None:
        self.conn = conn
        self.blobs = blobs
        self.lock = threading.RLock()
        self._frames: list[_Frame] = []

    @property
    def active(self) -> bool:
        return bool(self._frames)

    def wrote(self, rel: str) -> None:
        self._frames[-1].written.append(rel)

    def delete_after_commit(self, rels: Sequence[str]) -> None:
        self._frames[-1].doomed.extend(rels)

    @contextmanager
    def __call__(self) -> Iterator[sqlite3.Connection]:
        with self.lock:
            depth = len(self._frames)
            savepoint = f"sp{depth}"
            self.conn.execute("BEGIN IMMEDIATE" if depth == 0 else f"SAVEPOINT {savepoint}")
            frame = _Frame()
            self._frames.append(frame)
            try:
                yield self.conn
            except BaseException:
                self._frames.pop()
                if depth == 0:
                    if self.conn.in_transaction:
                        self.conn.execute("ROLLBACK")
                else:
                    self.conn.execute(f"ROLLBACK TO {savepoint}")
                    self.conn.execute(f"RELEASE {savepoint}")
                self.blobs.delete(frame.written)
                raise
            self._frames.pop()
            if depth:
                self.conn.execute(f"RELEASE {savepoint}")
                self._frames[-1].written.extend(frame.written)
                self._frames[-1].doomed.extend(frame.doomed)
                return
            try:
                self.conn.execute("COMMIT")
            except BaseException:
                if self.conn.in_transaction:
                    self.conn.execute("ROLLBACK")
                self.blobs.delete(frame.written)
                raise
            self.blobs.delete(frame.doomed)
