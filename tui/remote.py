"""The chat attached to a remote agent (`pga chat --agent tcp/HOST:PORT --user NAME`).

`RemoteChatService` is what `tui.app.ChatApp` needs of a service (`tui.service.ChatService`),
backed by a `pga serve` over Zenoh (`agent.remote.client.RemoteClient`, docs/remote.md):

* `say(text)` — the `agent/say/<user>` query; the speaker is the login, not the message;
* `bus` — a local `EventBus` fed by the `agent/events` subscriber (the typed events, camera
  images included), plus a `Status` with `robot="unavailable"` when the agent's liveliness
  token goes away (and `"connected"` when it comes back);
* `memory` — a read-only view answering `tui.memory_view.summarise` from `agent/memory`
  (no thumbnails: the remote API serves no memory images);
* `stop()` — "stop" on the say key while the agent is busy: the service runs it ahead of the
  queue and halts the arm;
* `robot` — a stand-in whose sim commands (`/show`, `/arrange`, `/camera`) raise
  `NotAvailableRemotely`: they drive the sim directly, which the remote API does not offer.

No textual here; zenoh is imported when the service starts.
"""

from __future__ import annotations

import logging
import threading
import time
from types import SimpleNamespace
from typing import Any

from agent.events import Event, EventBus, MemoryChanged, Motion, Reply, Status
from agent.remote.errors import RemoteError
from agent.remote.security import Login
from tui.service import REMOTE_ONLY

log = logging.getLogger(__name__)

STOP_TIMEOUT = 5.0  # [s] a stop is answered at once while the agent is busy
ALIVE_POLL_S = 0.2  # [s] how often the agent's liveliness is checked
MEMORY_TTL_S = 0.5  # [s] one `agent/memory` answer serves the panel's reads within this long


class NotAvailableRemotely(RemoteError):
    """An operation of the local chat that the remote API does not offer."""


class RemoteRobot:
    """The chat's `service.robot` when attached remotely: no direct sim access."""

    def __init__(self, describe: str) -> None:
        self.describe = describe

    def _refuse(self, what: str) -> NotAvailableRemotely:
        return NotAvailableRemotely(f"`{what}` is {REMOTE_ONLY}")

    def sim_place(self, name: str, spot: str | None = None) -> dict:
        raise self._refuse("/show")

    def sim_reset(self, kind: str = "heterogeneous", seed: int = 0) -> dict:
        raise self._refuse("/arrange")

    def camera(self) -> Any:
        raise self._refuse("/camera")

    def stop(self) -> None:  # the service's stop() is the remote one
        pass


class RemoteMemory:
    """The memory panel's reads (`list_users`, `list_objects`, `stats`, `images`) from one
    `agent/memory` answer, fetched again after `MEMORY_TTL_S` or a `MemoryChanged` event."""

    def __init__(self, client: Any) -> None:
        self._client = client
        self._lock = threading.Lock()
        self._view: dict | None = None
        self._at = 0.0

    def invalidate(self) -> None:
        with self._lock:
            self._view = None

    def view(self) -> dict:
        with self._lock:
            if self._view is not None and time.monotonic() - self._at < MEMORY_TTL_S:
                return self._view
        view = self._client.memory()
        with self._lock:
            self._view, self._at = view, time.monotonic()
        return view

    def list_users(self) -> list[SimpleNamespace]:
        return [SimpleNamespace(id=name, name=name) for name in self.view().get("users", [])]

    def list_objects(self) -> list[SimpleNamespace]:
        return [
            SimpleNamespace(
                id=o["id"],
                owner=o.get("owner", "?"),  # the name: list_users' ids are names too
                name=o.get("name", "?"),
                paraphrases=tuple(o.get("paraphrases", ())),
            )
            for o in self.view().get("objects", [])
        ]

    def stats(self) -> SimpleNamespace:
        view = self.view()
        per = tuple(
            SimpleNamespace(
                object_id=o["id"],
                taught_images=int(o.get("taught_images", 0)),
                view_images=int(o.get("view_images", 0)),
                nodes=dict(o.get("nodes", {})),
            )
            for o in view.get("objects", [])
        )
        return SimpleNamespace(
            per_object=per,
            images=dict(view.get("images", {})),
            labelled_nodes=dict(view.get("labelled_nodes", {})),
        )

    def images(self, kind: str | None = None, *, object_id: int | None = None) -> list:
        return []  # the remote API serves no memory images: no thumbnails

    def image_bytes(self, image_id: int) -> bytes:
        raise NotAvailableRemotely(f"memory images are {REMOTE_ONLY}")


