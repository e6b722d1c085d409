"""Checking, counting, sweeping and copying a memory."""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import sqlite3
import tarfile
import time
import uuid
from pathlib import Path

import numpy as np

from memory.base import Base
from memory.blobs import TMP_PREFIX, fsync_dir, make_dirs
from memory.db import backup_database
from memory.errors import MemoryExistsError, MemoryStoreError
from memory.paths import DB_NAME, NEW_DB_PREFIX
from memory.records import IMAGE_KINDS, LABEL_SOURCES, MODEL_KINDS, MemoryStats, ObjectStats

#: ``format`` of the manifest at the top of an exported archive.
ARCHIVE_FORMAT = "pga-memory"
ARCHIVE_FORMAT_VERSION = 1
#: Name of the top directory inside an exported archive.
ARCHIVE_ROOT = "pga-memory"
MANIFEST = "manifest.json"
#: Names ``export`` writes (lower case): gzip-compressed, or a plain tar.
ARCHIVE_SUFFIXES = (".tar.gz", ".tgz", ".tar")
#: Orphan files younger than this may belong to a transaction still in flight elsewhere [s].
GC_MIN_AGE = 3600.0
#: A backup retries when a concurrent change in another process deleted a file under it.
_BACKUP_ATTEMPTS = 3

log = logging.getLogger(__name__)

_REFERENCES = (
    "SELECT 'image', id, path FROM images"
    " UNION ALL SELECT 'embedding file', id, path FROM embeddings"
    " UNION ALL SELECT 'node crop', id, crop FROM nodes WHERE crop IS NOT NULL"
    " UNION ALL SELECT 'model', id, path FROM models"
)


def _images_of(kind: str) -> str:
    """SQL: how many images of ``kind`` show object ``o`` (by ``images.object`` or a label)."""
    return (
        f"(SELECT count(*) FROM images i WHERE i.kind = '{kind}' AND (i.object = o.id"
        " OR EXISTS (SELECT 1 FROM nodes n WHERE n.image = i.id AND n.label = o.id)))"
    )


def referenced_blobs(conn: sqlite3.Connection) -> list[tuple[str, int, str]]:
    """(what, row id, relative path) of every file the database refers to (of a database of
    an older schema too: a backup being restored)."""
    sql = _REFERENCES
    has_voices = conn.execute(
        "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'voice_profiles'"
    ).fetchone()
    if has_voices:
        sql += (
            " UNION ALL SELECT 'voice profile', user, path FROM voice_profiles"
            " UNION ALL SELECT 'voice profile', user, denoised_path FROM voice_profiles"
            " WHERE denoised_path IS NOT NULL"
        )
    return [(str(r[0]), int(r[1]), str(r[2])) for r in conn.execute(sql)]


