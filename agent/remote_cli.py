"""`pga serve` (the agent over Zenoh) and `pga remote chat|say|watch|memory` (its client).

Wire it into `agent/cli.py` with `remote_cli.add_parsers(sub, DEFAULT_ENDPOINT, DEFAULT_ROBOT)`;
`python -m agent.remote_cli …` runs the same commands on their own.
"""

from __future__ import annotations

import argparse
import getpass
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

from agent.remote.names import DEFAULT_LISTEN, OWNER, ROLES

# What is said when a password cannot be asked for (no terminal, nothing piped in).
NO_TERMINAL_SERVE = (
    "no terminal to ask for the password: pipe it in, one line, with --password-stdin"
)
NO_PASSWORD_ON_STDIN = "no password on stdin: pipe it in as one line"


def add_parsers(sub: Any, endpoint: str | None = None, robot: str = "sim") -> None:
    """Add `serve` and `remote` to the `pga` sub-commands. `endpoint` is the robot node's
    default endpoint (for `serve --connect`'s help)."""
    serve = sub.add_parser(
        "serve",
        help="serve the agent over Zenoh to phones and other computers",
        description="Run the agent and serve it on pga/<robot>/agent/* (docs/remote.md). "
        f"Listens on {DEFAULT_LISTEN} unless --listen says otherwise; beyond loopback, "
        "clients must log in (--add-user, or --tls with --make-certs).",
    )
    serve.add_argument(
        "--listen",
        action="append",
        help=f"Zenoh endpoint to serve on (default {DEFAULT_LISTEN}); "
        "e.g. tcp/0.0.0.0:7448 for the home network",
    )
    serve.add_argument(
        "--connect",
        default=None,
        help="the robot node's endpoint (e.g. tcp/robot.local:7447); default: "
        f"start a sim node here{f' (pga sim uses {endpoint})' if endpoint else ''}",
    )
    serve.add_argument("--robot", default=robot, help="robot name in the keys pga/<robot>/…")
    serve.add_argument("--household", default="demo", help="sim household (default: demo)")
    serve.add_argument("--memory", help="memory folder (default ~/.local/share/pga/memory)")
    serve.add_argument("--speaker", help="who 'my' means without a login (loopback only)")
    serve.add_argument("--fast", action="store_true", help="sim physics as fast as possible")
    serve.add_argument(
        "--reminiscence",
        type=int,
        default=400,
        help="tables to collect in the background (default 400; 0: none)",
    )
    serve.add_argument(
        "--echo",
        action="store_true",
        help="serve a stand-in agent that echoes (no robot, no models)",
    )
    serve.add_argument(
        "--auth-dir",
        type=Path,
        default=None,
        help="users, passwords and certificates (default ~/.config/pga/remote)",
    )
    serve.add_argument("--tls", action="store_true", help="mTLS: clients need a certificate")
    serve.add_argument("--certs", type=Path, help="certificates folder (default AUTH_DIR/certs)")
    serve.add_argument("--no-auth", action="store_true", help="no login (loopback only)")
    who = serve.add_argument_group("users (each of these does its job and exits)")
    who.add_argument("--add-user", metavar="NAME", help="add a user (asks for the password)")
    who.add_argument(
        "--role",
        choices=ROLES,
        default=OWNER,
        help="owner: speak, teach, watch; viewer: watch and read the memory",
    )
    who.add_argument(
        "--password-stdin",
        action="store_true",
        help="read the new password from stdin (one line) instead of asking",
    )
    who.add_argument("--remove-user", metavar="NAME", help="remove a user")
    who.add_argument("--list-users", action="store_true", help="list the users and roles")
    who.add_argument(
        "--make-certs",
        metavar="DIR",
        type=Path,
        help="make a CA and server certificate in DIR (kept if present)",
    )
    who.add_argument(
        "--client",
        action="append",
        default=[],
        metavar="NAME",
        help="with --make-certs: a device certificate for user NAME (repeat)",
    )
    who.add_argument(
        "--server-ip",
        action="append",
        default=[],
        metavar="IP",
        help="with --make-certs: an address clients reach the service by",
    )
    who.add_argument(
        "--server-dns",
        action="append",
        default=[],
        metavar="NAME",
        help="with --make-certs: a host name clients reach the service by",
    )
    serve.add_argument("--ready-file", help=argparse.SUPPRESS)
    serve.set_defaults(func=_friendly(_serve))

    remote = sub.add_parser("remote", help="talk to a `pga serve` agent on another machine")
    rsub = remote.add_subparsers(dest="remote_command", required=True, metavar="WHAT")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--connect",
        default=DEFAULT_LISTEN,
        help=f"the service's endpoint (default {DEFAULT_LISTEN})",
    )
    common.add_argument("--user", required=True, help="your user name on the service")
    common.add_argument("--robot", default=robot, help="robot name (default: sim)")
    add_login_options(common)
    chat = rsub.add_parser("chat", parents=[common], help="a terminal chat with the agent")
    chat.set_defaults(func=_friendly(_terminal("chat")))
    say = rsub.add_parser("say", parents=[common], help="say one thing, print the answer")
    say.add_argument("text", nargs="?", help='e.g. "get my wallet"')
    say.add_argument(
        "--audio", type=Path, help="a WAV file instead of text (any rate; sent as it is)"
    )
    say.add_argument("--json", action="store_true", help="print the answer's JSON")
    say.set_defaults(func=_friendly(_terminal("say")))
    watch = rsub.add_parser("watch", parents=[common], help="print the agent's events")
    watch.add_argument("--json", action="store_true", help="one JSON object per event")
    watch.add_argument("--count", type=int, default=0, help="stop after this many events")
    watch.add_argument("--seconds", type=float, default=0.0, help="stop after this long")
    watch.set_defaults(func=_friendly(_terminal("watch")))
    mem = rsub.add_parser("memory", parents=[common], help="print the memory as JSON")
    mem.add_argument("--owner", help="only this person's objects")
    mem.set_defaults(func=_friendly(_terminal("memory")))


