"""A scripted fake of `agent.service.AgentService` for the chat tests: the same attributes
(`say`, `stop`, `bus`, `robot`, `memory`, `dialogue`, `agent`), realistic events with short
sleeps, and a fetch that blocks until it is stopped (when asked to)."""

from __future__ import annotations

import io
import threading
import time
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from agent.events import (
    EventBus,
    GraspResult,
    ImageShown,
    MemoryChanged,
    Motion,
    Progress,
    Reply,
    Status,
)
from skills.robot import RobotUnavailable

STEP_S = 0.01  # [s] between progress events: enough for the UI to see them move


def table_rgb(seed: int = 0) -> np.ndarray:
    """A 640×480 'camera frame': a wooden table with a few coloured things on it."""
    rng = np.random.default_rng(seed)
    rgb = np.zeros((480, 640, 3), dtype=np.uint8)
    rgb[:] = (150, 110, 70)
    rgb[:120] = (200, 200, 210)  # the wall
    for _ in range(5):
        x, y = int(rng.integers(40, 560)), int(rng.integers(160, 400))
        rgb[y : y + 60, x : x + 40] = rng.integers(30, 255, size=3)
    rgb[330:420, 290:350] = (240, 240, 240)  # the white pill bottle on the show spot
    return rgb


def png(rgb: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return buf.getvalue()


SHOW_BOX = (290, 330, 350, 420)  # where table_rgb puts the pill bottle


class FakeRobot:
    def __init__(self) -> None:
        self.calls: list[tuple] = []
        self.dead = False

    def _check(self) -> None:
        if self.dead:
            raise RobotUnavailable("no robot node answers on pga/sim (is `pga sim` running?)")

    def sim_place(self, name: str, spot: str | None = None) -> dict:
        self._check()
        self.calls.append(("sim_place", name, spot))
        return {"name": name, "spot": spot}

    def sim_reset(self, kind: str = "heterogeneous", seed: int = 0) -> dict:
        self._check()
        self.calls.append(("sim_reset", kind, seed))
        return {"objects": [{"name": f"thing_{i}"} for i in range(7)]}

    def camera(self) -> SimpleNamespace:
        self._check()
        self.calls.append(("camera",))
        return SimpleNamespace(rgb=table_rgb())

    def stop(self) -> None:
        self.calls.append(("stop",))


@dataclass
class _Object:
    id: int
    owner: int
    name: str
    paraphrases: tuple[str, ...] = ()


class FakeMemory:
    def __init__(self) -> None:
        self.objects: list[_Object] = []
        self.users = [SimpleNamespace(id=1, name="Alex"), SimpleNamespace(id=2, name="Sam")]
        self._view = png(table_rgb())

    def list_objects(self) -> list[_Object]:
        return list(self.objects)

    def list_users(self) -> list[SimpleNamespace]:
        return list(self.users)

    def stats(self) -> SimpleNamespace:
        per = tuple(
            SimpleNamespace(object_id=o.id, view_images=10, nodes={"propagated": 17})
            for o in self.objects
        )
        return SimpleNamespace(per_object=per)

    def images(self, kind=None, *, object_id=None) -> list[SimpleNamespace]:
        return [SimpleNamespace(id=100 + object_id)] if object_id is not None else []

    def image_bytes(self, image_id: int) -> bytes:
        return self._view


@dataclass
class FakeService:
    """`block_fetch`: a fetch waits (up to `block_s`) until `stop()` is called."""

    block_fetch: bool = False
    block_s: float = 10.0
    bus: EventBus = field(default_factory=EventBus)
    robot: FakeRobot = field(default_factory=FakeRobot)
    memory: FakeMemory = field(default_factory=FakeMemory)
    said: list[str] = field(default_factory=list)
    stop_calls: list[float] = field(default_factory=list)  # time.monotonic() of each stop()
    started: bool = False
    closed: bool = False
    turn: int = 0

    def __post_init__(self) -> None:
        self.dialogue = SimpleNamespace(speaker="Alex")
        self.agent = SimpleNamespace(known_objects=lambda: list(self.memory.objects))
        self._stopped = threading.Event()
        self.fetch_started = threading.Event()

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        time.sleep(0.05)
        self.started = True

    def close(self) -> None:
        self.closed = True

    # -- turns -------------------------------------------------------------------------------
    def stop(self) -> None:
        self.stop_calls.append(time.monotonic())
        self._stopped.set()
        self.bus.publish(Motion("stopped", "stop requested", turn=self.turn))

    def _reply(self, *lines: str) -> list[Reply]:
        replies = [Reply(t, turn=self.turn) for t in lines]
        for r in replies:
            self.bus.publish(r)
        self.bus.publish(Status("idle", speaker=self.dialogue.speaker, turn=self.turn))
        return replies

    def _progress(self, task: str, message: str, steps: int = 5) -> None:
        for k in range(steps + 1):
            self.bus.publish(Progress(task, k / steps, message, turn=self.turn))
            time.sleep(STEP_S)

    def say(self, text: str, speaker: str | None = None, unsure: bool = False) -> list[Reply]:
        self.turn += 1
        self.said.append(text)
        self.robot._check()
        t = text.lower()
        if t.startswith("this is my "):
            return self._teach(text[len("this is my ") :].strip())
        if t.startswith(("bring me my ", "get my ")):
            return self._fetch(t.split(" my ", 1)[1].strip())
        if t == "help":
            from agent.phrases import HELP

            return self._reply(HELP)
        return self._reply("Sorry, I didn't understand. Say *help* to see what I can do.")

    def _teach(self, name: str) -> list[Reply]:
        self.bus.publish(Status("busy", speaker="Alex", turn=self.turn))
        self.bus.publish(Motion("moving", f"looking at your {name}", turn=self.turn))
        self._progress("capture", "looking at it from every side")
        obj = _Object(len(self.memory.objects) + 1, 1, name)
        self.memory.objects.append(obj)
        self.bus.publish(Motion("idle", turn=self.turn))
        self.bus.publish(MemoryChanged("taught", obj.id, "Alex", name, turn=self.turn))
        self._progress("propagation", "17 found", steps=1)
        self._progress("finetune", "fine-tuning")
        self.bus.publish(MemoryChanged("model", turn=self.turn))
        return self._reply(f"Got it — I found your {name} in 17 of my 120 pictures.")

    def _fetch(self, name: str) -> list[Reply]:
        known = [o for o in self.memory.objects if o.name == name]
        if not known:
            return self._reply(f"I don't know your {name} yet — could you show it to me?")
        self.bus.publish(
            ImageShown(png(table_rgb()), ((SHOW_BOX, f"your {name}"),), f"fetching your {name}")
        )
        self.bus.publish(Status("busy", speaker="Alex", turn=self.turn))
        self.bus.publish(Motion("moving", f"fetching {name}", turn=self.turn))
        self.bus.publish(Progress("fetch", 0.3, "picking it up", turn=self.turn))
        self.fetch_started.set()
        if self.block_fetch and self._stopped.wait(self.block_s):
            self._stopped.clear()
            return self._reply("Stopped.")
        self.bus.publish(GraspResult(True, name, attempts=1, turn=self.turn))
        self.bus.publish(Progress("fetch", 0.7, "bringing it over", turn=self.turn))
        time.sleep(STEP_S)
        self.bus.publish(Motion("idle", turn=self.turn))
        return self._reply(f"Here's your {name} — I put it on the tray for you.")


@pytest.fixture
def fake() -> FakeService:
    return FakeService()


@pytest.fixture
def make_fake() -> type[FakeService]:
    """The fake's class, for tests that configure it (`make_fake(block_fetch=True)`)."""
    return FakeService


async def until(pilot, condition, timeout: float = 5.0) -> None:
    """Let the app run until `condition()` holds (AssertionError after `timeout` s)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("timed out waiting")
        await pilot.pause(0.02)
