"""Backup / restore and export / import round-trip; nothing is replaced without asking."""

from __future__ import annotations

import io
import json
import tarfile
import time
from pathlib import Path

import numpy as np
import pytest

from memory import (
    Memory,
    MemoryCorruptError,
    MemoryExistsError,
    MemoryStoreError,
    MemoryVersionError,
)


def _populate(mem: Memory, png) -> dict[str, object]:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet", ["my purse"])
    image = mem.add_image("taught", png(), 16, 12, scene="t/0", object_id=wallet.id)
    emb = np.arange(6, dtype=np.float32).reshape(2, 3)
    mem.add_nodes(
        image.id,
        [[0, 0, 1, 1], [1, 1, 3, 3]],
        emb,
        "enc",
        labels=[wallet.id, None],
        source="taught",
        crops=[png(2, 2), None],
    )
    model = mem.add_model("personal", b"\x00weights\xff", "enc", {"objects": [wallet.id]})
    return {"wallet": wallet, "image": image, "emb": emb, "model": model}


def _assert_same(mem: Memory, want: dict[str, object], png) -> None:
    assert mem.check() == []
    assert mem.find_object("anna", "my purse") == want["wallet"]
    image = want["image"]
    assert mem.images() == [image]
    assert mem.image_bytes(image.id) == png()  # type: ignore[attr-defined]
    np.testing.assert_array_equal(mem.node_table().embeddings(), want["emb"])
    assert mem.latest_model("personal") == want["model"]
    assert mem.model_bytes(want["model"].id) == b"\x00weights\xff"  # type: ignore[attr-defined]
    assert sum(mem.node_crop(int(n)) is not None for n in mem.node_table().ids) == 1


def test_backup_and_restore_round_trip(tmp_path: Path, mem: Memory, png) -> None:
    want = _populate(mem, png)
    backup = mem.backup(tmp_path / "backup")
    with Memory.open(backup) as copy:  # a backup is itself a memory
        _assert_same(copy, want, png)
    mem.forget_object(want["wallet"].id)  # type: ignore[attr-defined]
    mem.close()
    with pytest.raises(MemoryExistsError, match="overwrite"):
        Memory.restore(backup, mem.root)
    with Memory.restore(backup, mem.root, overwrite=True) as restored:
        _assert_same(restored, want, png)
        assert restored.replaced is not None and restored.replaced.is_dir()
        with Memory.open(restored.replaced) as old:
            assert old.list_objects() == []  # the memory it replaced was kept, not deleted
    with Memory.restore(backup, tmp_path / "fresh") as fresh:
        _assert_same(fresh, want, png)
        assert fresh.replaced is None
    with pytest.raises(MemoryExistsError):
        mem.backup(backup)


def test_export_and_import_round_trip(tmp_path: Path, mem: Memory, png) -> None:
    want = _populate(mem, png)
    for name in ("memory.tar", "memory.tar.gz"):
        archive = mem.export(tmp_path / name)
        with tarfile.open(archive) as tar:
            names = tar.getnames()
        assert names[:2] == ["pga-memory/manifest.json", "pga-memory/memory.sqlite3"]
        assert sum(n.startswith("pga-memory/blobs/") for n in names) == 4
        with Memory.import_(archive, tmp_path / f"in-{name}") as imported:
            _assert_same(imported, want, png)
    with pytest.raises(MemoryExistsError):
        mem.export(tmp_path / "memory.tar")
    with pytest.raises(MemoryExistsError):
        Memory.import_(tmp_path / "memory.tar", tmp_path / "in-memory.tar")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def _tar(path: Path, members: dict[str, bytes]) -> Path:
    """An archive of exactly these members (gzipped when the name says .gz)."""
    with tarfile.open(path, "w:gz" if path.name.endswith(".gz") else "w") as tar:
        for name, data in members.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            info.mtime = int(time.time())
            tar.addfile(info, io.BytesIO(data))
    return path


