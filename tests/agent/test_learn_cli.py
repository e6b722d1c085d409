"""`pga teach`, `pga remember`, `pga train personal`: bad arguments are refused before the sim
starts or a memory is made, and a teach that fails leaves nothing half-learned. No sim: the
robot connection and the encoder are stand-ins (the refusals happen before they are used)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from agent import learn_cli
from agent.cli import main
from agent.learning import encode_png
from memory import Memory
from memory.paths import DB_NAME

PNG = encode_png(np.zeros((4, 4, 3), dtype=np.uint8))


class FakeRobot:
    def __init__(self) -> None:
        self.placed: list[str] = []

    def sim_place(self, name: str, spot: str | None = None, **_kw) -> dict:
        from skills.errors import PgaError

        if not name.startswith("wallet"):
            raise PgaError(f"unknown instance {name!r} in household 'demo'")
        self.placed.append(name)
        return {}


@pytest.fixture
def no_sim(monkeypatch) -> list[str]:
    """No sim node and no encoder: a stand-in robot, and a log of the robots connected."""
    connected: list[str] = []

    @contextmanager
    def robot_connection(connect, robot="sim", household="demo", **_kw):
        connected.append(household)
        yield FakeRobot()

    monkeypatch.setattr(learn_cli, "robot_connection", robot_connection)
    monkeypatch.setattr(
        "skills.encoder.load_encoder", lambda: SimpleNamespace(encoder_id="fake-encoder")
    )
    return connected


def _teach_that_fails(error: BaseException):
    """`agent.learning.teach` as far as the capture, which then fails with `error`."""

    def teach(robot, memory, encoder, owner, name, paraphrases=(), **_kw):
        with memory.transaction():
            obj = memory.add_object(memory.ensure_user(owner).id, name, paraphrases)
            session = memory.begin_teach(obj.id, new_object=True)
        memory.add_image("view", PNG, 4, 4, object_id=obj.id, teach_id=session.id)
        raise error

    return teach


@pytest.mark.parametrize(
    ("error", "code"), [(KeyboardInterrupt(), 130), (RuntimeError("the arm stopped"), None)]
)
def test_a_teach_that_fails_is_rolled_back_at_once(
    tmp_path: Path, no_sim, monkeypatch, capsys, error, code
) -> None:
    monkeypatch.setattr("agent.learning.teach", _teach_that_fails(error))
    mem_dir = tmp_path / "mem"
    argv = ["teach", "--name", "my wallet", "--memory", str(mem_dir), "--no-train"]
    if code is None:
        with pytest.raises(RuntimeError, match="the arm stopped"):
            main(argv)
    else:
        assert main(argv) == code
    assert "Alex's wallet was not learned" in capsys.readouterr().err
    with Memory.open(mem_dir) as mem:
        assert mem.list_objects() == []  # not "Alex's wallet: 0 views"
        assert mem.unfinished_teaches() == []  # not left 'started' until the agent's next start
        assert mem.stats().images.get("view", 0) == 0


def test_a_teach_of_a_known_object_that_fails_keeps_the_object(
    tmp_path: Path, no_sim, monkeypatch
) -> None:
    mem_dir = tmp_path / "mem"
    with Memory.open(mem_dir) as mem:
        mem.add_object(mem.ensure_user("Alex").id, "wallet")

    def teach(robot, memory, encoder, owner, name, paraphrases=(), **_kw):
        obj = memory.find_object(memory.get_user(owner).id, name)
        session = memory.begin_teach(obj.id)
        memory.add_image("view", PNG, 4, 4, object_id=obj.id, teach_id=session.id)
        raise KeyboardInterrupt

    monkeypatch.setattr("agent.learning.teach", teach)
    assert main(["teach", "--name", "wallet", "--memory", str(mem_dir), "--no-train"]) == 130
    with Memory.open(mem_dir) as mem:
        assert [o.name for o in mem.list_objects()] == ["wallet"]
        assert mem.unfinished_teaches() == []
        assert mem.stats().images.get("view", 0) == 0


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--name", "wallet", "--views", "0"], "--views: must be from 1 to"),
        (["--name", "wallet", "--views", str(learn_cli.MAX_VIEWS + 1)], "--views: must be"),
        (["--name", "wallet", "--views", "ten"], "not a whole number"),
        (["--name", ""], "--name: object name must not be empty"),
        (["--name", "my "], "--name: object name must not be empty"),
        (["--name", "wallet", "--owner", "  "], "--owner: owner name must not be empty"),
    ],
)
def test_bad_teach_arguments_are_refused_while_parsing(
    tmp_path: Path, no_sim, capsys, argv, says
) -> None:
    mem_dir = tmp_path / "mem"
    with pytest.raises(SystemExit) as exc:
        main(["teach", "--memory", str(mem_dir), *argv])
    assert exc.value.code == 2
    assert says in capsys.readouterr().err
    assert no_sim == [] and not mem_dir.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["remember", "-n", "1", "--household", "nohouse"],
        ["teach", "--name", "wallet", "--household", "nohouse"],
    ],
)
def test_an_unknown_household_is_refused_before_a_memory_is_made(
    tmp_path: Path, no_sim, capsys, argv
) -> None:
    mem_dir = tmp_path / "typo_mem"
    assert main([*argv, "--memory", str(mem_dir)]) == 2
    err = capsys.readouterr().err
    assert "unknown household 'nohouse'" in err and "demo" in err
    assert no_sim == [] and not mem_dir.exists()


@pytest.mark.parametrize("argv", [["-n", "0"], ["-n", "-3"], ["--seed", "-1"]])
def test_remember_refuses_a_bad_count_or_seed(tmp_path: Path, no_sim, argv) -> None:
    with pytest.raises(SystemExit):
        main(["remember", "--memory", str(tmp_path / "mem"), *argv])
    assert no_sim == [] and not (tmp_path / "mem").exists()


def test_an_unknown_show_instance_is_refused_before_a_memory_is_made(
    tmp_path: Path, no_sim, monkeypatch, capsys
) -> None:
    monkeypatch.setattr("agent.learning.teach", _teach_that_fails(AssertionError("not here")))
    mem_dir = tmp_path / "mem"
    argv = ["teach", "--name", "wallet", "--show", "walet_01", "--memory", str(mem_dir)]
    assert main(argv) == 2
    assert "unknown instance 'walet_01'" in capsys.readouterr().err
    assert not mem_dir.exists()


def test_train_personal_refuses_a_folder_without_a_memory(tmp_path: Path, capsys) -> None:
    missing = tmp_path / "x" / "nonexist"
    assert main(["train", "personal", "--memory", str(missing)]) == 2
    assert f"there is no memory in {missing}" in capsys.readouterr().err
    assert not (missing / DB_NAME).exists() and not missing.exists()


def test_remember_and_teach_still_make_a_new_memory(tmp_path: Path, no_sim, monkeypatch) -> None:
    """A fresh path is where a first `pga remember` starts the memory: that stays."""
    mem_dir = tmp_path / "new"
    monkeypatch.setattr(
        "agent.learning.remember",
        lambda *a, **kw: SimpleNamespace(tables=0, skipped=0, nodes=0, seconds=0.0),
    )
    assert main(["remember", "-n", "1", "--memory", str(mem_dir)]) == 0
    assert (mem_dir / DB_NAME).exists()
    assert no_sim == ["demo"]
