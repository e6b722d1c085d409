"""Bad input to the memory's API gets a clear error and changes nothing: archives and backups
that are not what they claim, export and backup paths that cannot be written, names that are
not names, and voice profile files that are damaged."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from memory import Memory, MemoryCorruptError, MemoryStoreError
from memory.paths import DB_NAME
from memory.schema import MIGRATIONS
from tests.memory.test_memory_backup import _tar

MANIFEST = {"format": "pga-memory", "format_version": 1, "schema_version": 1}


@pytest.fixture
def kept(mem: Memory) -> Path:
    """A memory holding Anna's wallet, closed, so that it can be imported over."""
    mem.add_object(mem.ensure_user("Anna").id, "wallet")
    mem.close()
    return mem.root


def _unchanged(root: Path) -> None:
    with Memory.open(root) as still:
        assert [o.name for o in still.list_objects()] == ["wallet"]
    leftovers = [p.name for p in root.parent.iterdir() if p.name.startswith((".", "mem."))]
    assert leftovers == []  # no staging folder, nothing moved aside


# --- 1: an archive (or a staged copy) without its database ----------------------------


def test_an_archive_without_a_database_is_refused_and_the_memory_kept(
    tmp_path: Path, kept: Path
) -> None:
    archive = _tar(
        tmp_path / "nodb.tar.gz", {"pga-memory/manifest.json": json.dumps(MANIFEST).encode()}
    )
    with pytest.raises(MemoryCorruptError, match="not a memory archive: it has no database"):
        Memory.import_(archive, kept, overwrite=True)
    _unchanged(kept)


def test_installing_a_copy_without_a_database_is_refused(tmp_path: Path, kept: Path) -> None:
    staged = tmp_path / "staged"
    staged.mkdir()
    with pytest.raises(MemoryCorruptError, match="has no database"):
        Memory._install(staged, kept, True, MIGRATIONS, "the archive a.tar.gz")
    assert not (staged / DB_NAME).exists()  # not made empty either
    with Memory.open(kept) as still:
        assert [o.name for o in still.list_objects()] == ["wallet"]


# --- 2: a manifest that is not JSON ----------------------------------------------------


@pytest.mark.parametrize(
    "manifest",
    [
        b"{not json",
        b"\xff\xfe\x00",
        b"[1, 2]",
        json.dumps({**MANIFEST, "schema_version": "three"}).encode(),
    ],
)
def test_a_damaged_manifest_is_a_clear_error(tmp_path: Path, kept: Path, manifest) -> None:
    archive = _tar(tmp_path / "bad.tar", {"pga-memory/manifest.json": manifest})
    with pytest.raises(MemoryCorruptError, match="not a pga memory archive"):
        Memory.import_(archive, kept, overwrite=True)
    _unchanged(kept)


def test_a_truncated_archive_is_a_clear_error(tmp_path: Path, kept: Path, rng) -> None:
    with Memory.open(tmp_path / "other") as other:
        other.add_model("generic", rng.bytes(100_000), "enc")  # random: the cut falls in it
        whole = other.export(tmp_path / "whole.tar.gz").read_bytes()
    cut = tmp_path / "cut.tar.gz"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(MemoryCorruptError, match="is damaged"):
        Memory.import_(cut, kept, overwrite=True)
    _unchanged(kept)


# --- 3: a damaged database being brought in names what the person gave ------------------


def test_a_damaged_database_in_an_archive_names_the_archive(tmp_path: Path, kept: Path) -> None:
    archive = _tar(
        tmp_path / "corrupt.tar.gz",
        {
            "pga-memory/manifest.json": json.dumps(MANIFEST).encode(),
            "pga-memory/memory.sqlite3": b"SQLite format 3\x00" + b"\x00" * 5000,
        },
    )
    with pytest.raises(MemoryCorruptError) as err:
        Memory.import_(archive, kept, overwrite=True)
    message = str(err.value)
    assert f"the database in the archive {archive} is damaged" in message
    assert "was not changed" in message
    assert ".import-" not in message and "--memory" not in message and "\n" not in message
    _unchanged(kept)


def test_a_damaged_backup_names_the_backup(tmp_path: Path, kept: Path) -> None:
    junk = tmp_path / "junkdir"
    junk.mkdir()
    (junk / DB_NAME).write_bytes(b"junk\n")
    with pytest.raises(MemoryCorruptError) as err:
        Memory.restore(junk, kept, overwrite=True)
    message = str(err.value)
    assert f"the database in the backup {junk} is damaged" in message
    assert "was not changed" in message and "--memory" not in message
    assert (junk / DB_NAME).read_bytes() == b"junk\n"
    _unchanged(kept)


# --- 4: the source is checked first ------------------------------------------------------


def test_a_missing_or_junk_source_is_named_before_the_existing_memory(
    tmp_path: Path, kept: Path
) -> None:
    for overwrite in (False, True):
        with pytest.raises(MemoryStoreError, match="no such archive"):
            Memory.import_(tmp_path / "nonexist.tar.gz", kept, overwrite=overwrite)
        with pytest.raises(MemoryStoreError, match="no such backup folder"):
            Memory.restore(tmp_path / "nodir", kept, overwrite=overwrite)
    junk = tmp_path / "g.tar.gz"
    junk.write_bytes(b"garbage\n")
    with pytest.raises(MemoryCorruptError) as err:
        Memory.import_(junk, kept)
    assert str(err.value) == f"{junk} is not a pga memory archive (.tar.gz)"
    _unchanged(kept)


