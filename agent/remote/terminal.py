"""`pga remote chat|say|watch|memory`: the terminal side of a remote agent."""

from __future__ import annotations

import argparse
import getpass
import json
import sys
import threading
import time
from typing import Any

from agent.events import Event
from agent.remote.client import RemoteClient
from agent.remote.errors import RequestRefused, SetupError
from agent.remote.security import Login

CHAT_EVENTS = ("progress", "motion", "grasp", "image", "memory")  # the replies come as answers
NO_TERMINAL = (
    "no terminal to ask for the password (--ask-password): give it with --password-file FILE, "
    "a file whose first line is the password (--password-file /dev/stdin reads it from a pipe)"
)


def login(args: argparse.Namespace) -> Login:
    """The login the options describe: a password file, a prompt, a certificate, or none."""
    password = None
    if args.password_file:
        try:
            password = args.password_file.read_text(encoding="utf-8").splitlines()[0]
        except (OSError, IndexError):
            raise SetupError(f"cannot read a password from {args.password_file}") from None
    elif args.ask_password:
        try:
            password = getpass.getpass(f"password for {args.user}: ")
        except EOFError:  # no terminal, and nothing on stdin (`pga remote …`, `pga chat --agent`)
            raise SetupError(NO_TERMINAL) from None
    return Login(args.user, password, args.tls_cert, args.tls_key, args.ca)


def _client(args: argparse.Namespace) -> RemoteClient:
    return RemoteClient(args.connect, login(args), robot=args.robot)


def describe(event: Any) -> str:
    """One line for an event, as `watch` and `chat` print it."""
    k = event.kind
    if k == "reply":
        return f"agent: {event.text}"
    if k == "progress":
        return f"[{event.task} {event.fraction:.0%}] {event.message}".rstrip()
    if k == "image":
        return f"[image {len(event.png) // 1024} KB, {len(event.boxes)} boxes] {event.caption}"
    if k == "motion":
        return f"[arm {event.state}] {event.what}".rstrip()
    if k == "grasp":
        how = "held" if event.ok else f"failed: {event.reason}"
        return f"[grasp {event.object}: {how}]"
    if k == "memory":
        who = f"{event.owner}'s " if event.owner else ""
        return f"[memory {event.change}] {who}{event.name}".rstrip()
    if k == "status":
        return f"[status {event.state}, robot {event.robot}, speaker {event.speaker}]"
    return f"[{k}]"


def say(args: argparse.Namespace) -> int:
    if not args.text and not args.audio:
        print("pga: say what? Give the words, or --audio FILE.wav", file=sys.stderr)
        return 2
    audio = args.audio.read_bytes() if args.audio else None
    with _client(args) as client:
        answer = client.say(args.text) if audio is None else client.say_audio(audio)
    if args.json:
        print(json.dumps(answer.raw))
        return 0
    if answer.heard is not None:
        print(f"(heard: {answer.heard!r})")
    for r in answer.replies:
        print(r.text)
    return 0


def chat(args: argparse.Namespace) -> int:
    def show(event: Event) -> None:
        if event.kind in CHAT_EVENTS:
            print(f"  {describe(event)}", flush=True)

    with _client(args) as client:
        client.watch(show)
        print(f"connected to {args.connect} as {args.user}; /quit or Ctrl-D to leave")
        while True:
            try:
                line = input(f"{args.user}> ").strip()
            except EOFError:
                print()
                return 0
            if line in ("/quit", "/exit"):
                return 0
            if not line:
                continue
            try:
                for r in client.say(line).replies:
                    print(f"agent: {r.text}", flush=True)
            except RequestRefused as exc:
                print(f"pga: {exc}", flush=True)


def watch(args: argparse.Namespace) -> int:
    enough = threading.Event()
    lock = threading.Lock()
    count = 0

    def show(event: Event) -> None:
        nonlocal count
        with lock:
            print(json.dumps(event.to_dict()) if args.json else describe(event), flush=True)
            count += 1
            if args.count and count >= args.count:
                enough.set()

    with _client(args) as client:
        client.watch(show)
        print(f"watching {client.keys.events} on {args.connect}", file=sys.stderr, flush=True)
        deadline = time.monotonic() + args.seconds if args.seconds else None
        while not enough.wait(0.2):
            if deadline is not None and time.monotonic() > deadline:
                break
            if not client.alive:
                print(f"pga: the agent on {args.connect} went away", file=sys.stderr)
                return 1
    return 0


def memory(args: argparse.Namespace) -> int:
    with _client(args) as client:
        print(json.dumps(client.memory(args.owner), indent=2))
    return 0
