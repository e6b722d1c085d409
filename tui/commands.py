"""Slash commands of the chat (`/show pill_bottle_03`, `/arrange cluttered 3`, …) and the words
that stop the arm; parsed here, carried out by the app."""

from __future__ import annotations

import re
from dataclasses import dataclass

from skills.errors import PgaError

ARRANGEMENTS = ("sparse", "heterogeneous", "homogeneous", "cluttered")  # world/sampler.py kinds
# What a person types to halt the arm while it works (the dialogue takes these as "stop" too).
STOP_WORDS = frozenset({"stop", "halt", "freeze", "cancel", "stop it", "stop now", "stop that"})

COMMANDS_HELP = """| command | what it does |
|---|---|
| `/show NAME` | put a household object on the show spot (no name: pick from a list) |
| `/arrange KIND [SEED]` | lay a new table: `sparse`, `heterogeneous`, `homogeneous`, `cluttered` |
| `/camera` | look at the table again |
| `/stop` | halt the arm now (so does typing *stop*) |
| `/help` | this screen |
| `/quit` | leave the chat (the robot is stopped first) |
"""


class CommandError(PgaError):
    """A slash command the chat cannot run; the message says how to type it."""


@dataclass(frozen=True)
class Show:
    name: str | None = None  # None: let the person pick


@dataclass(frozen=True)
class Arrange:
    kind: str
    seed: int | None = None  # None: the next seed of this session

    def __post_init__(self) -> None:
        if self.kind not in ARRANGEMENTS:
            raise CommandError(
                f"unknown arrangement {self.kind!r}; use one of {', '.join(ARRANGEMENTS)}"
            )


@dataclass(frozen=True)
class Simple:
    name: str  # "help" | "camera" | "stop" | "quit"


Command = Show | Arrange | Simple
_SIMPLE = ("help", "camera", "stop", "quit")


def is_stop(text: str) -> bool:
    """Whether the person asked the arm to stop ("stop", "Stop!", "halt")."""
    return re.sub(r"[^a-z ]", "", text.lower()).strip() in STOP_WORDS


def parse_command(text: str) -> Command | None:
    """The command in `text`, None when it is no command (it goes to the agent)."""
    text = text.strip()
    if not text.startswith("/"):
        return None
    words = text[1:].split()
    name, args = (words[0].lower(), words[1:]) if words else ("", [])
    if name == "show":
        if len(args) > 1:
            raise CommandError("say which object: /show pill_bottle_03 (or /show to pick)")
        return Show(args[0] if args else None)
    if name == "arrange":
        if not args or len(args) > 2:
            raise CommandError(f"say how: /arrange {'|'.join(ARRANGEMENTS)} [SEED]")
        seed = None
        if len(args) == 2:
            if not args[1].isdigit():
                raise CommandError(f"the seed must be a whole number, not {args[1]!r}")
            seed = int(args[1])
        return Arrange(args[0].lower(), seed)
    if name in _SIMPLE and not args:
        return Simple(name)
    known = ", ".join(f"/{c}" for c in ("show", "arrange", *_SIMPLE))
    raise CommandError(f"unknown command {text.split()[0]!r}; the commands are {known}")