def _refuse_parent(dest: Path, what: str) -> None:
    """A missing parent is refused, not made: a typo (or an unmounted disk) must not grow a
    new folder tree."""
    if not dest.parent.exists():
        raise MemoryStoreError(f"no such folder: {dest.parent} (for the {what} {dest})")
    if not dest.parent.is_dir():
        raise MemoryStoreError(f"cannot write the {what} to {dest}: {dest.parent} is not a folder")


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class MaintenanceMixin(Base):
    def check(self) -> list[str]:
        """Problems found, as sentences; an empty list means the memory is sound.

        Runs ``PRAGMA integrity_check`` and ``foreign_key_check``, and checks that every file a
        row refers to exists and that each embedding file has the shape its rows expect.
        """
        problems: list[str] = []
        with self._read() as conn:
            rows = [str(r[0]) for r in conn.execute("PRAGMA integrity_check(100)")]
            if rows != ["ok"]:
                problems += [f"integrity: {r}" for r in rows]
            for table, rowid, parent, _fk in conn.execute("PRAGMA foreign_key_check"):
                problems.append(
                    f"foreign key: {table} row {rowid} refers to a missing {parent} row"
                )
            refs = referenced_blobs(conn)
            embeddings = conn.execute(
                "SELECT e.id, e.path, e.rows, e.dim, max(n.row),"
                " sum(n.id IS NOT NULL AND n.encoder_id IS NOT e.encoder_id),"
                " sum(n.id IS NOT NULL AND n.image IS NOT e.image)"
                " FROM embeddings e LEFT JOIN nodes n ON n.embedding = e.id GROUP BY e.id"
            ).fetchall()
            for emb_id, a_rows, a_image, b_rows, b_image, b_aligned in conn.execute(
                "SELECT a.id, a.rows, a.image, b.rows, b.image, b.aligned_to FROM embeddings a"
                " JOIN embeddings b ON b.id = a.aligned_to"
            ):  # aligned files: row r is the node of row r of the file they are aligned to
                if a_rows != b_rows or a_image != b_image or b_aligned is not None:
                    problems.append(
                        f"embedding file {emb_id}: rows or image differ from the file it is"
                        " aligned to"
                    )
        missing = [(w, i, rel) for w, i, rel in refs if not self._blobs.exists(rel)]
        if missing:  # another process may have deleted rows (then files) since we read them
            with self._read() as conn:
                still = set(referenced_blobs(conn))
            problems += [
                f"missing file: {rel} ({w} {i})" for w, i, rel in missing if (w, i, rel) in still
            ]
        problems += self._voice_file_problems(refs)
        for emb_id, rel, n_rows, dim, max_row, other_encoder, other_image in embeddings:
            if other_encoder:
                problems.append(f"embedding file {emb_id}: nodes with another encoder_id")
            if other_image:
                problems.append(f"embedding file {emb_id}: nodes of another image")
            if not self._blobs.exists(rel):
                continue
            try:
                m = np.load(self._blobs.abspath(rel), mmap_mode="r", allow_pickle=False)
            except (OSError, ValueError) as e:
                problems.append(f"unreadable embedding file: {rel}: {e}")
                continue
            if m.dtype != np.float32 or m.shape != (n_rows, dim):
                problems.append(
                    f"embedding file {rel} is {m.dtype} {m.shape}, "
                    f"expected float32 ({n_rows}, {dim})"
                )
            elif max_row is not None and max_row >= n_rows:
                problems.append(
                    f"embedding file {rel} has {n_rows} rows; a node uses row {max_row}"
                )
        return problems

    def _voice_file_problems(self, refs: list[tuple[str, int, str]]) -> list[str]:
        """Voice profile files that are there but empty or unreadable. Whether one is a valid
        adaptation is the recogniser's to say (``agent.voice.adapt.check_mllr``)."""
        problems: list[str] = []
        for what, user, rel in refs:
            if what != "voice profile" or not self._blobs.exists(rel):
                continue  # a missing one is reported above
            try:
                with open(self._blobs.abspath(rel), "rb") as f:
                    empty = not f.read(1)
            except OSError as e:
                problems.append(f"unreadable voice profile file: {rel} (user {user}): {e}")
                continue
            if empty:
                problems.append(f"damaged voice profile file: {rel} (user {user}) is empty")
        return problems

    def stats(self) -> MemoryStats:
        """Counts: images per kind, labelled nodes per source, models; per object its taught and
        view images and its labelled nodes per source."""
        with self._read() as conn:

            def count(sql: str) -> int:
                return int(conn.execute(sql).fetchone()[0])

            def grouped(sql: str, keys: tuple[str, ...]) -> dict[str, int]:
                found = {str(k): int(v) for k, v in conn.execute(sql)}
                return {k: found.get(k, 0) for k in keys}

            per_label: dict[int, dict[str, int]] = {}
            for label, source, n in conn.execute(
                "SELECT label, label_source, count(*) FROM nodes WHERE label IS NOT NULL"
                " GROUP BY label, label_source"
            ):
                per_label.setdefault(int(label), dict.fromkeys(LABEL_SOURCES, 0))[source] = int(n)
            per_object = tuple(
                ObjectStats(
                    object_id=int(r[0]),
                    owner=int(r[1]),
                    name=str(r[2]),
                    taught_images=int(r[3]),
                    view_images=int(r[4]),
                    nodes=per_label.get(int(r[0]), dict.fromkeys(LABEL_SOURCES, 0)),
                )
                for r in conn.execute(
                    f"SELECT o.id, o.owner, o.name, {_images_of('taught')}, {_images_of('view')}"
                    " FROM objects o ORDER BY o.id"
                )
            )
            return MemoryStats(
                users=count("SELECT count(*) FROM users"),
                objects=count("SELECT count(*) FROM objects"),
                images=grouped("SELECT kind, count(*) FROM images GROUP BY kind", IMAGE_KINDS),
                nodes=count("SELECT count(*) FROM nodes"),
                labelled_nodes=grouped(
                    "SELECT label_source, count(*) FROM nodes WHERE label IS NOT NULL"
                    " GROUP BY label_source",
                    LABEL_SOURCES,
                ),
                models=grouped("SELECT kind, count(*) FROM models GROUP BY kind", MODEL_KINDS),
                stale_models=count("SELECT count(*) FROM models WHERE stale = 1"),
                unfinished_teaches=count(
                    "SELECT count(*) FROM teach_sessions WHERE state NOT IN ('done', 'rolled_back')"
                ),
                per_object=per_object,
            )

    def collect_garbage(self, min_age: float = GC_MIN_AGE) -> list[str]:
        """Delete files no row refers to (left by crashes), if older than ``min_age`` [s].

        Returns their paths relative to the memory directory.
        """
        cutoff = time.time() - min_age
        with self._read() as conn:
            referenced = {rel for _what, _id, rel in referenced_blobs(conn)}
            removed: list[str] = []
            candidates = list(self._blobs.files())
            candidates += [(p.name, p) for p in self.root.glob(f"{NEW_DB_PREFIX}*") if p.is_file()]
            for rel, path in candidates:
                if rel in referenced:
                    continue
                try:
                    if path.stat().st_mtime > cutoff:
                        continue
                    path.unlink()
                except FileNotFoundError:
                    continue
                removed.append(rel)
        return sorted(removed)

    def backup(self, dest: str | os.PathLike[str]) -> Path:
        """Copy the memory to the new directory ``dest``: the database through SQLite's backup
        API (consistent while the memory is in use) and every file it refers to.

        ``dest`` must not exist or be empty, and its parent folder must exist; the result
        opens with ``Memory.open(dest)``.
        """
        target = Path(dest).expanduser()
        if target.exists() and (not target.is_dir() or any(target.iterdir())):
            raise MemoryExistsError(f"{target} exists and is not an empty directory")
        if self._tx.active:
            raise MemoryStoreError("backup() cannot run inside a transaction")
        _refuse_parent(target, "backup")
        try:
            return self._backup_into(target)
        except MemoryStoreError:
            raise
        except OSError as e:  # staging is gone already; nothing else was written
            raise MemoryStoreError(
                f"cannot write the backup to {target}: {e.strerror or e}"
            ) from None

    def _backup_into(self, target: Path) -> Path:
        """:meth:`backup` into ``target``, whose parent exists; OS errors as they come."""
        for attempt in range(_BACKUP_ATTEMPTS):
            staging = target.with_name(f".{target.name}.backup-{uuid.uuid4().hex}")
            try:
                if self._snapshot_into(staging):
                    if target.exists():
                        target.rmdir()
                    os.rename(staging, target)
                    fsync_dir(target.parent)
                    return target
            finally:
                shutil.rmtree(staging, ignore_errors=True)
            log.info("backup attempt %d: files vanished under a concurrent change", attempt + 1)
        raise MemoryStoreError(
            f"cannot back up {self.root}: files it refers to are missing; run `pga memory check`"
        )

    def _snapshot_into(self, staging: Path) -> bool:
        """Database snapshot + its files into ``staging``; False if a file was missing."""
        with self._read() as conn:
            backup_database(conn, staging / DB_NAME)
            snap = sqlite3.connect(staging / DB_NAME)
            try:
                refs = referenced_blobs(snap)
            finally:
                snap.close()
            for _what, _ident, rel in refs:
                out = staging / rel
                make_dirs(out.parent)
                try:
                    shutil.copyfile(self._blobs.abspath(rel), out)
                except FileNotFoundError:
                    return False
                _fsync_file(out)
        return True

    def export(self, path: str | os.PathLike[str], *, overwrite: bool = False) -> Path:
        """Write the whole memory as one tar archive: ``.tar.gz``/``.tgz`` compressed, ``.tar``
        not; other names are refused, as is a parent folder that does not exist.

        The archive holds ``pga-memory/manifest.json``, ``pga-memory/memory.sqlite3`` and
        ``pga-memory/blobs/...``; ``Memory.import_`` reads it back.
        """
        out = Path(path).expanduser()
        if not out.name.lower().endswith(ARCHIVE_SUFFIXES):  # a .zip that is a tar misleads
            raise MemoryStoreError(
                f"cannot export to {out}: a memory archive is named .tar.gz (or .tgz; .tar "
                "for no compression)"
            )
        if out.exists() and not overwrite:
            raise MemoryExistsError(f"{out} exists; choose another name or pass overwrite=True")
        _refuse_parent(out, "export")
        staging = out.with_name(f".{out.name}.export-{uuid.uuid4().hex}")
        tmp_archive = out.with_name(f"{TMP_PREFIX}{uuid.uuid4().hex}-{out.name}")
        try:
            staging.mkdir()
            self._write_archive(staging, tmp_archive)
            os.replace(tmp_archive, out)
            fsync_dir(out.parent)
        except MemoryStoreError:
            raise
        except OSError as e:
            raise MemoryStoreError(f"cannot write the export to {out}: {e.strerror or e}") from None
        finally:
            with contextlib.suppress(OSError):  # cleaning up must not hide the first error
                tmp_archive.unlink(missing_ok=True)
            shutil.rmtree(staging, ignore_errors=True)
        return out

    def _write_archive(self, staging: Path, tmp_archive: Path) -> None:
        """Snapshot into ``staging`` and tar it (with its manifest) to ``tmp_archive``."""
        snapshot = self._backup_into(staging / ARCHIVE_ROOT)
        stats = self.stats()
        manifest = {
            "format": ARCHIVE_FORMAT,
            "format_version": ARCHIVE_FORMAT_VERSION,
            "schema_version": self.schema_version,
            "exported": time.time(),
            "source": str(self.root),
            "counts": {
                "users": stats.users,
                "objects": stats.objects,
                "images": sum(stats.images.values()),
                "nodes": stats.nodes,
                "models": sum(stats.models.values()),
            },
        }
        (snapshot / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
        gz = tmp_archive.name.lower().endswith((".tar.gz", ".tgz"))
        with tarfile.open(tmp_archive, "w:gz" if gz else "w") as tar:
            tar.add(snapshot / MANIFEST, f"{ARCHIVE_ROOT}/{MANIFEST}")
            tar.add(snapshot / DB_NAME, f"{ARCHIVE_ROOT}/{DB_NAME}")
            for rel in sorted(
                p.relative_to(snapshot).as_posix()
                for p in snapshot.rglob("*")
                if p.is_file() and p.name not in (MANIFEST, DB_NAME)
            ):
                tar.add(snapshot / rel, f"{ARCHIVE_ROOT}/{rel}")
        _fsync_file(tmp_archive)

    @property
    def schema_version(self) -> int:
        with self._read() as conn:
            return int(conn.execute("PRAGMA user_version").fetchone()[0])
