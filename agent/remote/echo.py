"""A stand-in agent with no robot and no models: `pga serve --echo`.

It answers at once, so a phone app or a script can be developed against the real protocol,
and tests and benchmarks can exercise the service without a sim. It keeps the dialogue's
`speaker` rule (`dialogue.speaker` is who "my" refers to) and understands a few phrases:

* "this is my NAME" — adds NAME to the speaker's objects in the memory (if one is open);
* "whose turn" / anything else — "<speaker> said: <text>";
* "slow N" — takes N seconds (at most 5) to answer, with progress events;
* "show" — publishes a small camera image event.
"""

from __future__ import annotations

import re
import threading
from typing import Any

from agent.events import EventBus, ImageShown, MemoryChanged, Progress, Reply, Status

MAX_SLOW = 5.0  # [s] the longest "slow N" turn
_PNG_1PX = bytes.fromhex(
    "89504e470d0a1a0a0000000d4948445200000001000000010802000000907753de0000000c4944415408d763"
    "f8cfc0f00000030101009e6e2a4c0000000049454e44ae426082"
)


class _Dialogue:
    def __init__(self, speaker: str) -> None:
        self.speaker = speaker


class EchoAgent:
    """`say(text, speaker)`, `stop()`, `bus`, `memory` — what `RemoteServer` needs."""

    def __init__(self, memory: Any = None, speaker: str = "Alex") -> None:
        self.bus = EventBus()
        self.memory = memory
        self.dialogue = _Dialogue(speaker)
        self.turn = 0
        self._stop = threading.Event()
        self._lock = threading.Lock()

    def stop(self) -> None:
        self._stop.set()

    def say(self, text: str, speaker: str | None = None, unsure: bool = False) -> list[Reply]:
        if not self._lock.acquire(blocking=False):
            raise RuntimeError("EchoAgent.say is not re-entrant: serialise the calls")
        try:
            if speaker:
                self.dialogue.speaker = speaker
            self.turn += 1
            self._stop.clear()
            if unsure:  # as the real dialogue does for an action heard unsurely
                lines = [f"Did you say “{text.strip()}”?"]
            else:
                lines = self._handle(text.strip(), self.dialogue.speaker)
            replies = [Reply(line, turn=self.turn) for line in lines]
            for r in replies:
                self.bus.publish(r)
            self.bus.publish(Status("idle", speaker=self.dialogue.speaker, turn=self.turn))
            return replies
        finally:
            self._lock.release()

    def _handle(self, text: str, who: str) -> list[str]:
        low = text.lower()
        m = re.match(r"^(?:i am|i'm|this is) ([a-z][a-z]*)$", low)
        if m and low.split()[-1] not in ("it", "mine"):
            self.dialogue.speaker = m.group(1).capitalize()  # what the real dialogue does
            return [f"Hello {self.dialogue.speaker}!"]
        m = re.match(r"^this is my (.+)$", low)
        if m:
            name = m.group(1)
            if self.memory is not None:
                obj = self.memory.add_object(self.memory.ensure_user(who).id, name)
                self.bus.publish(MemoryChanged("taught", obj.id, who, name, turn=self.turn))
            return [f"OK {who}, that is your {name}."]
        m = re.match(r"^slow ([0-9.]+)$", low)
        if m:
            seconds = min(float(m.group(1)), MAX_SLOW)
            steps = 5
            for i in range(steps):
                if self._stop.wait(seconds / steps):
                    return ["Stopped."]
                self.bus.publish(Progress("echo", (i + 1) / steps, "working", turn=self.turn))
            return [f"{who} said: {text}"]
        if low == "show":
            self.bus.publish(
                ImageShown(_PNG_1PX, (((0, 0, 1, 1), "dot"),), "a dot", turn=self.turn)
            )
            return ["Here is what I see."]
        return [f"{who} said: {text}"]
