"""A client of `pga serve`: say, watch the events, read the memory (`pga remote …`).

with RemoteClient("tcp/192.168.1.20:7448", Login("Sam", password="…")) as agent:
    for reply in agent.say("get my wallet").replies:
        print(reply.text)
"""

from __future__ import annotations

import json
import logging
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from agent.events import Event, Reply, event_from_dict
from agent.remote.errors import AgentNotAnswering, RequestRefused
from agent.remote.names import RemoteKeys, check_user
from agent.remote.security import Login, client_config, to_zenoh

log = logging.getLogger(__name__)

SAY_TIMEOUT = 600.0  # [s] a fetch with retries, plus the requests queued before it
QUERY_TIMEOUT = 10.0  # [s] memory, liveliness
ALIVE_WAIT = 3.0  # [s] how long to look for the agent's liveliness token after connecting


@dataclass(frozen=True)
class Answer:
    """The agent's answer to one utterance."""

    speaker: str | None
    replies: list[Reply]
    turn: int
    heard: str | None = None  # what speech recognition heard (audio requests)
    raw: dict | None = None


class RemoteClient:
    """One session to a remote agent; a context manager."""

    def __init__(self, connect: str, login: Login, robot: str = "sim") -> None:
        import zenoh

        self.connect = connect
        self.login = login
        self.user = check_user(login.user)
        self.keys = RemoteKeys(robot)
        self._zenoh = zenoh
        self._alive = threading.Event()
        self._watchers: list[Any] = []  # declared subscribers, undeclared on close
        try:
            self.session = zenoh.open(to_zenoh(client_config(connect, login)))
        except zenoh.ZError:
            raise self._not_answering() from None
        self._finalizer = weakref.finalize(self, _shutdown, self.session, self._watchers)
        self._watchers.append(
            self.session.liveliness().declare_subscriber(
                self.keys.alive, self._direct(self._on_alive), history=True
            )
        )
        deadline = time.monotonic() + ALIVE_WAIT
        while not self._alive.is_set() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not self._alive.is_set():
            self.close()
            raise self._not_answering(
                f"connected, but no agent for robot {self.keys.robot!r} is there"
            )

    def __enter__(self) -> RemoteClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._finalizer()

    def _direct(self, callback: Callable[[Any], None]) -> Any:
        """Run `callback` on the Zenoh thread that received the sample. (Zenoh's default runs
        it on a Python thread of its own, which keeps the interpreter from exiting while the
        subscriber is declared — a client someone forgot to close would hang at exit.)"""
        return self._zenoh.handlers.Callback(callback, indirect=False)

    def _on_alive(self, sample: Any) -> None:
        if sample.kind == self._zenoh.SampleKind.PUT:
            self._alive.set()
        else:
            self._alive.clear()

    @property
    def alive(self) -> bool:
        """Whether the agent's liveliness token is present."""
        return self._alive.is_set()

    def _not_answering(self, detail: str = "") -> AgentNotAnswering:
        extra = f" ({detail})" if detail else ""
        return AgentNotAnswering(
            f"no pga agent is answering on {self.connect}{extra}: is `pga serve` running "
            "there? If it is, check the user name and password or certificate, and the "
            "robot name (--robot)"
        )

    # -- queries -----------------------------------------------------------------------------
    def _get(self, key: str, payload: bytes | None, timeout: float, what: str) -> Any:
        was_alive = self.alive
        replies = self.session.get(key, payload=payload, timeout=timeout)
        for reply in replies:
            if reply.ok is not None:
                try:
                    return json.loads(reply.ok.payload.to_bytes())
                except (ValueError, RecursionError):  # not JSON, or nested too deeply
                    raise RequestRefused(f"a malformed answer came on {key}") from None
            raw = reply.err.payload.to_bytes() if reply.err is not None else b""
            raise RequestRefused(f"the agent refused: {_error_text(raw)}")
        if was_alive and not self.alive:
            raise AgentNotAnswering(f"the agent on {self.connect} went away during the request")
        if not self.alive:
            raise self._not_answering()
        raise RequestRefused(
            f"no answer on {key}: user {self.user!r} may not {what} here "
            "(viewers can only watch and read the memory), or the request timed out"
        )

    def say_raw(self, payload: bytes, timeout: float = SAY_TIMEOUT) -> dict:
        """Send a request body as is; the answer's JSON (RequestRefused on an error reply)."""
        data = self._get(self.keys.say_as(self.user), payload, timeout, "speak")
        if not isinstance(data, dict):
            raise RequestRefused(f"a malformed answer came: {str(data)[:80]}")
        return data

    def say(
        self, text: str, timeout: float = SAY_TIMEOUT, request_id: Any = None, unsure: bool = False
    ) -> Answer:
        """`unsure`: the text was heard by a recogniser here, only just clearly (an action in
        it is confirmed first)."""
        body: dict[str, Any] = {"text": text}
        if request_id is not None:
            body["id"] = request_id
        if unsure:
            body["unsure"] = True
        return _answer(self.say_raw(json.dumps(body).encode(), timeout))

    def say_audio(self, wav: bytes, timeout: float = SAY_TIMEOUT) -> Answer:
        import base64

        body = json.dumps({"wav_b64": base64.b64encode(wav).decode()}).encode()
        return _answer(self.say_raw(body, timeout))

    def memory(self, owner: str | None = None, timeout: float = QUERY_TIMEOUT) -> dict:
        key = self.keys.memory + (f"?owner={check_user(owner)}" if owner else "")
        data = self._get(key, None, timeout, "read the memory")
        if not isinstance(data, dict):
            raise RequestRefused(f"a malformed answer came on {key}")
        return data

    # -- events ------------------------------------------------------------------------------
    def watch(self, callback: Callable[[Event], None]) -> Callable[[], None]:
        """Call `callback(event)` for every agent event; returns a function that stops
        watching. The callback runs on a Zenoh network thread: keep it short (hand the event
        to a queue or a UI thread)."""

        def on_sample(sample: Any) -> None:
            try:
                event = event_from_dict(json.loads(sample.payload.to_bytes()))
            except (ValueError, RecursionError) as exc:
                log.warning("ignoring a malformed event: %s", exc)
                return
            callback(event)

        sub = self.session.declare_subscriber(self.keys.events, self._direct(on_sample))
        self._watchers.append(sub)

        def stop() -> None:
            if sub in self._watchers:
                self._watchers.remove(sub)
                sub.undeclare()

        return stop


def _error_text(raw: bytes) -> str:
    try:
        err = json.loads(raw)
    except (ValueError, RecursionError):
        return raw.decode("utf-8", "replace")
    return str(err.get("error", err)) if isinstance(err, dict) else str(err)


def _shutdown(session: Any, declared: list[Any]) -> None:
    while declared:
        try:
            declared.pop().undeclare()
        except Exception as exc:  # noqa: BLE001 - the session may be closed already
            log.debug("undeclare failed: %s", exc)
    if not session.is_closed():
        session.close()


def _answer(data: dict) -> Answer:
    replies = []
    given, turn = data.get("replies", []), data.get("turn", 0)
    speaker, heard = data.get("speaker"), data.get("heard")
    if (
        not isinstance(given, list)
        or isinstance(turn, bool)
        or not isinstance(turn, int)
        or not all(v is None or isinstance(v, str) for v in (speaker, heard))
    ):
        raise RequestRefused(f"a malformed answer came: {str(data)[:80]}")
    for r in given:
        try:
            event = event_from_dict(r)
        except ValueError:
            event = Reply(str(r.get("text", r)) if isinstance(r, dict) else str(r))
        if isinstance(event, Reply):
            replies.append(event)
    return Answer(speaker, replies, turn, heard, data)
