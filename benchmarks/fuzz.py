"""Bad input: random and malformed utterances through the dialogue, malformed Zenoh payloads to
the agent's remote keys and to the sim robot node's keys.

Each input must get a clear answer (a non-empty reply, or an error reply saying what is
wrong) within `HANG_SECONDS`, nothing may raise, and the memory must be exactly as before
(`fingerprint`). The utterances run through the real parser and dialogue manager on a real
memory; the robot is a stand-in that is switched off (`DeadRobot`), so any request that needs
the arm is answered "I can't do that now" and nothing is learned or moved. The generators
never produce a memory edit that needs no confirmation (rename, "call my …"), so "memory
unchanged" is a fair check.
"""

from __future__ import annotations

import base64
import json
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from skills.robot import RobotUnavailable

HANG_SECONDS = 5.0  # [s] an answer slower than this counts as a hang
HUGE = 1_000_000  # [chars] the "huge" utterances
NAMES = ("coffee mug", "sleeping pills", "vitamins", "phone", "wallet", "keys", "mug", "")
TEMPLATES = (  # requests that never edit the memory without a yes
    "bring me my {n}",
    "get {o}'s {n}",
    "where is my {n}?",
    "do you see my {n}",
    "what do you know about my {n}",
    "what is this",
    "which of these are mine?",
    "what do you know?",
    "help",
    "stop",
    "cancel",
    "i am {o}",
    "forget my {n}",  # asks first; the fuzz never says yes
)
OWNERS = ("Alex", "Sam", "Kim", "", "Ünïcødé", "x" * 40)
WORDS = ("the", "a", "my", "on", "left", "right", "blue", "red", "get", "where", "is", "of",
         "please", "mug", "pills", "robot", "table", "😀", "🤖", "ß", "東京", "مرحبا", "\u200b",
         "\u202e", "\ufeff", "\ud800", "NaN", "None", "null", "'; DROP TABLE objects;--", "%s",
         "{0}", "\\x00", "../../etc/passwd", "<script>", "*", "?", "$", "#", "/")  # fmt: skip


def _random_unicode(rng: np.random.Generator, n: int) -> str:
    cps = rng.integers(0, 0x110000, size=n)
    return "".join(chr(int(c)) for c in cps)


