"""`pga serve`: the agent over Zenoh, for phones, scripts and other computers.

One Zenoh session (peer mode, explicit endpoints, no scouting, the ACL of `agent.remote.acl`)
serves:

* `pga/<robot>/agent/say/<user>` — a queryable per owner: the utterance in, the agent's
  replies out on that same query. Utterances are queued in arrival order and run one at a
  time by one worker thread (the agent is not re-entrant); each answer goes to the query that
  asked. Malformed requests get an error reply at once, without waiting in the queue. A
  "stop" while the robot is busy bypasses the queue and halts the arm.
* `pga/<robot>/agent/events` — every agent event as JSON (`Event.to_dict`), published from
  a thread of its own so a slow watcher never slows the agent; camera images at most
  `image_rate` per second, the rest dropped.
* `pga/<robot>/agent/memory` — a read-only JSON view of the memory.
* `pga/<robot>/alive/agent` — a liveliness token while the service runs.

The agent is anything with `say(text, speaker) -> replies`, `stop()`, `bus` and `memory`
(`agent.service.AgentService`, or `agent.remote.echo.EchoAgent` in tests).
"""

from __future__ import annotations

import json
import logging
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from agent.remote import payloads
from agent.remote.errors import BadRequest, SetupError
from agent.remote.names import DEFAULT_LISTEN, OWNER, RemoteKeys
from agent.remote.security import Security, server_config, to_zenoh

log = logging.getLogger(__name__)

IMAGE_RATE = 2.0  # [images/s] to watchers: a phone on Wi-Fi keeps up, the rest are dropped
MAX_PENDING = 64  # utterances waiting in all; beyond that a request is refused, not lost
EVENT_BACKLOG = 4096  # events waiting to be published; beyond that they are dropped (counted)
STOP_WORDS = frozenset({"stop", "stop now", "stop it", "halt", "freeze", "emergency stop"})
NOT_HEARD = "I didn't catch that clearly — please say it again."


class AgentLike(Protocol):
    bus: Any  # .subscribe(callback) -> unsubscribe
    memory: Any  # .list_users(), .list_objects(), .stats(); None until open

    def say(self, text: str, speaker: str | None = None, unsure: bool = False) -> list[Any]: ...

    def stop(self) -> None: ...


Transcriber = Callable[[bytes], Any]  # WAV bytes -> object with .text, .ok


@dataclass(frozen=True)
class ServeConfig:
    robot: str = "sim"
    listen: tuple[str, ...] = (DEFAULT_LISTEN,)
    security: Security = field(default_factory=Security)
    image_rate: float = IMAGE_RATE  # [1/s]
    max_request_bytes: int = payloads.MAX_REQUEST_BYTES
    max_pending: int = MAX_PENDING

    def __post_init__(self) -> None:
        if not self.listen:
            raise ValueError("the service needs at least one listen endpoint")
        if self.image_rate <= 0 or self.max_pending < 1 or self.max_request_bytes < 1:
            raise ValueError("image_rate, max_pending and max_request_bytes must be positive")


@dataclass
class _Utterance:
    query: Any  # zenoh.Query, answered by the worker
    user: str | None
    request: payloads.SayRequest
    received: float = field(default_factory=time.monotonic)


def transcribe_with_voice(wav: bytes, memory: Any = None, speaker: str | None = None) -> Any:
    """Speech to text with `agent.voice.transcribe_wav`, where it is installed (its grammar
    built from `memory`'s names when given, with `speaker`'s voice profile if they have one)."""
    try:
        from agent.voice import transcribe
        from agent.voice.audio import SAMPLE_RATE, from_wav_bytes
    except ImportError:
        raise BadRequest(
            'this agent has no speech recognition installed (agent.voice); send {"text": …}'
        ) from None
    from agent.voice.audio import AudioError

    try:  # decoded from the bytes: no temporary file, whose name an error would show
        audio = from_wav_bytes(wav)
    except AudioError as exc:
        raise BadRequest(f"the audio cannot be used: {exc}") from None
    return transcribe(audio, SAMPLE_RATE, memory=memory, speaker=speaker)


