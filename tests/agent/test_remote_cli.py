"""`pga serve --make-certs|--add-user` and `pga remote say`: bad input is refused with one clear
line and changes nothing. In process, no service and no connection."""

from __future__ import annotations

import getpass
import io
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from agent.cli import main
from agent.remote.users import UserStore

needs_openssl = pytest.mark.skipif(shutil.which("openssl") is None, reason="needs openssl")


def _sans(cert: Path) -> str:
    done = subprocess.run(
        ["openssl", "x509", "-in", str(cert), "-noout", "-ext", "subjectAltName"],
        capture_output=True,
        text=True,
        check=True,
    )
    return done.stdout


# -- --make-certs ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("option", "value", "says"),
    [
        ("--server-ip", "notanip", "--server-ip 'notanip' is not an IP address"),
        ("--server-dns", "a,IP:10.0.0.9", "--server-dns 'a,IP:10.0.0.9' is not a host name"),
        ("--client", "Bob/../x", "invalid user name"),
    ],
)
def test_make_certs_refuses_a_bad_address_before_writing_anything(
    tmp_path: Path, capsys, option, value, says
) -> None:
    certs, auth = tmp_path / "certs", tmp_path / "auth"
    argv = ["serve", "--auth-dir", str(auth), "--make-certs", str(certs), "--client", "Bob"]
    assert main([*argv, option, value]) == 2
    assert says in capsys.readouterr().err
    assert not certs.exists()  # no ca.key, ca.pem, server.key, server.csr
    assert UserStore(auth).users() == []  # Bob is not registered either


def test_make_certs_refuses_a_file_for_the_folder(tmp_path: Path, capsys) -> None:
    file = tmp_path / "somefile.txt"
    file.write_text("mine\n")
    for target in (file, file / "certs"):
        assert main(["serve", "--auth-dir", str(tmp_path / "a"), "--make-certs", str(target)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("pga: ") and "is a file" in err and "Traceback" not in err
    assert file.read_text() == "mine\n"


@needs_openssl
def test_make_certs_again_says_what_it_kept_and_how_to_remake_it(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    monkeypatch.chdir(tmp_path)  # a relative DIR, as people type it
    argv = ["serve", "--auth-dir", "auth", "--make-certs", "certs"]
    assert main(argv) == 0
    assert "wrote" in capsys.readouterr().out
    before = Path("certs/server.pem").read_bytes()
    assert main([*argv, "--server-ip", "192.168.1.20"]) == 0
    out = capsys.readouterr().out
    assert "kept certs/server.pem" in out and "delete server.pem and server.key" in out
    assert Path("certs/server.pem").read_bytes() == before  # kept, as before
    Path("certs/server.pem").unlink()
    Path("certs/server.key").unlink()
    assert main([*argv, "--server-ip", "192.168.1.20"]) == 0
    assert "IP Address:192.168.1.20" in _sans(Path("certs/server.pem"))


# -- passwords without a terminal ----------------------------------------------------------------
def test_add_user_with_nothing_on_stdin_says_there_is_no_terminal(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO(""))  # `</dev/null`
    assert main(["serve", "--auth-dir", str(tmp_path), "--add-user", "Bob"]) == 2
    err = capsys.readouterr().err
    assert "no terminal to ask for the password" in err and "--password-stdin" in err
    assert "8 to 128" not in err
    assert UserStore(tmp_path).users() == []


def test_add_user_password_stdin_with_nothing_there(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO(""))
    argv = ["serve", "--auth-dir", str(tmp_path), "--add-user", "Bob", "--password-stdin"]
    assert main(argv) == 2
    assert "no password on stdin" in capsys.readouterr().err
    assert UserStore(tmp_path).users() == []


def test_remote_ask_password_without_a_terminal_is_one_clear_line(monkeypatch, capsys) -> None:
    def no_terminal(prompt: str = "") -> str:
        raise EOFError  # what getpass does with no terminal and nothing on stdin

    monkeypatch.setattr(getpass, "getpass", no_terminal)
    assert main(["remote", "say", "hi", "--user", "Alex", "--ask-password"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pga: no terminal to ask for the password") and "--password-file" in err


# -- pga remote say --audio ------------------------------------------------------------------------
@pytest.mark.parametrize("what", ["missing", "folder", "garbage"])
def test_remote_say_checks_the_wav_before_connecting(
    tmp_path: Path, monkeypatch, capsys, what
) -> None:
    from agent.remote import terminal

    monkeypatch.setattr(terminal, "_client", lambda _a: pytest.fail("must not connect"))
    paths = {"missing": tmp_path / "x.wav", "folder": tmp_path, "garbage": tmp_path / "n.wav"}
    path = paths[what]
    if what == "garbage":
        path.write_bytes(b"\x00\x01" * 500)
    assert main(["remote", "say", "--audio", str(path), "--user", "Alex"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pga: ") and str(path) in err and "Traceback" not in err


def test_remote_say_refuses_words_and_audio_together(tmp_path: Path, capsys) -> None:
    wav = tmp_path / "hi.wav"
    wav.write_bytes(b"")
    assert main(["remote", "say", "hello", "--audio", str(wav), "--user", "Alex"]) == 2
    assert "not both" in capsys.readouterr().err


def test_chat_agent_ask_password_without_a_terminal_is_one_clear_line(monkeypatch, capsys):
    """`pga chat --agent` logs in the same way (`agent.remote.terminal.login`): no terminal
    for the password is said before the chat's screen opens."""
    from tui.cli import main as chat_main

    def no_terminal(prompt: str = "") -> str:
        raise EOFError

    monkeypatch.setattr(getpass, "getpass", no_terminal)
    argv = ["chat", "--agent", "tcp/127.0.0.1:9", "--user", "Alex", "--ask-password"]
    assert chat_main(argv) == 2
    assert "no terminal to ask for the password" in capsys.readouterr().err