def test_import_refuses_bad_archives_and_replaces_nothing(tmp_path: Path, mem: Memory, png) -> None:
    _populate(mem, png)
    mem.close()
    manifest = {"format": "pga-memory", "format_version": 1, "schema_version": 1}
    evil = _tar(tmp_path / "evil.tar", {"pga-memory/../../escape": b"x"})
    with pytest.raises(MemoryCorruptError, match="unexpected member"):
        Memory.import_(evil, mem.root, overwrite=True)
    assert not (tmp_path / "escape").exists()
    newer = _tar(
        tmp_path / "newer.tar",
        {
            "pga-memory/manifest.json": json.dumps({**manifest, "schema_version": 9}).encode(),
        },
    )
    with pytest.raises(MemoryVersionError, match="upgrade pga"):
        Memory.import_(newer, mem.root, overwrite=True)
    broken = _tar(
        tmp_path / "broken.tar",
        {
            "pga-memory/manifest.json": json.dumps(manifest).encode(),
            "pga-memory/memory.sqlite3": b"SQLite format 3\x00" + b"\x00" * 5000,
        },
    )
    with pytest.raises(MemoryCorruptError):
        Memory.import_(broken, mem.root, overwrite=True)
    (tmp_path / "junk.tar").write_bytes(b"not a tar")
    with pytest.raises(MemoryCorruptError, match="not a pga memory archive"):
        Memory.import_(tmp_path / "junk.tar", mem.root, overwrite=True)
    with Memory.open(mem.root) as still:
        assert [o.name for o in still.list_objects()] == ["wallet"]
        assert still.check() == []
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_collect_garbage_sweeps_only_old_orphans(mem: Memory, png) -> None:
    image = mem.add_image("fetch", png(), 16, 12)
    orphan = mem.root / "blobs" / "images" / "zz" / "orphan.png"
    orphan.parent.mkdir(parents=True)
    orphan.write_bytes(b"left by a crash")
    assert mem.collect_garbage() == []  # too young: may belong to a transaction in flight
    assert mem.collect_garbage(min_age=0) == ["blobs/images/zz/orphan.png"]
    assert not orphan.exists() and mem.image_bytes(image.id) == png()


def test_restore_and_import_refuse_a_memory_open_in_this_process(
    tmp_path: Path, mem: Memory, png
) -> None:
    _populate(mem, png)
    backup = mem.backup(tmp_path / "b")
    with pytest.raises(MemoryStoreError, match="open in this process"):
        Memory.restore(backup, mem.root, overwrite=True)
    with pytest.raises(MemoryStoreError, match="open in this process"):
        Memory.import_(mem.export(tmp_path / "a.tar"), mem.root, overwrite=True)
    with pytest.raises(MemoryStoreError, match="pick another path"):
        Memory.restore(backup, backup)


def test_damaged_or_made_up_archives_are_refused_not_crashed_on(
    tmp_path: Path, mem: Memory, png
) -> None:
    """Found by fuzzing: each of these used to end in a traceback (or, for the huge manifest,
    in gigabytes read into memory)."""
    _populate(mem, png)
    mem.close()
    manifest = {"format": "pga-memory", "format_version": 1, "schema_version": 1}
    bad = {
        "infinite-version": json.dumps({**manifest, "format_version": float("inf")}).encode(),
        "nested": b"[" * 100_000,
        "huge": b" " * (2 << 20) + json.dumps(manifest).encode(),
    }
    for name, text in bad.items():
        archive = _tar(tmp_path / f"{name}.tar", {"pga-memory/manifest.json": text})
        with pytest.raises(MemoryCorruptError, match="not a pga memory archive"):
            Memory.import_(archive, mem.root, overwrite=True)
    with Memory.open(mem.root) as m:
        whole = m.export(tmp_path / "whole.tar.gz")
    (tmp_path / "cut.tar.gz").write_bytes(whole.read_bytes()[:10])  # a bare EOFError
    with pytest.raises(MemoryCorruptError, match="not a pga memory archive"):
        Memory.import_(tmp_path / "cut.tar.gz", mem.root, overwrite=True)
    with Memory.open(mem.root) as still:
        assert [o.name for o in still.list_objects()] == ["wallet"]


def test_a_backup_with_a_link_or_an_empty_path_is_refused(tmp_path: Path, mem: Memory, png) -> None:
    import sqlite3

    _populate(mem, png)
    backup = mem.backup(tmp_path / "backup")
    mem.close()
    db = backup / "memory.sqlite3"
    with sqlite3.connect(db) as conn:
        (path,) = conn.execute("SELECT path FROM images").fetchone()
    secret = tmp_path / "secret.txt"
    secret.write_text("not the robot's")
    blob = backup.joinpath(*Path(path).parts)
    blob.unlink()
    blob.symlink_to(secret)  # restored, it used to copy the file it points at
    with pytest.raises(MemoryCorruptError, match="a link where a file belongs"):
        Memory.restore(backup, tmp_path / "linked")
    assert not (tmp_path / "linked").exists()
    for empty in ("", "."):
        with sqlite3.connect(db) as conn:
            conn.execute("UPDATE images SET path = ?", (empty,))
        with pytest.raises(MemoryCorruptError, match="outside blobs/"):  # was an IndexError
            Memory.restore(backup, tmp_path / "empty")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left
