"""Bringing a memory in from a backup directory or an exported archive.

Both go through a private staging directory beside the target: the copy is opened there
(migrated if it is older), checked, closed, and only then renamed into place. An existing
memory is never deleted: with ``overwrite`` it is renamed to ``<dir>.replaced-<time>``.
"""

from __future__ import annotations

import gzip
import json
import logging
import lzma
import os
import shutil
import sqlite3
import tarfile
import time
import uuid
import zlib
from pathlib import Path, PurePosixPath

from memory.blobs import fsync_dir, make_dirs
from memory.db import backup_database, inspect
from memory.errors import (
    MemoryCorruptError,
    MemoryExistsError,
    MemoryStoreError,
    MemoryVersionError,
)
from memory.maintenance import (
    ARCHIVE_FORMAT,
    ARCHIVE_FORMAT_VERSION,
    ARCHIVE_ROOT,
    MANIFEST,
    referenced_blobs,
)
from memory.paths import BLOB_DIR, DB_NAME

log = logging.getLogger(__name__)

#: What reading a truncated or corrupt (compressed) tar raises, besides ``TarError``.
_DAMAGED_ARCHIVE = (tarfile.TarError, EOFError, zlib.error, gzip.BadGzipFile, lzma.LZMAError)
#: A manifest is a few hundred bytes; one of more is not pga's (a 1.5 MB archive held 1.5 GB
#: of it, all read into memory before the JSON parser saw it).
MAX_MANIFEST_BYTES = 1 << 20


def refuse_existing(target: Path, overwrite: bool) -> None:
    if overwrite or not target.exists():
        return
    if not target.is_dir() or any(target.iterdir()):
        raise MemoryExistsError(
            f"a memory (or other files) already exists at {target}; nothing was changed. "
            "--force (overwrite=True) moves it aside to <dir>.replaced-<time>"
        )


def check_archive_source(archive: Path) -> None:
    """Refuse, before anything else, an archive that is missing, unreadable or not a tar."""
    if not archive.exists():
        raise MemoryStoreError(f"no such archive: {archive}")
    if archive.is_dir():
        raise MemoryStoreError(
            f"{archive} is a folder, not an archive (`pga memory restore` brings in a backup "
            "folder)"
        )
    try:
        with tarfile.open(archive, "r:*"):
            pass
    except _DAMAGED_ARCHIVE:  # a few bytes of gzip: a bare EOFError
        raise MemoryCorruptError(f"{archive} is not a pga memory archive (.tar.gz)") from None
    except OSError as e:
        raise MemoryStoreError(f"cannot read {archive}: {e.strerror or e}") from None


def check_backup_source(src: Path) -> None:
    """Refuse, before anything else, a backup folder that is missing or holds no database."""
    if not src.is_dir():
        raise MemoryStoreError(f"no such backup folder: {src}")
    if not (src / DB_NAME).is_file():
        raise MemoryCorruptError(f"{src} holds no {DB_NAME}: not a memory backup")


def staging_dir(target: Path, what: str) -> Path:
    make_dirs(target.parent)
    return target.with_name(f".{target.name}.{what}-{uuid.uuid4().hex}")


def copy_backup(src: Path, staging: Path, known_version: int) -> None:
    """Copy a backup directory (or any closed memory directory) into ``staging``; the caller
    has checked it first (``check_backup_source``)."""
    db = src / DB_NAME
    inspect(db, known_version, source=f"the backup {src}")
    source = sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True)
    try:
        backup_database(source, staging / DB_NAME)
        refs = referenced_blobs(source)
    finally:
        source.close()
    for _what, _ident, rel in refs:
        pure = PurePosixPath(rel)
        if (
            pure.is_absolute()
            or ".." in pure.parts
            or len(pure.parts) < 2  # "" and "." have no parts, "blobs" is the folder itself
            or pure.parts[0] != BLOB_DIR
        ):
            raise MemoryCorruptError(f"the backup refers to a file outside {BLOB_DIR}/: {rel!r}")
        from_path = src.joinpath(*pure.parts)
        # a link would copy whatever it points at (/etc/passwd) into the memory
        steps = (src.joinpath(*pure.parts[: i + 1]) for i in range(len(pure.parts)))
        link = next((p for p in steps if p.is_symlink()), None)
        if link is not None:
            raise MemoryCorruptError(
                f"the backup at {src} has a link where a file belongs: {link}; nothing was changed"
            )
        if not from_path.is_file():
            raise MemoryCorruptError(f"the backup at {src} lacks {rel}")
        out = staging.joinpath(*pure.parts)
        make_dirs(out.parent)
        shutil.copyfile(from_path, out)


