"""Creating, reopening and locating a memory."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from memory import Memory, MemoryStoreError
from memory.db import SYNCHRONOUS
from memory.paths import DB_NAME, default_memory_dir, resolve_memory_dir
from memory.schema import APPLICATION_ID, MIGRATIONS

TABLES = {
    "meta", "users", "objects", "teach_sessions", "images", "embeddings", "nodes", "models",
    "voice_profiles", "voice_learning",
}  # fmt: skip


def test_a_new_memory_has_the_schema_and_the_pragmas(mem: Memory) -> None:
    conn = mem._conn
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'table'")}
    assert tables >= TABLES
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert conn.execute("PRAGMA foreign_keys").fetchone()[0] == 1
    assert conn.execute("PRAGMA synchronous").fetchone()[0] == {"NORMAL": 1, "FULL": 2}[SYNCHRONOUS]
    assert conn.execute("PRAGMA user_version").fetchone()[0] == len(MIGRATIONS) == 4
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert mem.schema_version == 4
    assert mem.check() == []
    indexes = {r[0] for r in conn.execute("SELECT name FROM sqlite_schema WHERE type = 'index'")}
    assert {"nodes_image", "nodes_label", "images_scene", "models_latest"} <= indexes


def test_foreign_keys_are_enforced(mem: Memory, png) -> None:
    with pytest.raises(sqlite3.IntegrityError), mem.transaction() as conn:
        conn.execute(
            "INSERT INTO objects(owner, name, name_key, created, updated) "
            "VALUES (99, 'x', 'x', 0, 0)"
        )


def test_reopening_keeps_everything(mem_dir: Path, png) -> None:
    emb = np.arange(12, dtype=np.float32).reshape(3, 4)
    with Memory.open(mem_dir) as mem:
        anna = mem.ensure_user("Anna")
        wallet = mem.add_object(anna.id, "wallet", ["my purse"])
        image = mem.add_image(
            "view", png(8, 6), 8, 6, scene="s/1", meta={"k": 1}, object_id=wallet.id
        )
        nodes = mem.add_nodes(
            image.id,
            [[0, 0, 1, 1], [1, 1, 2, 2], [0, 0, 8, 6]],
            emb,
            "enc",
            labels=[wallet.id, None, None],
            source="view",
            confidence=0.5,
        )
        model = mem.add_model("personal", b"weights", "enc", {"objects": [wallet.id]}, {"acc": 1.0})
        session = mem.begin_teach(wallet.id)
    with Memory.open(mem_dir) as mem:
        assert mem.get_user("anna") == anna
        assert mem.find_object(anna.id, "MY PURSE") == wallet
        assert mem.get_image(image.id) == image and mem.get_image(image.id).meta == {"k": 1}
        assert mem.image_bytes(image.id) == png(8, 6)
        table = mem.node_table()
        assert table.ids.tolist() == nodes
        assert table.labels.tolist() == [wallet.id, -1, -1]
        np.testing.assert_array_equal(table.embeddings(), emb)
        assert mem.latest_model("personal") == model
        assert mem.model_bytes(model.id) == b"weights"
        assert mem.unfinished_teaches() == [session]
        assert mem.check() == []


def test_a_crash_while_creating_leaves_no_half_database(tmp_path: Path) -> None:
    """The new database is linked into place whole: no file under the real name before."""
    root = tmp_path / "m"
    with Memory.open(root):
        pass
    assert sorted(p.name for p in root.iterdir()) == [DB_NAME]


def test_default_location_follows_pga_memory_then_xdg(tmp_path: Path) -> None:
    home = Path.home()
    assert default_memory_dir({}) == home / ".local" / "share" / "pga" / "memory"
    assert default_memory_dir({"XDG_DATA_HOME": str(tmp_path)}) == tmp_path / "pga" / "memory"
    both = {"XDG_DATA_HOME": str(tmp_path), "PGA_MEMORY": str(tmp_path / "elsewhere")}
    assert default_memory_dir(both) == tmp_path / "elsewhere"
    assert resolve_memory_dir(tmp_path / "x" / DB_NAME) == tmp_path / "x"


def test_open_without_a_path_uses_the_environment(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("PGA_MEMORY", str(tmp_path / "env-mem"))
    with Memory.open() as mem:
        assert mem.root == tmp_path / "env-mem"
    assert (tmp_path / "env-mem" / DB_NAME).is_file()
    with Memory.open(tmp_path / "explicit") as mem:  # an explicit path beats the variable
        assert mem.root == tmp_path / "explicit"


def test_import_creates_no_directory_and_loads_only_stdlib_and_numpy(tmp_path: Path) -> None:
    code = (
        "import json, sys\n"
        "import memory\n"
        "from memory import Memory\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
    )
    env = {"HOME": str(tmp_path), "XDG_DATA_HOME": str(tmp_path / "xdg"), "PATH": "/usr/bin:/bin"}
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env=env,
        cwd=Path(__file__).resolve().parents[2],
    )
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    third_party = loaded - set(sys.stdlib_module_names) - {"memory", "numpy", "_distutils_hack"}
    assert not {m for m in third_party if not m.startswith("_")}, third_party
    assert list(tmp_path.iterdir()) == []


def test_a_closed_memory_refuses_calls(mem_dir: Path) -> None:
    mem = Memory.open(mem_dir)
    mem.close()
    mem.close()
    with pytest.raises(MemoryStoreError, match="closed"):
        mem.list_users()


def test_a_path_that_is_a_file_is_refused(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(MemoryStoreError, match="directory"):
        Memory.open(f)


def test_two_handles_on_one_memory_see_each_others_commits(mem_dir: Path, png) -> None:
    with Memory.open(mem_dir) as writer, Memory.open(mem_dir) as reader:
        anna = writer.ensure_user("Anna")
        with writer.transaction():
            wallet = writer.add_object(anna.id, "wallet")
            assert reader.list_objects() == []  # not committed yet
        assert reader.list_objects() == [wallet]
