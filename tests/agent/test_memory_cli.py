"""`pga memory …` as a person types it: clear refusals that change nothing, names read the way
`pga memory show` reads them. Runs `agent.cli.main` in-process on copies of the committed v1
memory (Anna's wallet, Anna's sleeping pills)."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

from agent.cli import main
from memory import Memory
from memory.paths import DB_NAME

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "memory_v1"


@pytest.fixture
def mem_dir(tmp_path: Path) -> Path:
    dest = tmp_path / "memory"
    shutil.copytree(FIXTURE, dest)
    return dest


def names(path: Path) -> list[str]:
    with Memory.open(path) as mem:
        return sorted(o.name for o in mem.list_objects())


def test_a_folder_without_a_memory_is_refused_not_created(tmp_path: Path, capsys) -> None:
    typo = tmp_path / "nonexist"
    for what in (["list"], ["check"], ["show", "wallet"], ["export", str(tmp_path / "a.zip")]):
        assert main(["memory", "--memory", str(typo), *what]) == 2
        assert "there is no memory in" in capsys.readouterr().err
    assert not typo.exists()


def test_a_name_with_someone_else_s_in_it_is_still_a_name(mem_dir: Path) -> None:
    assert main(["memory", "--memory", str(mem_dir), "rename", "wallet", "Grandma's purse"]) == 0
    assert "Grandma's purse" in names(mem_dir)


def test_memory_may_come_after_the_command(mem_dir: Path, capsys) -> None:
    assert main(["memory", "list", "--memory", str(mem_dir)]) == 0
    assert "Anna's wallet" in capsys.readouterr().out


@pytest.mark.parametrize("typed", ["purse", "my purse", "Anna's purse", "anna's purse"])
def test_rename_reads_the_new_name_like_a_person_writes_it(mem_dir, typed) -> None:
    assert main(["memory", "--memory", str(mem_dir), "rename", "wallet", typed]) == 0
    assert names(mem_dir) == ["purse", "sleeping pills"]


@pytest.mark.parametrize(
    ("typed", "why"),
    [
        ("Sam's purse", "cannot give Anna's object to Sam"),
        ("", "must not be empty"),
        ("   ", "must not be empty"),
        ("x" * 5000, "longer than"),
        ("sleeping pills", "Anna already has an object called 'sleeping pills'"),
    ],
)
def test_a_bad_new_name_is_refused_and_changes_nothing(mem_dir, capsys, typed, why) -> None:
    with Memory.open(mem_dir) as mem:
        mem.ensure_user("Sam")  # someone else the memory knows
    before = names(mem_dir)
    assert main(["memory", "--memory", str(mem_dir), "rename", "wallet", typed]) == 2
    err = capsys.readouterr().err
    assert why in err and "nothing changed" in err
    assert names(mem_dir) == before


def test_forget_without_a_terminal_needs_yes(mem_dir, capsys, monkeypatch) -> None:
    monkeypatch.setattr(sys.stdin, "isatty", lambda: False)
    assert main(["memory", "--memory", str(mem_dir), "forget", "wallet"]) == 2
    assert "pass --yes" in capsys.readouterr().err
    assert "wallet" in names(mem_dir)
    assert main(["memory", "--memory", str(mem_dir), "forget", "wallet", "--yes"]) == 0
    assert "wallet" not in names(mem_dir)


def test_export_over_a_file_says_force(mem_dir, tmp_path, capsys) -> None:
    out = tmp_path / "memory.tar.gz"
    out.write_bytes(b"keep me")
    assert main(["memory", "--memory", str(mem_dir), "export", str(out)]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert out.read_bytes() == b"keep me"
    assert main(["memory", "--memory", str(mem_dir), "export", str(out), "--force"]) == 0
    assert out.stat().st_size > 100


def test_the_damaged_memory_message_gives_commands_that_work(mem_dir, tmp_path, capsys) -> None:
    archive = tmp_path / "copy.tar.gz"
    assert main(["memory", "--memory", str(mem_dir), "export", str(archive)]) == 0
    (mem_dir / DB_NAME).write_bytes(b"not a database" * 100)
    assert main(["memory", "--memory", str(mem_dir), "list"]) == 2
    err = capsys.readouterr().err
    hint = f"pga memory import ARCHIVE --memory {mem_dir} --force"
    assert hint in err
    argv = hint.replace("ARCHIVE", str(archive)).split()[1:]
    assert main(argv) == 0  # the command the message gives, as given
    assert names(mem_dir) == ["sleeping pills", "wallet"]


def test_relearning_a_memory_of_another_encoder_keeps_its_labels(mem_dir: Path) -> None:
    """The fixture's nodes are of another image encoder: propagating with this one must not
    wipe their labels, and fine-tuning says there is nothing to learn (the agent then keeps
    its grounder) instead of failing the turn."""
    from agent.learning import run_propagation
    from agent.personal import NothingToLearn, train_personal
    from agent.runtime import load_generic
    from skills.encoder import load_encoder
    from skills.errors import PgaError
    from skills.text import shared_text_encoder

    encoder = load_encoder()
    with Memory.open(mem_dir) as mem:
        before = mem.node_table()
        run_propagation(mem, encoder.encoder_id)
        after = mem.node_table()
        assert after.labels.tolist() == before.labels.tolist()
        assert after.sources.tolist() == before.sources.tolist()
        with pytest.raises(NothingToLearn, match="nothing personal to learn") as err:
            train_personal(mem, load_generic(), encoder.encoder_id, shared_text_encoder())
        assert isinstance(err.value, PgaError)  # the CLI prints it without a traceback


def test_a_service_that_fails_to_start_stops_what_it_started(mem_dir: Path) -> None:
    """A damaged memory is found after the sim node is up: the node must go (else `pga say`
    printed its message and never exited)."""
    from agent.service import AgentService, ServiceConfig
    from memory.errors import MemoryCorruptError

    (mem_dir / DB_NAME).write_bytes(b"not a database" * 100)
    svc = AgentService(ServiceConfig(memory=mem_dir, fast=True, reminiscence=0))
    with pytest.raises(MemoryCorruptError):
        svc.start()
    assert svc.node is None and svc.robot is None and svc.memory is None


def test_pga_say_points_to_what_answers_its_question() -> None:
    from types import SimpleNamespace

    from agent.talk_cli import one_turn_hint

    assert "pga memory forget" in one_turn_hint(SimpleNamespace(kind="forget"))
    assert "pga chat" in one_turn_hint(SimpleNamespace(kind="fetch"))
    assert 'pga say "get my keys"' in one_turn_hint(SimpleNamespace(kind="fetch"), "get my keys")


# -- bad input (a new-user review, fourteenth session) ------------------------------------------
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


def test_check_flags_damaged_voice_learning_statistics(mem_dir: Path, capsys) -> None:
    import dataclasses

    from agent.voice.adapt import Statistics

    with Memory.open(mem_dir) as mem:
        anna = mem.get_user("Anna").id
        good = Statistics.empty().to_bytes()
        mem.update_voice_learning(anna, lambda r: dataclasses.replace(r, statistics=good))
    assert pga(mem_dir, "check") == 0
    capsys.readouterr()
    with Memory.open(mem_dir) as mem:
        mem.update_voice_learning(
            anna, lambda r: dataclasses.replace(r, denoised_statistics=b"garbage")
        )
    assert pga(mem_dir, "check") == 1
    out = capsys.readouterr().out
    assert "damaged denoised voice learning statistics (Anna)" in out and "memory ok" not in out