def extract_archive(archive: Path, staging: Path, known_version: int) -> Path:
    """Unpack an exported archive into ``staging``; returns the memory directory inside. The
    caller has checked it first (``check_archive_source``)."""
    try:
        with tarfile.open(archive, "r:*") as tar:
            _unpack(tar, archive, staging, known_version)
    except _DAMAGED_ARCHIVE as e:
        raise MemoryCorruptError(
            f"{archive} is damaged (truncated or corrupt: {e}); the memory was not changed"
        ) from None
    root = staging / ARCHIVE_ROOT
    (root / MANIFEST).unlink(missing_ok=True)
    return root


def _unpack(tar: tarfile.TarFile, archive: Path, staging: Path, known_version: int) -> None:
    """Check the members and the manifest, then extract into ``staging``."""
    members = tar.getmembers()
    for m in members:
        pure = PurePosixPath(m.name)
        if (
            pure.is_absolute()
            or ".." in pure.parts
            or not pure.parts
            or pure.parts[0] != ARCHIVE_ROOT
            or not (m.isfile() or m.isdir())
        ):
            raise MemoryCorruptError(f"{archive} has an unexpected member {m.name!r}")
    try:
        info = tar.getmember(f"{ARCHIVE_ROOT}/{MANIFEST}")
        raw = tar.extractfile(info)
    except KeyError:
        raw = None
    if raw is None:
        raise MemoryCorruptError(f"{archive} has no {ARCHIVE_ROOT}/{MANIFEST}")
    if info.size > MAX_MANIFEST_BYTES:
        raise MemoryCorruptError(
            f"{archive} is not a pga memory archive: its {MANIFEST} is {info.size} bytes"
        )
    try:
        manifest = json.loads(raw.read())
        if not isinstance(manifest, dict) or manifest.get("format") != ARCHIVE_FORMAT:
            raise ValueError("not a pga memory manifest")
        format_version = int(manifest.get("format_version", 0))
        schema_version = int(manifest.get("schema_version", 0))
    except (ValueError, TypeError, OverflowError, RecursionError) as e:  # JSONDecodeError and
        # UnicodeDecodeError too; OverflowError: a version of Infinity; RecursionError: "[[[…"
        raise MemoryCorruptError(
            f"{archive} is not a pga memory archive: its {MANIFEST} is damaged ({e})"
        ) from None
    if format_version > ARCHIVE_FORMAT_VERSION:
        raise MemoryVersionError(f"{archive} is a newer archive format; upgrade pga")
    if schema_version > known_version:
        raise MemoryVersionError(
            f"{archive} holds schema version {schema_version}; this pga knows "
            f"up to {known_version}: upgrade pga to import it"
        )
    db = next((m for m in members if m.name == f"{ARCHIVE_ROOT}/{DB_NAME}"), None)
    if db is None or not db.isfile():
        raise MemoryCorruptError(
            f"{archive} is not a memory archive: it has no database; the memory was not changed"
        )
    make_dirs(staging)
    unpacked = sum(m.size for m in members if m.isfile())
    free = shutil.disk_usage(staging).free
    if unpacked > free:
        raise MemoryStoreError(
            f"{archive} unpacks to {unpacked / 1e9:.1f} GB and only {free / 1e9:.1f} GB are free "
            f"beside {staging.parent}; the memory was not changed"
        )
    tar.extractall(staging, filter="data")


def swap_in(staging: Path, target: Path, overwrite: bool) -> Path | None:
    """Rename ``staging`` to ``target``; an existing ``target`` is renamed aside, never deleted."""
    replaced: Path | None = None
    if target.exists():
        if target.is_dir() and not any(target.iterdir()):
            target.rmdir()
        else:
            refuse_existing(target, overwrite)
            stamp = time.strftime("%Y%m%dT%H%M%S", time.gmtime())
            replaced = target.with_name(f"{target.name}.replaced-{stamp}-{uuid.uuid4().hex[:6]}")
            os.rename(target, replaced)
            log.warning("the memory at %s was moved to %s", target, replaced)
    os.rename(staging, target)
    fsync_dir(target.parent)
    return replaced