def add_login_options(parser: Any) -> None:
    """The login options of a client of `pga serve` (a password or a device certificate),
    read by `agent.remote.terminal.login`; `pga remote …` and `pga chat --agent` share them.
    `parser` is an ArgumentParser or an argument group."""
    parser.add_argument(
        "--password-file", type=Path, help="a file whose first line is your password"
    )
    parser.add_argument("--ask-password", action="store_true", help="ask for the password")
    parser.add_argument("--tls-cert", type=Path, help="your device certificate (NAME.pem)")
    parser.add_argument("--tls-key", type=Path, help="its private key (NAME.key)")
    parser.add_argument("--ca", type=Path, help="the home CA certificate (ca.pem)")


def _friendly(handler: Any) -> Any:
    """A bad name, role, endpoint or password on the command line is the person's to fix:
    raise it as a PgaError (printed without a traceback by `pga`)."""
    from functools import wraps

    @wraps(handler)
    def run(args: argparse.Namespace) -> int:
        from agent.remote.errors import SetupError

        try:
            return int(handler(args))
        except ValueError as exc:
            raise SetupError(str(exc)) from None

    return run


def _terminal(name: str) -> Any:
    """A `pga remote` command of `agent.remote.terminal`, imported when it runs."""

    def run(args: argparse.Namespace) -> int:
        from agent.remote import terminal

        if name == "say":
            _check_say(args)
        return int(getattr(terminal, name)(args))  # no terminal for a password: terminal.login

    return run


def _check_say(args: argparse.Namespace) -> None:
    """`pga remote say`'s words or WAV file, checked as `pga say` checks them, before it
    connects: a missing, unreadable or non-WAV file is refused with its name."""
    from skills.errors import PgaError

    if args.audio is None:
        return
    if args.text:
        raise PgaError("give the words or --audio FILE.wav, not both")
    from agent.voice.audio import read_wav

    read_wav(args.audio)  # AudioError (a PgaError) names the file and what is wrong


# -- pga serve ---------------------------------------------------------------------------------
def _serve(args: argparse.Namespace) -> int:
    from agent.remote.users import UserStore

    store = UserStore(args.auth_dir)
    if args.add_user:
        return _add_user(store, args)
    if args.remove_user:
        found = store.remove(args.remove_user)
        print(f"removed {args.remove_user}" if found else f"no user {args.remove_user!r}")
        return 0 if found else 1
    if args.list_users:
        users = store.users()
        if not users:
            print(f"no users yet in {store.root}; add one: pga serve --add-user NAME")
        for u in users:
            print(f"{u.name}\t{u.role}\t{'password' if u.password else 'certificate only'}")
        return 0
    if args.make_certs:
        return _make_certs(store, args)
    return _run_service(store, args)


