"""The migration mechanism, run on the v1 fixture with a throwaway next migration, the real
v2 (aligned embedding files), and newer databases refused."""

from __future__ import annotations

import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from memory import Memory, MemoryStoreError, MemoryVersionError, Migration
from memory.paths import BACKUP_DIR, DB_NAME
from memory.schema import MIGRATIONS, check_migrations

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "memory_v1"
NEXT = len(MIGRATIONS) + 1  # the version a throwaway test migration takes


def _colour_from_name(conn: sqlite3.Connection) -> None:
    conn.execute("UPDATE objects SET colour = 'brown' WHERE name_key = 'wallet'")


V2 = Migration(
    NEXT,
    "objects get a colour (throwaway test migration)",
    (
        "ALTER TABLE objects ADD COLUMN colour TEXT",
        "CREATE INDEX objects_colour ON objects(colour)",
    ),
    apply=_colour_from_name,
)


@pytest.fixture
def v1(tmp_path: Path) -> Path:
    dest = tmp_path / "memory"
    shutil.copytree(FIXTURE, dest)
    return dest


def _version(db: Path) -> int:
    conn = sqlite3.connect(db)
    try:
        return int(conn.execute("PRAGMA user_version").fetchone()[0])
    finally:
        conn.close()


def test_the_fixture_migrates_to_the_next_version_and_keeps_its_data(v1: Path) -> None:
    with Memory.open(v1, migrations=(*MIGRATIONS, V2)) as mem:
        assert mem.schema_version == NEXT
        colours = dict(mem._conn.execute("SELECT name, colour FROM objects").fetchall())
        assert colours == {"wallet": "brown", "sleeping pills": None}
        assert [o.name for o in mem.list_objects()] == ["wallet", "sleeping pills"]
        assert len(mem.node_table()) == 8
        assert mem.check() == []
    backups = list((v1 / BACKUP_DIR).glob("memory-v1-*.sqlite3"))
    assert len(backups) == 1 and _version(backups[0]) == 1
    # Reopening with that code does not migrate again; older code now refuses the database.
    with Memory.open(v1, migrations=(*MIGRATIONS, V2)) as mem:
        assert mem.schema_version == NEXT
    with pytest.raises(MemoryVersionError):
        Memory.open(v1)


def test_a_failing_migration_changes_nothing(v1: Path) -> None:
    def boom(conn: sqlite3.Connection) -> None:
        raise RuntimeError("half way")

    broken = Migration(
        NEXT, "fails after its DDL", ("ALTER TABLE objects ADD COLUMN x",), apply=boom
    )
    with pytest.raises(MemoryStoreError, match=f"unchanged at version {NEXT - 1}"):
        Memory.open(v1, migrations=(*MIGRATIONS, broken))
    assert _version(v1 / DB_NAME) == NEXT - 1  # the real migrations before it did run
    with Memory.open(v1) as mem:
        columns = [r[1] for r in mem._conn.execute("PRAGMA table_info(objects)")]
        assert "x" not in columns
        assert mem.check() == []


def test_a_table_rebuild_migration_runs_with_foreign_keys_off(v1: Path) -> None:
    rebuild = Migration(
        NEXT,
        "rebuild users with a new column (SQLite's twelve-step procedure)",
        (
            "CREATE TABLE users_new (id INTEGER PRIMARY KEY, name TEXT NOT NULL,"
            " name_key TEXT NOT NULL UNIQUE, created REAL NOT NULL, locale TEXT)",
            "INSERT INTO users_new(id, name, name_key, created)"
            " SELECT id, name, name_key, created FROM users",
            "DROP TABLE users",
            "ALTER TABLE users_new RENAME TO users",
        ),
        foreign_keys_off=True,
    )
    with Memory.open(v1, migrations=(*MIGRATIONS, rebuild)) as mem:
        assert [u.name for u in mem.list_users()] == ["Anna"]
        assert mem._conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1
        assert mem.check() == []


def test_migrations_must_be_numbered_in_order() -> None:
    assert check_migrations(MIGRATIONS) == len(MIGRATIONS) == 4
    with pytest.raises(ValueError, match="numbered"):
        check_migrations((*MIGRATIONS, Migration(NEXT + 1, "gap", ("SELECT 1",))))
    with pytest.raises(ValueError, match="does nothing"):
        Migration(2, "empty")


def test_a_newer_database_is_refused_and_left_byte_for_byte(tmp_path: Path, digest) -> None:
    root = tmp_path / "future"
    with Memory.open(root) as mem:
        mem.ensure_user("Anna")
    conn = sqlite3.connect(root / DB_NAME)
    conn.execute("PRAGMA user_version = 7")
    conn.close()
    before = digest(root / DB_NAME)
    with pytest.raises(MemoryVersionError, match="version 7") as err:
        Memory.open(root)
    assert "upgrade pga" in str(err.value)
    assert digest(root / DB_NAME) == before
    assert not (root / BACKUP_DIR).exists()


def test_v2_gives_the_fixture_aligned_embedding_files(v1: Path) -> None:
    with Memory.open(v1) as mem:
        assert mem.schema_version == len(MIGRATIONS)
        columns = [r[1] for r in mem._conn.execute("PRAGMA table_info(embeddings)")]
        assert "aligned_to" in columns
        table = mem.node_table(aligned="side/v1")
        assert table.aligned_embeddings() is None  # the fixture's files have none yet
        todo = mem.missing_aligned("side/v1")
        assert todo and all(np.isfinite(b).all() for _, _, b in todo)
        for emb_id, _, boxes in todo:
            mem.add_aligned(emb_id, np.ones((len(boxes), 3), np.float32), "side/v1")
        side = mem.node_table(aligned="side/v1").aligned_embeddings()
        assert side is not None and side.shape == (8, 3)
        assert mem.missing_aligned("side/v1") == []
        assert mem.check() == []


def test_v3_gives_the_fixture_voice_profiles(v1: Path, tmp_path: Path) -> None:
    """The v1 fixture, migrated, keeps a voice profile through backup and restore."""
    with Memory.open(v1) as mem:
        assert mem.voice_profiles() == []
        anna = mem.list_users()[0]
        mem.set_voice_profile(anna.id, b"1\n3\n", {"recordings": 20})
        mem.backup(tmp_path / "copy")
    with Memory.open(tmp_path / "copy") as copy:
        (profile,) = copy.voice_profiles()
        assert profile.info == {"recordings": 20}
        path = copy.voice_profile_path(anna.id)
        assert path is not None and path.read_bytes() == b"1\n3\n"
        assert copy.check() == []


def test_v4_keeps_what_a_voice_profile_learns_through_backup(v1: Path, tmp_path: Path) -> None:
    """The v1 fixture, migrated, stores voice learning in the database, and a backup carries
    it."""
    import dataclasses

    with Memory.open(v1) as mem:
        assert mem.voice_learnings() == []
        anna = mem.list_users()[0]
        mem.update_voice_learning(
            anna.id, lambda r: dataclasses.replace(r, commands=3, statistics=b"\x01" * 64)
        )
        mem.backup(tmp_path / "copy")
    with Memory.open(tmp_path / "copy") as copy:
        (record,) = copy.voice_learnings()
        assert (record.user_id, record.commands, record.statistics) == (anna.id, 3, b"\x01" * 64)
        assert record.enabled and not record.from_enrolment
        assert copy.check() == []
        with pytest.raises(ValueError, match="bytes"):
            copy.update_voice_learning(anna.id, lambda r: dataclasses.replace(r, statistics=b""))
        assert copy.voice_learning(anna.id) == record, "a refused change changes nothing"
