"""`pga` itself: bad `pga sim` arguments are refused while parsing, `pga sim snapshot` refuses
an output path it cannot write before rendering, and an OS error is one line, not a
traceback. No sim is started."""

from __future__ import annotations

from pathlib import Path

import pytest

from agent import cli
from agent.cli import main


@pytest.fixture
def no_render(monkeypatch) -> list[dict]:
    """`world.snapshot.snapshot` replaced: the calls it would have rendered."""
    calls: list[dict] = []
    monkeypatch.setattr("world.snapshot.snapshot", lambda **kw: calls.append(kw) or [])
    return calls


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["sim", "--kind", "bogus"], "--kind: invalid choice: 'bogus'"),
        (["sim", "--seed", "-1"], "--seed: must be 0 or more"),
        (["sim", "snapshot", "--seed", "-1"], "--seed: must be 0 or more"),
    ],
)
def test_bad_sim_arguments_are_refused_while_parsing(capsys, argv, says) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert says in capsys.readouterr().err


def test_the_sim_kinds_are_the_samplers() -> None:
    from world.sampler import KINDS

    assert cli.KINDS == KINDS


def test_snapshot_refuses_a_folder_or_a_name_without_an_image_suffix(
    tmp_path: Path, no_render, capsys
) -> None:
    assert main(["sim", "snapshot", "--out", str(tmp_path)]) == 2
    assert "is a folder: give a file name ending in .png or .jpg" in capsys.readouterr().err
    assert main(["sim", "snapshot", "--out", str(tmp_path / "table.txt")]) == 2
    assert "give a file name ending in .png or .jpg" in capsys.readouterr().err
    assert no_render == []


@pytest.mark.parametrize("option", ["--out", "--depth"])
def test_snapshot_refuses_a_folder_it_cannot_make(
    tmp_path: Path, no_render, capsys, option
) -> None:
    blocker = tmp_path / "somefile.txt"
    blocker.write_text("in the way\n")
    out = ["--out", str(tmp_path / "ok.png")] if option == "--depth" else []
    assert main(["sim", "snapshot", *out, option, str(blocker / "sub" / "x.png")]) == 2
    err = capsys.readouterr().err
    assert f"the folder {blocker / 'sub'} cannot be made, {blocker} is a file" in err
    assert no_render == [] and blocker.read_text() == "in the way\n"


def test_snapshot_renders_to_a_good_path(tmp_path: Path, no_render) -> None:
    assert main(["sim", "snapshot", "--out", str(tmp_path / "new" / "t.JPG")]) == 0
    assert [c["out"] for c in no_render] == [str(tmp_path / "new" / "t.JPG")]


def test_an_os_error_is_one_line_not_a_traceback(monkeypatch, capsys) -> None:
    def fails(_args) -> int:
        raise PermissionError(13, "Permission denied", "/srv/pga/table.png")

    monkeypatch.setattr(cli, "_sim_snapshot", fails)
    assert main(["sim", "snapshot"]) == 2
    assert capsys.readouterr().err == ("pga: cannot go on: Permission denied: /srv/pga/table.png\n")


def test_other_errors_are_not_swallowed(monkeypatch) -> None:
    def fails(_args) -> int:
        raise RuntimeError("a bug")

    monkeypatch.setattr(cli, "_sim_snapshot", fails)
    with pytest.raises(RuntimeError, match="a bug"):
        main(["sim", "snapshot"])