class RemoteChatService:
    """`ChatService` over a remote agent. `start()` connects (AgentNotAnswering when nothing
    answers or the login is refused) and may be called again once connected; `close()`."""

    agent = None  # no local Agent: no warm-up, push-to-talk without the memory's names

    def __init__(self, connect: str, login: Login, robot: str = "sim") -> None:
        self.connect = connect
        self.login = login
        self.robot_name = robot
        self.remote = f"{connect} as {login.user}"  # tells the app it is attached remotely
        self.bus = EventBus()
        self.dialogue = SimpleNamespace(speaker=login.user)
        self.robot: RemoteRobot | None = None
        self.memory: RemoteMemory | None = None
        self.client: Any = None
        self._lock = threading.Lock()
        self._in_flight = 0  # our say() calls waiting for an answer
        self._status_busy = False  # the last Status said "busy" (any client's turn)
        self._moving = False  # the last Motion said "moving"
        self._closed = threading.Event()
        self._watcher: threading.Thread | None = None

    # -- lifecycle ---------------------------------------------------------------------------
    def start(self) -> None:
        if self.client is not None:
            return
        from agent.remote.client import RemoteClient

        client = RemoteClient(self.connect, self.login, robot=self.robot_name)
        self.client = client
        self.memory = RemoteMemory(client)
        self.robot = RemoteRobot(self.remote)
        client.watch(self._on_event)
        self._watcher = threading.Thread(
            target=self._watch_alive, name="pga-chat-remote-alive", daemon=True
        )
        self._watcher.start()

    def close(self) -> None:
        self._closed.set()
        if self.client is not None:
            self.client.close()
        if self._watcher is not None:
            self._watcher.join(timeout=2)

    def __enter__(self) -> RemoteChatService:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- turns -------------------------------------------------------------------------------
    def say(self, text: str, speaker: str | None = None, unsure: bool = False) -> list[Reply]:
        """One utterance; the speaker is the login (`speaker` is ignored: the service takes
        who speaks from the key, which the access control ties to the login). `unsure`:
        push-to-talk heard it only just clearly (sent along: the agent confirms an action)."""
        client = self._require()
        with self._lock:
            self._in_flight += 1
        try:
            answer = client.say(text, unsure=unsure)
        finally:
            with self._lock:
                self._in_flight -= 1
        if self.memory is not None:
            self.memory.invalidate()
        if answer.speaker:
            self.dialogue.speaker = answer.speaker
        return list(answer.replies)

    def stop(self) -> None:
        """Halt the arm: "stop" on the say key, which the service runs ahead of the queue
        while the agent is busy. Nothing is sent while it is idle (it would be a turn)."""
        client = self.client
        if client is None:
            return
        with self._lock:
            busy = self._in_flight > 0 or self._status_busy or self._moving
        if busy:
            client.say("stop", timeout=STOP_TIMEOUT)

    def _require(self) -> Any:
        if self.client is None:
            raise NotAvailableRemotely(f"not connected to the agent on {self.connect} yet")
        return self.client

    # -- events ------------------------------------------------------------------------------
    def _on_event(self, event: Event) -> None:
        """On a Zenoh thread: note what says the robot is busy, hand the event to the bus."""
        if isinstance(event, Status):
            self._status_busy = event.state == "busy"
        elif isinstance(event, Motion):
            self._moving = event.state == "moving"
        elif isinstance(event, MemoryChanged) and self.memory is not None:
            self.memory.invalidate()
        self.bus.publish(event)

    def _watch_alive(self) -> None:
        """The agent's liveliness token, as a status for the chat's status line."""
        alive = True
        while not self._closed.wait(ALIVE_POLL_S):
            now = bool(self.client is not None and self.client.alive)
            if now == alive:
                continue
            alive = now
            log.info("the agent on %s %s", self.connect, "is back" if now else "went away")
            self.bus.publish(
                Status(
                    "idle",
                    robot="connected" if now else "unavailable",
                    speaker=self.dialogue.speaker,
                )
            )