def test_an_existing_memory_is_refused_with_words_for_the_cli_too(
    tmp_path: Path, kept: Path
) -> None:
    with Memory.open(kept) as mem:
        archive = mem.export(tmp_path / "a.tar.gz")
    with pytest.raises(MemoryStoreError, match=r"--force \(overwrite=True\) moves it aside"):
        Memory.import_(archive, kept)


# --- 5, 6: export and backup write where they say, or nowhere ----------------------------


@pytest.mark.parametrize("name", ["ex.zip", "ex.tar.bz2", "ex", "ex.gz"])
def test_export_refuses_a_name_of_another_format(tmp_path: Path, mem: Memory, name) -> None:
    with pytest.raises(MemoryStoreError, match=r"named \.tar\.gz"):
        mem.export(tmp_path / name)
    assert not (tmp_path / name).exists()


def test_export_writes_the_format_its_name_says(tmp_path: Path, mem: Memory) -> None:
    for name, gz in (("a.tar.gz", True), ("b.TGZ", True), ("c.tar", False)):
        head = mem.export(tmp_path / name).read_bytes()[:2]
        assert (head == b"\x1f\x8b") == gz, name


@pytest.mark.parametrize("what", ["export", "backup"])
def test_a_missing_folder_is_refused_not_made(tmp_path: Path, mem: Memory, what) -> None:
    dest = tmp_path / "nonexistent" / "dir" / "x.tar.gz"
    with pytest.raises(MemoryStoreError, match="no such folder"):
        getattr(mem, what)(dest)
    assert not (tmp_path / "nonexistent").exists()


@pytest.mark.parametrize(
    ("what", "dest"),
    [
        ("export", "somefile.txt/x.tar.gz"),
        ("backup", "somefile.txt/sub"),
        ("export", "/proc/nope.tar.gz"),
        ("backup", "/proc/nope"),
        ("export", "adir.tar.gz"),  # --force over a folder: fails once the archive is written
    ],
)
def test_export_and_backup_into_an_impossible_path(tmp_path: Path, mem: Memory, what, dest) -> None:
    if dest.startswith("/proc") and not sys.platform.startswith("linux"):
        pytest.skip("needs Linux's /proc")
    (tmp_path / "somefile.txt").write_text("keep me")
    (tmp_path / "adir.tar.gz").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    target = Path(dest) if dest.startswith("/") else tmp_path / dest
    kwargs = {"overwrite": True} if what == "export" else {}
    with pytest.raises(MemoryStoreError, match=f"cannot write the {what} to {target}"):
        getattr(mem, what)(target, **kwargs)
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no partial files left
    assert (tmp_path / "somefile.txt").read_text() == "keep me"
    assert not any((tmp_path / "adir.tar.gz").iterdir())


# --- 7: names ----------------------------------------------------------------------------


@pytest.mark.parametrize("bad", ["\x1b[31mred", "wal\x00let", "wallet\u202e", "a\x7f"])
def test_a_name_with_control_characters_is_refused(mem: Memory, bad) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet")
    with pytest.raises(ValueError, match="control characters"):
        mem.rename_object(wallet.id, bad)
    with pytest.raises(ValueError, match="control characters"):
        mem.add_object(anna.id, bad)
    with pytest.raises(ValueError, match="control characters"):
        mem.ensure_user(bad)
    assert [o.name for o in mem.list_objects()] == ["wallet"]
    assert [u.name for u in mem.list_users()] == ["Anna"]
    assert mem.rename_object(wallet.id, "my\tpurse").name == "my purse"  # whitespace: collapsed


def test_an_object_with_a_paraphrase_stored_before_the_rule_can_still_be_renamed(
    mem: Memory,
) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet", ["purse"])
    with mem._tx() as conn:  # as an older pga could store it
        conn.execute(
            "UPDATE objects SET paraphrases = ? WHERE id = ?",
            (json.dumps(["purse", "\x1b[31mred"]), wallet.id),
        )
    renamed = mem.rename_object(wallet.id, "billfold")
    assert renamed.name == "billfold" and tuple(renamed.paraphrases) == ("purse",)


@pytest.mark.parametrize("bad", ["my", "My ", "the", "Anna's", "anna\u2019s"])
def test_a_name_that_only_says_whose_is_refused(mem: Memory, bad) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet")
    with pytest.raises(ValueError, match="is not an object name"):
        mem.rename_object(wallet.id, bad)
    with pytest.raises(ValueError, match="is not an object name"):
        mem.add_object(anna.id, bad)
    assert [o.name for o in mem.list_objects()] == ["wallet"]
    assert mem.rename_object(wallet.id, "Levi's").name == "Levi's"  # no user called Levi


# --- 8: voice profile files --------------------------------------------------------------


def test_check_finds_an_emptied_voice_profile_file(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    mem.set_voice_profile(anna.id, b"1 3", denoised=b"1 3")
    assert mem.check() == []
    path = mem.voice_profile_path(anna.id, denoised=True)
    assert path is not None
    path.write_bytes(b"")
    problems = mem.check()
    assert len(problems) == 1 and "damaged voice profile file" in problems[0]
    assert "is empty" in problems[0]
