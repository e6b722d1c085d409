"""Bringing a memory in from a backup directory or an exported archive.

Both go through a private staging directory beside the target: the copy is opened there
(migrated if it is older), checked, closed, and only then renamed into place. An existing
memory is never deleted: with ``overwrite`` it is renamed to ``<dir>.replaced-<time>``.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import sqlite3
import tarfile
import time
import uuid
from pathlib import Path, PurePosixPath

from memory.blobs import fsync_dir, make_dirs
from memory.db import backup_database, inspect
from memory.errors import MemoryCorruptError, MemoryExistsError, MemoryVersionError
from memory.maintenance import (
    ARCHIVE_FORMAT,
    ARCHIVE_FORMAT_VERSION,
    ARCHIVE_ROOT,
    MANIFEST,
    referenced_blobs,
)
from memory.paths import BLOB_DIR, DB_NAME

log = logging.getLogger(__name__)


def refuse_existing(target: Path, overwrite: bool) -> None:
    if overwrite or not target.exists():
        return
    if not target.is_dir() or any(target.iterdir()):
        raise MemoryExistsError(
            f"a memory (or other files) already exists at {target}; pass overwrite=True "
            "(--force) to move it aside to <dir>.replaced-<time> and bring this one in"
        )


def staging_dir(target: Path, what: str) -> Path:
    make_dirs(target.parent)
    return target.with_name(f".{target.name}.{what}-{uuid.uuid4().hex}")


def copy_backup(src: Path, staging: Path, known_version: int) -> None:
    """Copy a backup directory (or any closed memory directory) into ``staging``."""
    db = src / DB_NAME
    if not db.is_file():
        raise MemoryCorruptError(f"{src} holds no {DB_NAME}: not a memory backup")
    inspect(db, known_version)
    source = sqlite3.connect(f"{db.resolve().as_uri()}?mode=ro", uri=True)
    try:
        backup_database(source, staging / DB_NAME)
        refs = referenced_blobs(source)
    finally:
        source.close()
    for _what, _ident, rel in refs:
        pure = PurePosixPath(rel)
        if pure.is_absolute() or ".." in pure.parts or pure.parts[0] != BLOB_DIR:
            raise MemoryCorruptError(f"the backup refers to a file outside {BLOB_DIR}/: {rel!r}")
        from_path = src.joinpath(*pure.parts)
        if not from_path.is_file():
            raise MemoryCorruptError(f"the backup at {src} lacks {rel}")
        out = staging.joinpath(*pure.parts)
        make_dirs(out.parent)
        shutil.copyfile(from_path, out)


def extract_archive(archive: Path, staging: Path, known_version: int) -> Path:
    """Unpack an exported archive into ``staging``; returns the memory directory inside."""
    try:
        tar = tarfile.open(archive, "r:*")  # noqa: SIM115 (closed by the with below)
    except (tarfile.TarError, OSError) as e:
        raise MemoryCorruptError(f"{archive} is not a readable memory archive: {e}") from e
    with tar:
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
            raw = tar.extractfile(f"{ARCHIVE_ROOT}/{MANIFEST}")
        except KeyError:
            raw = None
        if raw is None:
            raise MemoryCorruptError(f"{archive} has no {ARCHIVE_ROOT}/{MANIFEST}")
        manifest = json.loads(raw.read())
        if manifest.get("format") != ARCHIVE_FORMAT:
            raise MemoryCorruptError(f"{archive} is not a pga memory archive")
        if int(manifest.get("format_version", 0)) > ARCHIVE_FORMAT_VERSION:
            raise MemoryVersionError(f"{archive} is a newer archive format; upgrade pga")
        if int(manifest.get("schema_version", 0)) > known_version:
            raise MemoryVersionError(
                f"{archive} holds schema version {manifest['schema_version']}; this pga knows "
                f"up to {known_version}: upgrade pga to import it"
            )
        make_dirs(staging)
        tar.extractall(staging, filter="data")
    root = staging / ARCHIVE_ROOT
    (root / MANIFEST).unlink(missing_ok=True)
    return root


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