class RemoteServer:
    """Context manager: `with RemoteServer(agent, ServeConfig(...)) as server: ...`."""

    def __init__(
        self, agent: AgentLike, cfg: ServeConfig, transcribe: Transcriber | None = None
    ) -> None:
        self.agent = agent
        self.cfg = cfg
        self.keys = RemoteKeys(cfg.robot)
        # None: `transcribe_with_voice`, which hears each user with their voice profile
        self.transcribe = transcribe
        self.session: Any = None
        self.counters = {
            "answered": 0,
            "refused": 0,
            "events": 0,
            "dropped_events": 0,
            "dropped_images": 0,
        }
        self._queue: queue.Queue[_Utterance | None] = queue.Queue()
        self._events: queue.Queue[Any] = queue.Queue(maxsize=EVENT_BACKLOG)
        self._busy = threading.Event()
        self._closing = threading.Event()
        self._last_image = -1e9
        self._declared: list[Any] = []
        self._threads: list[threading.Thread] = []
        self._unsubscribe: Callable[[], None] | None = None
        self._lock = threading.Lock()
        # per user: audio heard unsurely, asked about, waiting for their next request
        self._awaiting_yes: dict[str | None, Any] = {}

    # -- lifecycle ---------------------------------------------------------------------------
    def __enter__(self) -> RemoteServer:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        import zenoh

        cfg = server_config(self.cfg.listen, self.cfg.robot, self.cfg.security)
        try:
            self.session = zenoh.open(to_zenoh(cfg))
        except zenoh.ZError as exc:
            raise SetupError(
                f"could not listen on {', '.join(self.cfg.listen)}: {exc} "
                "(is another `pga serve` running there?)"
            ) from None
        s, k = self.session, self.keys
        self._zenoh = zenoh
        for key in self._say_keys():
            self._declared.append(s.declare_queryable(key, self._guard(self._on_say)))
        self._declared.append(s.declare_queryable(k.memory, self._guard(self._on_memory)))
        self._pub = s.declare_publisher(
            k.events,
            encoding="application/json",
            congestion_control=zenoh.CongestionControl.BLOCK,
        )
        self._pub_images = s.declare_publisher(
            k.events,
            encoding="application/json",
            congestion_control=zenoh.CongestionControl.DROP,
            priority=zenoh.Priority.DATA_LOW,
        )
        for target, name in ((self._work, "pga-remote-say"), (self._publish, "pga-remote-events")):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)
        self._unsubscribe = self.agent.bus.subscribe(self._on_event)
        self._token = s.liveliness().declare_token(k.alive)
        log.info(
            "agent served on %s (%s)", ", ".join(self.cfg.listen), self.cfg.security.describe()
        )

    def close(self) -> None:
        if self.session is None:
            return
        self._closing.set()
        if self._unsubscribe is not None:
            self._unsubscribe()
        self._queue.put(None)
        self._events.put(None)
        for t in self._threads:
            t.join(timeout=5)
        while True:  # answer whatever was still waiting
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            if item is not None:
                self._reply_error(item.query, "the agent is shutting down", item.request.id)
        try:
            self._token.undeclare()
            for d in self._declared:
                d.undeclare()
        except Exception as exc:  # noqa: BLE001 - the session may already be closing
            log.debug("undeclare failed: %s", exc)
        self.session.close()
        self.session = None

    @property
    def endpoints(self) -> tuple[str, ...]:
        return self.cfg.listen

    def _say_keys(self) -> list[str]:
        sec, k = self.cfg.security, self.keys
        if sec.mode == "none":
            return [k.say, f"{k.say}/*"]
        return [k.say_as(name) for name, role in sorted(sec.users.items()) if role == OWNER]

    def _guard(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        def handler(query: Any) -> None:
            try:
                fn(query)
            except Exception as exc:
                log.exception("request on %s failed", query.key_expr)
                self._reply_error(query, f"internal error: {exc}")

        return handler

    # -- say ---------------------------------------------------------------------------------
    def _on_say(self, query: Any) -> None:
        payload = query.payload.to_bytes() if query.payload is not None else None
        try:
            user = self.keys.user_of(query.key_expr)
        except ValueError as exc:
            self._refuse(query, f"{exc}: ask on {self.keys.say}/<your user name>")
            return
        try:
            request = payloads.parse_say(payload, self.cfg.max_request_bytes)
        except BadRequest as exc:
            self._refuse(query, str(exc))
            return
        text = (request.text or "").lower().strip(" .!")
        if text in STOP_WORDS and self._busy.is_set():
            self.agent.stop()  # now, not after the request it interrupts
            from agent.events import Reply

            self._reply(query, payloads.answer(user, [Reply("Stopping.")], request.id))
            query.drop()
            return
        if self._queue.qsize() >= self.cfg.max_pending or self._closing.is_set():
            why = "shutting down" if self._closing.is_set() else "busy"
            self._refuse(
                query,
                f"the agent is {why}: {self._queue.qsize()} requests waiting; "
                "try again in a moment",
            )
            return
        self._queue.put(_Utterance(query, user, request))

    def _work(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            self._busy.set()
            try:
                self._answer(item)
            finally:
                self._busy.clear()
                item.query.drop()

    def _transcribe(self, wav: bytes, user: str | None) -> Any:
        """The WAV's words; the built-in transcriber hears them with the user's voice profile."""
        if self.transcribe is not None:
            return self.transcribe(wav)
        return transcribe_with_voice(wav, getattr(self.agent, "memory", None), user)

    def _answer(self, item: _Utterance) -> None:
        req, user = item.request, item.user
        extra: dict[str, Any] = {}
        try:
            text = req.text
            if req.wav is not None:
                heard = self._transcribe(req.wav, user)
                extra["heard"] = getattr(heard, "text", "")
                if not getattr(heard, "ok", bool(extra["heard"])):
                    from agent.events import Reply

                    self._reply(
                        item.query, payloads.answer(user, [Reply(NOT_HEARD)], req.id, **extra)
                    )
                    return
                text = extra["heard"]
            assert text is not None
            # heard, not clearly: an action is asked about first ("Did you say …?")
            unsure = req.unsure or (req.wav is not None and getattr(heard, "unsure", False) is True)
            replies = list(self.agent.say(text, speaker=user, unsure=unsure))
            replies += self._keep_speaker(user)
        except BadRequest as exc:
            self._reply_error(item.query, str(exc), req.id)
            return
        except Exception as exc:
            log.exception("the agent failed on a request")
            self._reply_error(
                item.query,
                f"the agent failed on this request ({exc}); it is still running — try again",
                req.id,
            )
            return
        extra["waited_s"] = round(time.monotonic() - item.received, 3)
        self._reply(item.query, payloads.answer(user, replies, req.id, **extra))
        if self.transcribe is None:
            self._learn(user, heard if req.wav is not None else None)

    def _learn(self, user: str | None, heard: Any) -> None:
        """After the answer: the user's voice profile learns from what was heard clearly, or
        from audio heard unsurely that this request confirmed with "yes" to "Did you say …?"
        (`agent.voice.learn_from_use`); the user is who logged in, so no one else's."""
        awaiting = self._awaiting_yes.pop(user, None)
        take = getattr(getattr(self.agent, "dialogue", None), "take_heard_confirmed", None)
        confirmed = take() if callable(take) else None
        if heard is None and awaiting is None:
            return
        try:
            from agent.voice import learn_from_use
            from agent.voice.usage import same_words
        except ImportError:
            return
        memory = getattr(self.agent, "memory", None)
        notes = []
        if awaiting is not None and same_words(confirmed, str(awaiting.text)):
            notes.append(learn_from_use(memory, user, awaiting, True))
        if heard is not None and getattr(heard, "ok", False):
            if getattr(heard, "unsure", False) is True:
                self._awaiting_yes[user] = heard  # learned from if the next request says yes
            else:
                notes.append(learn_from_use(memory, user, heard))
        for note in notes:
            if note:
                log.info("%s", note)

    def _keep_speaker(self, user: str | None) -> list[Any]:
        """An authenticated user cannot become someone else by saying "this is Alex"."""
        dm = getattr(self.agent, "dialogue", None)
        if user is None or dm is None or getattr(dm, "speaker", user) == user:
            return []
        dm.speaker = user
        from agent.events import Reply

        note = Reply(f"You are logged in as {user}, so over this link *my* still means {user}'s.")
        self.agent.bus.publish(note)
        return [note]

    # -- replies -----------------------------------------------------------------------------
    def _reply(self, query: Any, body: bytes) -> None:
        try:
            query.reply(query.key_expr, body, encoding="application/json")
            with self._lock:
                self.counters["answered"] += 1
        except Exception as exc:  # noqa: BLE001 - the client may have gone away
            log.debug("could not reply: %s", exc)

    def _reply_error(self, query: Any, message: str, rid: Any = None) -> None:
        try:
            query.reply_err(payloads.error(message, rid), encoding="application/json")
        except Exception as exc:  # noqa: BLE001 - the client may have gone away
            log.debug("could not reply: %s", exc)

    def _refuse(self, query: Any, message: str) -> None:
        with self._lock:
            self.counters["refused"] += 1
        log.info("refused a request on %s: %s", query.key_expr, message)
        self._reply_error(query, message)
        query.drop()

    # -- memory ------------------------------------------------------------------------------
    def _on_memory(self, query: Any) -> None:
        owner = query.parameters.get("owner")
        view = payloads.memory_view(self.agent.memory, owner)
        if view.get("ok"):
            self._reply(query, json.dumps(view).encode())
        else:
            self._reply_error(query, str(view["error"]))

    # -- events ------------------------------------------------------------------------------
    def _on_event(self, event: Any) -> None:
        if getattr(event, "kind", "") == "image":
            now = time.monotonic()
            if now - self._last_image < 1.0 / self.cfg.image_rate:
                with self._lock:
                    self.counters["dropped_images"] += 1
                return
            self._last_image = now
        try:
            self._events.put_nowait(event)
        except queue.Full:
            with self._lock:
                self.counters["dropped_events"] += 1

    def _publish(self) -> None:
        seq = 0
        while True:
            event = self._events.get()
            if event is None:
                return
            try:
                body = json.dumps(payloads.event_dict(event))
            except (TypeError, ValueError) as exc:
                log.warning("event %r is not JSON-able: %s", event, exc)
                continue
            seq += 1
            pub = self._pub_images if getattr(event, "kind", "") == "image" else self._pub
            try:
                pub.put(body, attachment=json.dumps({"seq": seq}))
                with self._lock:
                    self.counters["events"] += 1
            except Exception as exc:  # noqa: BLE001 - a closed session at shutdown
                log.debug("could not publish an event: %s", exc)
