"""`pga memory …` given bad input, as a person types it: one clear line, exit 2, and the
memory as it was. Runs `agent.cli.main` in-process on copies of the committed v1 memory."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from agent.cli import main
from memory import Memory

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "memory_v1"


@pytest.fixture
def mem_dir(tmp_path: Path) -> Path:
    dest = tmp_path / "memory"
    shutil.copytree(FIXTURE, dest)
    return dest


def names(path: Path) -> list[str]:
    with Memory.open(path) as mem:
        return sorted(o.name for o in mem.list_objects())


def pga(mem_dir: Path, *argv: str) -> int:
    return main(["memory", "--memory", str(mem_dir), *argv])


def test_import_of_an_archive_without_a_database_keeps_the_memory(
    mem_dir: Path, tmp_path: Path, capsys
) -> None:
    import tarfile

    manifest = tmp_path / "manifest.json"
    manifest.write_text(json.dumps({"format": "pga-memory", "format_version": 1}))
    archive = tmp_path / "nodb.tar.gz"
    with tarfile.open(archive, "w:gz") as tar:
        tar.add(manifest, "pga-memory/manifest.json")
    assert pga(mem_dir, "import", str(archive), "--force") == 2
    assert "it has no database" in capsys.readouterr().err
    assert names(mem_dir) == ["sleeping pills", "wallet"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["manifest.json", "memory", "nodb.tar.gz"]


def test_import_names_a_missing_archive_first(mem_dir: Path, tmp_path: Path, capsys) -> None:
    missing = tmp_path / "nonexist.tar.gz"
    for force in ([], ["--force"]):
        assert pga(mem_dir, "import", str(missing), *force) == 2
        err = capsys.readouterr().err
        assert f"no such archive: {missing}" in err and "overwrite" not in err
    assert names(mem_dir) == ["sleeping pills", "wallet"]


def test_import_of_a_junk_file_is_one_line(mem_dir: Path, tmp_path: Path, capsys) -> None:
    junk = tmp_path / "g.tar.gz"
    junk.write_text("garbage\n")
    assert pga(mem_dir, "import", str(junk), "--force") == 2
    assert capsys.readouterr().err == f"pga: {junk} is not a pga memory archive (.tar.gz)\n"
    assert names(mem_dir) == ["sleeping pills", "wallet"]


def test_import_over_a_memory_says_force(mem_dir: Path, tmp_path: Path, capsys) -> None:
    archive = tmp_path / "copy.tar.gz"
    assert pga(mem_dir, "export", str(archive)) == 0
    assert pga(mem_dir, "import", str(archive)) == 2
    assert "--force" in capsys.readouterr().err


def test_restore_of_a_damaged_backup_names_the_backup(
    mem_dir: Path, tmp_path: Path, capsys
) -> None:
    junk = tmp_path / "junkdir"
    junk.mkdir()
    (junk / "memory.sqlite3").write_text("junk")
    assert pga(mem_dir, "restore", str(junk), "--force") == 2
    err = capsys.readouterr().err
    assert f"the database in the backup {junk} is damaged" in err
    assert "--memory" not in err and err.count("\n") == 1
    assert names(mem_dir) == ["sleeping pills", "wallet"]


@pytest.mark.parametrize(
    ("dest", "why"),
    [
        ("ex.zip", "named .tar.gz"),
        ("ex.tar.bz2", "named .tar.gz"),
        ("nonexistent/dir/x.tar.gz", "no such folder"),
        ("somefile.txt/x.tar.gz", "cannot write the export"),
    ],
)
def test_export_to_a_wrong_name_or_place_writes_nothing(
    mem_dir: Path, tmp_path: Path, capsys, dest: str, why: str
) -> None:
    (tmp_path / "somefile.txt").write_text("keep me")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert pga(mem_dir, "export", str(tmp_path / dest)) == 2
    assert why in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_backup_into_a_file_is_a_clear_error(mem_dir: Path, tmp_path: Path, capsys) -> None:
    (tmp_path / "somefile.txt").write_text("keep me")
    assert pga(mem_dir, "backup", str(tmp_path / "somefile.txt" / "sub")) == 2
    assert "cannot write the backup" in capsys.readouterr().err
    assert (tmp_path / "somefile.txt").read_text() == "keep me"


@pytest.mark.parametrize("typed", ["\x1b[31mred", "my ", "Anna's"])
def test_rename_to_a_name_that_is_no_name_changes_nothing(mem_dir: Path, capsys, typed) -> None:
    assert pga(mem_dir, "rename", "wallet", typed) == 2
    assert "nothing changed" in capsys.readouterr().err
    assert names(mem_dir) == ["sleeping pills", "wallet"]
    assert pga(mem_dir, "list") == 0
    assert "\x1b" not in capsys.readouterr().out


def test_check_flags_a_damaged_voice_profile(mem_dir: Path, capsys) -> None:
    with Memory.open(mem_dir) as mem:
        mem.set_voice_profile(mem.get_user("Anna").id, b"garbage")
    assert pga(mem_dir, "check") == 1
    out = capsys.readouterr().out
    assert "damaged voice profile file" in out and "(Anna)" in out and "memory ok" not in out
