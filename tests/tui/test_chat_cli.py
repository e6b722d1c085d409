"""`pga chat`'s options become the service's configuration; the parser stays light."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from tui import cli


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="pga")
    cli.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["chat", *argv])


def test_defaults_are_the_demo_home_with_its_own_sim() -> None:
    args = _parse()
    assert (args.household, args.connect, args.user, args.memory) == ("demo", None, None, None)
    assert args.reminiscence == 400 and not args.voice and args.func is cli.run_chat


def test_options_reach_the_service_config_and_the_service_is_closed(monkeypatch, tmp_path) -> None:
    import agent.service
    import tui.app

    made: list = []

    class Service:
        def __init__(self, cfg) -> None:
            self.cfg, self.closed = cfg, False
            made.append(self)

        def close(self) -> None:
            self.closed = True

    ran: list = []
    monkeypatch.setattr(agent.service, "AgentService", Service)
    logged: list = []
    monkeypatch.setattr(cli, "_log_to_file", lambda path, verbose: logged.append(path))
    monkeypatch.setattr(tui.app.ChatApp, "run", lambda self: ran.append(self))
    args = _parse(
        "--user", "Anna", "--household", "kim", "--memory", str(tmp_path / "m"),
        "--connect", "tcp/10.0.0.5:7447", "--reminiscence", "20", "--voice",
        "--log", str(tmp_path / "chat.log"),
    )  # fmt: skip
    assert cli.run_chat(args) == 0
    [svc] = made
    cfg = svc.cfg
    assert (cfg.household, cfg.speaker, cfg.connect, cfg.reminiscence) == (
        "kim", "Anna", "tcp/10.0.0.5:7447", 20,
    )  # fmt: skip
    assert cfg.memory == Path(tmp_path / "m") and svc.closed
    assert logged == [str(tmp_path / "chat.log")]
    [app] = ran
    assert app.service is svc and app.household == "kim" and app.voice


def test_a_damaged_memory_is_said_before_the_screen_opens(monkeypatch, tmp_path, capsys):
    import agent.service
    from memory.paths import DB_NAME

    mem = tmp_path / "m"
    mem.mkdir()
    (mem / DB_NAME).write_bytes(b"not a database" * 100)

    def no_service(cfg):
        raise AssertionError("the agent must not start on a damaged memory")

    monkeypatch.setattr(agent.service, "AgentService", no_service)
    monkeypatch.setattr(cli, "_log_to_file", lambda path, verbose: None)
    assert cli.run_chat(_parse("--memory", str(mem))) == 2
    err = capsys.readouterr().err
    assert err.startswith("pga: the memory database") and "is damaged" in err
    assert (mem / DB_NAME).read_bytes() == b"not a database" * 100  # left as it was


def test_adding_the_parser_imports_nothing_heavy() -> None:
    code = (
        "import argparse, sys; from tui import cli; "
        "cli.add_parser(argparse.ArgumentParser().add_subparsers()); "
        "print(sorted(m for m in ('textual', 'torch', 'mujoco', 'textual_image') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("argv", [["chat", "--help"]])
def test_help_runs(argv, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 0 and "--connect ENDPOINT" in capsys.readouterr().out