def _add_user(store: Any, args: argparse.Namespace) -> int:
    from agent.remote.names import check_user
    from agent.remote.users import check_password

    name = check_user(args.add_user)
    if args.password_stdin or not sys.stdin.isatty():
        line = sys.stdin.readline()
        if not line:  # stdin ended at once: nothing was piped in
            why = NO_PASSWORD_ON_STDIN if args.password_stdin else NO_TERMINAL_SERVE
            print(f"pga: {why}; nothing changed", file=sys.stderr)
            return 2
        password = line.rstrip("\r\n")
    else:
        try:
            password = getpass.getpass(f"new password for {name}: ")
            again = getpass.getpass("again: ")
        except EOFError:  # Ctrl+D at the prompt
            print("pga: no password given; nothing changed", file=sys.stderr)
            return 2
        if again != password:
            print("pga: the passwords differ; nothing changed", file=sys.stderr)
            return 2
    try:
        check_password(password)
    except ValueError as exc:
        print(f"pga: {exc}; nothing changed", file=sys.stderr)
        return 2
    user = store.add(name, args.role, password)
    print(f"user {user.name} ({user.role}) saved in {store.root}; restart `pga serve` to use it")
    return 0


def _make_certs(store: Any, args: argparse.Namespace) -> int:
    from agent.remote.certs import check_request, kept_files, make_certs

    request = (args.make_certs, args.client, args.server_ip, args.server_dns)
    check_request(*request)  # a bad address or folder: refused before any user or file is made
    kept = kept_files(*request)
    for name in args.client:
        store.add(name, args.role)  # a certificate user (keeps a password if there is one)
    for path in make_certs(*request):
        print(f"wrote {path}")
    for line in kept:
        print(line)
    if args.client:
        print(
            f"registered {', '.join(args.client)} ({args.role}) in {store.root}; give each "
            f"device ca.pem and its clients/NAME.pem + NAME.key (never ca.key)"
        )
    return 0


@contextmanager
def _agent(args: argparse.Namespace) -> Iterator[Any]:
    from agent.runtime import memory_path

    if args.echo:
        from agent.remote.echo import EchoAgent

        mem = None
        if memory_path(args.memory) is not None:  # --memory or $PGA_MEMORY
            from memory import Memory

            mem = Memory.open(memory_path(args.memory))
        try:
            yield EchoAgent(mem, args.speaker or "Alex")
        finally:
            if mem is not None:
                mem.close()
        return
    from agent.service import AgentService, ServiceConfig

    cfg = ServiceConfig(
        household=args.household,
        memory=memory_path(args.memory),
        connect=args.connect,
        robot=args.robot,
        fast=args.fast,
        speaker=args.speaker,
        reminiscence=args.reminiscence,
    )
    with AgentService(cfg) as svc:
        yield svc


def _run_service(store: Any, args: argparse.Namespace) -> int:
    from agent.remote.security import resolve
    from agent.remote.server import RemoteServer, ServeConfig

    listen = tuple(args.listen or [DEFAULT_LISTEN])
    security = resolve(listen, store, tls=args.tls, certs=args.certs, no_auth=args.no_auth)
    cfg = ServeConfig(robot=args.robot, listen=listen, security=security)
    done = threading.Event()

    def on_sigterm(*_: object) -> None:  # `systemctl stop`, `kill`: stop, even while starting
        done.set()
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_sigterm)
    with _agent(args) as agent, RemoteServer(agent, cfg):
        print(
            f"pga agent for robot {args.robot!r} serving on {', '.join(listen)}; "
            f"login: {security.describe()}",
            flush=True,
        )
        if args.ready_file:
            Path(args.ready_file).write_text("ready\n")
        with suppress(KeyboardInterrupt):
            done.wait()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m agent.remote_cli serve|remote …`: the same commands without `pga`."""
    import logging

    from skills.errors import PgaError

    parser = argparse.ArgumentParser(prog="pga")
    parser.add_argument("-v", "--verbose", action="store_true")
    add_parsers(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return int(args.func(args))
    except PgaError as exc:
        print(f"pga: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except OSError as exc:  # as `pga` says it: one line, no traceback
        from agent.cli import os_error_line

        print(f"pga: {os_error_line(exc)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
