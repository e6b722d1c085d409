"""Damaged files give clear errors and are never rewritten; check() finds what is missing."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from memory import Memory, MemoryCorruptError, NotAMemoryError
from memory.paths import DB_NAME


def _filled(root: Path, png, n_images: int = 5, per_image: int = 200) -> None:
    with Memory.open(root) as mem, mem.transaction():
        anna = mem.ensure_user("Anna")
        wallet = mem.add_object(anna.id, "wallet")
        for i in range(n_images):
            image = mem.add_image("reminiscence", png(8, 8, i), 8, 8, scene=f"s/{i}")
            mem.add_nodes(
                image.id,
                np.tile([0.0, 0.0, 4.0, 4.0], (per_image, 1)),
                np.full((per_image, 64), i, np.float32),
                "enc",
                labels=[wallet.id] * per_image,
                source="propagated",
                confidence=0.5,
            )


@pytest.mark.parametrize("size", [0, 50, 4096, 65536])
def test_random_bytes_are_refused_untouched(tmp_path: Path, size: int, digest) -> None:
    root = tmp_path / "m"
    root.mkdir()
    db = root / DB_NAME
    db.write_bytes(np.random.default_rng(size).bytes(size))
    before = digest(db)
    with pytest.raises(MemoryCorruptError, match="has not been changed"):
        Memory.open(root)
    assert digest(db) == before and db.stat().st_size == size
    assert sorted(p.name for p in root.iterdir()) == [DB_NAME]


def test_garbage_after_a_valid_header_is_refused_untouched(tmp_path: Path, png, digest) -> None:
    root = tmp_path / "m"
    _filled(root, png)
    db = root / DB_NAME
    data = bytearray(db.read_bytes())
    data[4096 * 2 :] = np.random.default_rng(0).bytes(len(data) - 4096 * 2)
    db.write_bytes(bytes(data))
    before = digest(db)
    with pytest.raises(MemoryCorruptError):
        Memory.open(root)
    assert digest(db) == before


@pytest.mark.parametrize("keep", [0.5, 0.9, 0.999])
def test_a_truncated_database_is_refused_untouched(tmp_path: Path, png, digest, keep) -> None:
    root = tmp_path / "m"
    _filled(root, png)
    db = root / DB_NAME
    data = db.read_bytes()
    db.write_bytes(data[: int(len(data) * keep)])
    before = digest(db)
    with pytest.raises(MemoryCorruptError, match="damaged"):
        Memory.open(root)
    assert digest(db) == before


def test_a_page_cut_off_at_a_page_boundary_is_found(tmp_path: Path, png, digest) -> None:
    root = tmp_path / "m"
    _filled(root, png)
    db = root / DB_NAME
    data = db.read_bytes()
    db.write_bytes(data[: len(data) - 4096 * 3])
    before = digest(db)
    with pytest.raises(MemoryCorruptError, match="truncated"):
        Memory.open(root)
    assert digest(db) == before


def test_a_foreign_sqlite_database_is_not_taken_over(tmp_path: Path, digest) -> None:
    root = tmp_path / "m"
    root.mkdir()
    conn = sqlite3.connect(root / DB_NAME)
    conn.execute("CREATE TABLE notes(text)")
    conn.commit()
    conn.close()
    before = digest(root / DB_NAME)
    with pytest.raises(NotAMemoryError, match="not a pga memory"):
        Memory.open(root)
    assert digest(root / DB_NAME) == before


def test_a_lost_database_with_its_wal_still_there_is_not_recreated(tmp_path: Path) -> None:
    root = tmp_path / "m"
    root.mkdir()
    (root / f"{DB_NAME}-wal").write_bytes(b"x" * 100)
    with pytest.raises(MemoryCorruptError, match="write-ahead log"):
        Memory.open(root)
    assert not (root / DB_NAME).exists()


def test_check_reports_a_deleted_blob_file(mem: Memory, png) -> None:
    image = mem.add_image("fetch", png(), 16, 12)
    mem.add_nodes(image.id, [[0, 0, 1, 1]], np.ones((1, 3), np.float32), "enc")
    model = mem.add_model("generic", b"w", "enc")
    assert mem.check() == []
    os.remove(mem.image_path(image.id))
    os.remove(mem.model_path(model.id))
    problems = mem.check()
    assert len(problems) == 2
    assert any("missing file" in p and f"image {image.id}" in p for p in problems)
    assert any(f"model {model.id}" in p for p in problems)
    with pytest.raises(MemoryCorruptError, match="missing"):
        mem.image_bytes(image.id)


def test_check_reports_a_damaged_embedding_file(mem: Memory, png) -> None:
    image = mem.add_image("fetch", png(), 16, 12)
    mem.add_nodes(image.id, [[0, 0, 1, 1], [0, 0, 2, 2]], np.ones((2, 3), np.float32), "enc")
    (rel,) = mem.node_table().embedding_files
    np.save(mem.root / rel, np.ones((1, 3), np.float32))
    (problem,) = mem.check()
    assert "expected float32 (2, 3)" in problem


def test_check_reports_a_dangling_reference(mem: Memory, png) -> None:
    image = mem.add_image("fetch", png(), 16, 12)
    mem.add_nodes(image.id, [[0, 0, 1, 1]], np.ones((1, 3), np.float32), "enc")
    mem._conn.execute("PRAGMA foreign_keys = OFF")
    mem._conn.execute("DELETE FROM images")
    mem._conn.execute("PRAGMA foreign_keys = ON")
    problems = mem.check()
    assert any(p.startswith("foreign key: nodes") for p in problems)
    assert any(p.startswith("foreign key: embeddings") for p in problems)
