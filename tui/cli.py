"""`pga chat`: the terminal chat with an embedded agent, or attached to a `pga serve`
(`--agent ENDPOINT --user NAME`, `tui.remote`).

`add_parser(sub)` adds the sub-command to `pga`'s parser; it imports nothing heavy (textual is
imported only when the chat runs). `python -m tui.cli chat …` runs it on its own.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

DEFAULT_LOG = Path(tempfile.gettempdir()) / "pga-chat.log"  # the TUI owns the terminal
DEFAULT_REMINISCENCE = 400  # tables, as agent.service.ServiceConfig (not imported: keep light)


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    chat = sub.add_parser(
        "chat",
        help="talk to the robot in the terminal (starts its sim unless --connect or --agent)",
        description=(
            "The chat: teach the robot your things, ask for them, watch it work. With no "
            "options: the demo household, a sim robot started and stopped with the chat, "
            "the memory in its default place. With --agent: the same chat attached to an "
            "agent that `pga serve` runs elsewhere (docs/remote.md)."
        ),
    )
    chat.add_argument(
        "--user", default=None,
        help="who is speaking (default: the household's); with --agent: your user name on "
        "the service (required)",
    )  # fmt: skip
    chat.add_argument("--household", default="demo", help="household name (default: demo)")
    chat.add_argument("--memory", default=None, help="memory folder (default: $PGA_MEMORY or "
                      "~/.local/share/pga/memory)")  # fmt: skip
    chat.add_argument(
        "--connect", default=None, metavar="ENDPOINT",
        help="use the robot node running at this Zenoh endpoint instead of starting a sim "
        "(the chat runs the agent itself)",
    )  # fmt: skip
    chat.add_argument("--voice", action="store_true", help="speak replies aloud (Ctrl+T: talk)")
    chat.add_argument(
        "--reminiscence", type=int, default=DEFAULT_REMINISCENCE, metavar="N",
        help=f"tables to collect in the background (default {DEFAULT_REMINISCENCE}; 0: none)",
    )  # fmt: skip
    chat.add_argument("--fast", action="store_true", help="sim physics as fast as possible")
    chat.add_argument("--log", default=str(DEFAULT_LOG), help=f"log file (default {DEFAULT_LOG})")
    remote = chat.add_argument_group(
        "attach to a remote agent (`pga serve`; docs/remote.md)",
        "The agent, its robot and its memory run in the service; the chat speaks as --user, "
        "shows the events and the memory. /show, /arrange and /camera drive a sim directly "
        "and are not available. --household, --memory, --connect, --fast and "
        "--reminiscence are the service's own options there.",
    )
    remote.add_argument(
        "--agent", default=None, metavar="ENDPOINT",
        help="the service's Zenoh endpoint, e.g. tcp/192.168.1.20:7448 (pga serve's "
        "default: tcp/127.0.0.1:7448)",
    )  # fmt: skip
    remote.add_argument("--robot", default="sim", help="robot name in pga/<robot>/… (default sim)")
    from agent.remote_cli import add_login_options

    add_login_options(remote)
    chat.set_defaults(func=run_chat)
    return chat


def _log_to_file(path: str, verbose: bool) -> None:
    """Log to a file: a stream handler would write over the chat's screen."""
    root = logging.getLogger()
    terminal = {id(s) for s in (sys.stderr, sys.stdout, sys.__stderr__, sys.__stdout__)}
    for old in list(root.handlers):
        if isinstance(old, logging.StreamHandler) and id(old.stream) in terminal:
            root.removeHandler(old)
    handler = logging.FileHandler(path, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root.addHandler(handler)
    root.setLevel(logging.DEBUG if verbose else logging.INFO)


def run_chat(args: argparse.Namespace) -> int:
    if getattr(args, "agent", None):
        return run_remote_chat(args)
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
    _log_to_file(args.log, bool(getattr(args, "verbose", False)))
    from agent.runtime import memory_path
    from agent.service import AgentService, ServiceConfig
    from tui.app import ChatApp  # imports textual-image, before App.run()

    problem = _memory_problem(memory_path(args.memory))
    if problem:  # said here: once the chat's screen is up, it would only reach the log
        print(f"pga: {problem}", file=sys.stderr)
        return 2
    cfg = ServiceConfig(
        household=args.household,
        memory=memory_path(args.memory),
        connect=args.connect,
        fast=args.fast,
        robot=getattr(args, "robot", "sim"),
        speaker=args.user,
        reminiscence=max(0, args.reminiscence),
    )
    service = AgentService(cfg)
    app = ChatApp(service, household=args.household, voice=args.voice)
    try:
        app.run()
    finally:
        print("pga: stopping the robot…", file=sys.stderr)
        service.close()
    return app.return_code or 0


def _memory_problem(path) -> str | None:
    """Why the memory at `path` cannot be opened (damaged, from a newer pga, not a pga
    memory), or None; a folder with no memory yet is fine (the agent makes it)."""
    from memory import Memory, MemoryStoreError
    from memory.paths import DB_NAME

    if not (path / DB_NAME).exists():
        return None
    try:
        with Memory.open(path):
            return None
    except MemoryStoreError as exc:
        return str(exc)


def run_remote_chat(args: argparse.Namespace) -> int:
    """The chat attached to `pga serve` at `args.agent`: connect (and log in) first, so a
    service that is down or a refused login is a message and exit status 2, not a screen."""
    from skills.errors import PgaError

    if args.connect:
        print(
            "pga: --connect names the robot node of the chat's own agent; with --agent the "
            "service drives its robot (give `pga serve --connect` instead)",
            file=sys.stderr,
        )
        return 2
    if not args.user:
        print("pga: --agent needs --user NAME, your user name on the service", file=sys.stderr)
        return 2
    _log_to_file(args.log, bool(getattr(args, "verbose", False)))
    from agent.remote.terminal import login
    from tui.remote import RemoteChatService

    try:
        service = RemoteChatService(args.agent, login(args), robot=args.robot)
        service.start()
    except (PgaError, ValueError) as exc:
        print(f"pga: {exc}", file=sys.stderr)
        return 2
    from tui.app import ChatApp

    app = ChatApp(service, household=args.household, voice=args.voice)
    try:
        app.run()
    finally:
        service.close()
    return app.return_code or 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="pga")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    add_parser(parser.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    args = parser.parse_args(argv)
    from skills.errors import PgaError

    try:
        return int(args.func(args))
    except PgaError as exc:
        print(f"pga: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