def utterances(rng: np.random.Generator, n: int, huge_every: int = 500) -> Iterator[str]:
    """`n` random and malformed utterances, of every kind in turn."""
    kinds = ("empty", "unicode", "control", "bytes", "template", "mutated", "salad", "long")
    for i in range(n):
        if huge_every and i % huge_every == huge_every - 1:
            yield (
                ("my " * (HUGE // 3 + 1)) if i % 2 else _random_unicode(rng, 64) * (HUGE // 64 + 1)
            )
            continue
        kind = kinds[i % len(kinds)]
        if kind == "empty":
            yield str(rng.choice(["", " ", "\n", "\t\t", "\x00", "   \r\n ", "\u3000", "..."]))
        elif kind == "unicode":
            yield _random_unicode(rng, int(rng.integers(1, 80)))
        elif kind == "control":
            yield "".join(chr(int(c)) for c in rng.integers(0, 32, size=int(rng.integers(1, 40))))
        elif kind == "bytes":
            raw = rng.integers(0, 256, size=int(rng.integers(1, 120)), dtype=np.uint8).tobytes()
            yield raw.decode(
                "utf-8", errors=str(rng.choice(["replace", "ignore", "surrogateescape"]))
            )
        elif kind in ("template", "mutated"):
            t = str(rng.choice(TEMPLATES)).format(n=rng.choice(NAMES), o=rng.choice(OWNERS))
            yield t if kind == "template" else _mutate(rng, t)
        elif kind == "salad":
            yield " ".join(str(w) for w in rng.choice(WORDS, size=int(rng.integers(1, 30))))
        else:
            yield " ".join(
                [str(rng.choice(TEMPLATES)).format(n="mug", o="Sam")] * int(rng.integers(20, 400))
            )


def _mutate(rng: np.random.Generator, text: str) -> str:
    chars = list(text)
    for _ in range(int(rng.integers(1, 6))):
        op = int(rng.integers(4))
        k = int(rng.integers(0, len(chars) + 1))
        if op == 0 and chars:  # delete
            del chars[min(k, len(chars) - 1)]
        elif op == 1:  # insert junk
            chars.insert(
                k, chr(int(rng.choice([0, 7, 27, 0x200B, 0x202E, 0xFEFF, 0xD800, 0x1F600])))
            )
        elif op == 2:
            chars = list("".join(chars).upper() if rng.random() < 0.5 else "".join(chars)[::-1])
        else:
            chars.insert(k, str(rng.choice(WORDS)))
    return "".join(chars)


# -- the memory ------------------------------------------------------------------------------
def fingerprint(memory) -> dict:
    """Everything a person could lose: users, objects, images per kind, labelled nodes per
    object and source, models. Equal fingerprints: nothing was learned, forgotten or edited."""
    table = memory.node_table()
    labels: dict[str, int] = {}
    for lab, src in zip(table.labels.tolist(), table.sources.tolist(), strict=True):
        if src:
            labels[f"{lab}/{src}"] = labels.get(f"{lab}/{src}", 0) + 1
    return {
        "users": sorted((u.id, u.name) for u in memory.list_users()),
        "objects": sorted(
            (o.id, o.owner, o.name, tuple(o.paraphrases)) for o in memory.list_objects()
        ),
        "images": dict(memory.stats().images),
        "nodes": len(table),
        "labels": labels,
        "models": sorted((m.id, m.kind, m.stale) for m in memory.models()),
        "teaches": sorted((t.id, t.state) for t in memory.unfinished_teaches()),
    }


class DeadRobot:
    """A robot that is switched off: every call fails as a missing robot node does."""

    alive = False
    keys = SimpleNamespace(robot="sim")

    def on_liveliness(self, fn: Callable[[bool], None]) -> None:
        del fn

    def __getattr__(self, name: str) -> Any:
        def unavailable(*args: object, **kw: object) -> None:
            raise RobotUnavailable("robot node 'sim' is not answering — is `pga sim` running?")

        return unavailable


def warm_up(dm) -> None:
    """Load the parser's models (the sentence encoder, the intent prototypes: seconds, once)
    before the clock starts: a one-off load is not a hang."""
    dm.handle("wat do yu now")


@dataclass
class FuzzStats:
    inputs: int = 0
    answered: int = 0
    crashed: int = 0  # raised instead of answering
    hung: int = 0  # answered later than HANG_SECONDS (or not at all)
    slowest: float = 0.0  # [s]
    examples: list[str] = field(default_factory=list)  # the first few failures

    def fail(self, what: str) -> None:
        if len(self.examples) < 10:
            self.examples.append(what[:300])


def fuzz_dialogue(memory, n: int, seed: int = 0, text_encoder=None) -> FuzzStats:
    """`n` utterances through a DialogueManager on `memory` with a switched-off robot."""
    from agent.core import Agent, AgentConfig
    from agent.dialogue import DialogueManager

    agent = Agent(DeadRobot(), memory, AgentConfig())
    if text_encoder is not None:
        agent._text = text_encoder
    dm = DialogueManager(agent, "Alex")
    warm_up(dm)
    stats = FuzzStats()
    for text in utterances(np.random.default_rng(seed), n):
        stats.inputs += 1
        t0 = time.monotonic()
        try:
            replies = dm.handle(text)
        except Exception as exc:  # noqa: BLE001 - counted: this is what the fuzz looks for
            stats.crashed += 1
            stats.fail(f"{text[:80]!r}: {exc.__class__.__name__}: {exc}")
            continue
        dt = time.monotonic() - t0
        stats.slowest = max(stats.slowest, dt)
        if dt > HANG_SECONDS:
            stats.hung += 1
            stats.fail(f"{text[:80]!r}: {dt:.1f} s")
        if replies and all(isinstance(r.text, str) and r.text.strip() for r in replies):
            stats.answered += 1
        else:
            stats.fail(f"{text[:80]!r}: no clear reply {[r.text for r in replies]}")
    return stats


# -- Zenoh payloads --------------------------------------------------------------------------
def payloads(rng: np.random.Generator, n: int, fields: tuple[str, ...]) -> Iterator[bytes | None]:
    """`n` malformed request payloads for a JSON key whose fields are `fields`."""
    values: list[Any] = [None, True, 0, -1, 1e308, "x", "", [], {}, [1, 2], {"a": 1}, "\x00",
                         "😀" * 100, list(range(1000)), [[0.0] * 6] * 3]  # fmt: skip
    for i in range(n):
        kind = i % 9
        if kind == 0:
            yield None if rng.random() < 0.5 else b""
        elif kind == 1:
            yield rng.integers(0, 256, size=int(rng.integers(1, 2000)), dtype=np.uint8).tobytes()
        elif kind == 2:
            yield str(
                rng.choice(["{", "[1,", '{"text": }', "nul", '"\\ud800"', "NaN", "1e999"])
            ).encode()
        elif kind == 3:  # JSON that is not an object
            yield json.dumps(values[int(rng.integers(len(values)))]).encode()
        elif kind == 4:  # right keys, wrong types
            body = {f: values[int(rng.integers(len(values)))] for f in fields if rng.random() < 0.7}
            yield json.dumps(body).encode()
        elif kind == 5:  # unknown fields
            yield json.dumps(
                {"speaker": "Sam", "zzz": 1, fields[0] if fields else "x": "y"}
            ).encode()
        elif kind == 6:  # huge (an image's worth of bytes in a field)
            size = int(rng.choice([100_000, 1_500_000, 5_000_000]))
            blob = base64.b64encode(
                rng.integers(0, 256, size=size * 3 // 4, dtype=np.uint8).tobytes()
            )
            yield b'{"' + (fields[-1] if fields else "x").encode() + b'": "' + blob + b'"}'
        elif kind == 7:  # deep nesting
            depth = int(rng.integers(100, 100_000))
            yield b"[" * depth + b"]" * depth
        else:  # NaN / infinities, which Python's json accepts
            yield ("{" + ", ".join(f'"{f}": NaN' for f in fields) + "}").encode()


@dataclass
class KeyFuzz:
    key: str
    fields: tuple[str, ...]


def fuzz_keys(
    session, targets: list[KeyFuzz], n: int, seed: int = 0, timeout: float = HANG_SECONDS
) -> FuzzStats:
    """`n` malformed queries spread over `targets`; each must get a reply (ok or error)."""
    rng = np.random.default_rng(seed)
    stats = FuzzStats()
    gens = {t.key: payloads(rng, n, t.fields) for t in targets}
    for i in range(n):
        t = targets[i % len(targets)]
        body = next(gens[t.key])
        stats.inputs += 1
        t0 = time.monotonic()
        try:
            replies = list(session.get(t.key, payload=body, timeout=timeout))
        except Exception as exc:  # noqa: BLE001 - counted
            stats.crashed += 1
            stats.fail(f"{t.key} {body[:60] if body else body!r}: {exc}")
            continue
        dt = time.monotonic() - t0
        stats.slowest = max(stats.slowest, dt)
        if not replies:
            stats.hung += 1
            stats.fail(f"{t.key} {body[:60] if body else body!r}: no reply in {dt:.1f} s")
            continue
        r = replies[0]
        text = (r.ok or r.err).payload.to_bytes() if (r.ok or r.err) is not None else b""
        if r.ok is not None and t.key.endswith("/camera"):
            stats.answered += 1  # an empty camera request is a valid one
        elif r.err is not None and b"error" in text:
            stats.answered += 1
        elif r.ok is not None and text:
            stats.answered += 1  # a valid request in all the noise (e.g. an empty body)
        else:
            stats.fail(f"{t.key}: unclear reply {text[:120]!r}")
    return stats


NODE_TARGETS = [
    KeyFuzz("robot/trajectory", ("times", "positions", "velocities")),
    KeyFuzz("robot/gripper", ("command", "q")),
    KeyFuzz("robot/camera", ()),
    KeyFuzz("sim/objects", ("boxes",)),
    KeyFuzz("sim/place", ("name", "spot", "pose", "yaw", "remove")),
    KeyFuzz("sim/reset", ("kind", "seed", "include", "household")),
    KeyFuzz("robot/state", ()),
    KeyFuzz("robot/description", ()),
]


def node_targets(robot: str = "sim") -> list[KeyFuzz]:
    return [KeyFuzz(f"pga/{robot}/{t.key}", t.fields) for t in NODE_TARGETS]


def agent_targets(robot: str = "sim") -> list[KeyFuzz]:
    say = f"pga/{robot}/agent/say"
    return [
        KeyFuzz(f"{say}/Alex", ("text", "wav_b64", "id")),
        KeyFuzz(say, ("text", "id")),
        KeyFuzz(f"{say}/Sam", ("wav_b64",)),
        KeyFuzz(f"pga/{robot}/agent/memory", ()),
    ]


class DialogueAgent:
    """What `RemoteServer` serves: a DialogueManager on the memory, with a dead robot."""

    def __init__(self, memory, text_encoder=None) -> None:
        from agent.core import Agent, AgentConfig
        from agent.dialogue import DialogueManager

        agent = Agent(DeadRobot(), memory, AgentConfig())
        if text_encoder is not None:
            agent._text = text_encoder
        self.memory = memory
        self.bus = agent.bus
        self.dialogue = DialogueManager(agent, "Alex")
        warm_up(self.dialogue)

    def say(self, text: str, speaker: str | None = None, unsure: bool = False):
        return self.dialogue.handle(text, speaker, unsure=unsure)

    def stop(self) -> None:
        self.dialogue.stop()


def not_heard(_wav: bytes) -> Any:
    """A transcriber that hears nothing (random audio is noise)."""
    return SimpleNamespace(text="", ok=False)
