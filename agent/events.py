"""Typed events: what the agent says and does, on one stream for the UI, voice and remote.

Events are frozen dataclasses (pipecat's frames are the model). Every event serialises to
JSON (`to_dict` / `event_from_dict`) for `pga/<robot>/agent/events`; images travel as PNG
bytes, base64-encoded in JSON.
"""

from __future__ import annotations

import base64
import binascii
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from typing import Any, ClassVar

log = logging.getLogger(__name__)

Box = tuple[int, int, int, int]


@dataclass(frozen=True)
class Event:
    kind: ClassVar[str] = "event"
    stamp: float = field(default_factory=time.time, kw_only=True)  # [s] wall clock
    turn: int = field(default=0, kw_only=True)  # the utterance this belongs to (0: none)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, bytes):
                d[k] = {"b64": base64.b64encode(v).decode()}
        d["kind"] = self.kind
        return d


@dataclass(frozen=True)
class Reply(Event):
    """Something the agent says to the person."""

    kind: ClassVar[str] = "reply"
    text: str
    speech: str = ""  # a short version to speak aloud ("" = the text)
    asks: bool = False  # a question: the agent waits for an answer


@dataclass(frozen=True)
class Progress(Event):
    """Slow work moving: capture, propagation, fine-tuning, the Reminiscence, a fetch."""

    kind: ClassVar[str] = "progress"
    task: str
    fraction: float  # 0..1
    message: str = ""


@dataclass(frozen=True)
class ImageShown(Event):
    """A camera image with boxes drawn on it (what the agent is talking about)."""

    kind: ClassVar[str] = "image"
    png: bytes
    boxes: tuple[tuple[Box, str], ...] = ()  # (box, label)
    caption: str = ""


@dataclass(frozen=True)
class Motion(Event):
    """The arm started or stopped moving."""

    kind: ClassVar[str] = "motion"
    state: str  # "moving" | "stopped" | "idle" | "fault"
    what: str = ""


@dataclass(frozen=True)
class GraspResult(Event):
    kind: ClassVar[str] = "grasp"
    ok: bool
    object: str = ""
    reason: str = ""
    attempts: int = 0


@dataclass(frozen=True)
class MemoryChanged(Event):
    """The memory graph changed: an object taught, forgotten, renamed, corrected, …"""

    kind: ClassVar[str] = "memory"
    # "taught" | "forgot" | "renamed" | "corrected" | "propagated" | "model" | "rolled_back"
    change: str
    object_id: int = 0
    owner: str = ""
    name: str = ""


@dataclass(frozen=True)
class Status(Event):
    """The agent's state for a status line."""

    kind: ClassVar[str] = "status"
    state: str  # "idle" | "busy" | "confirming" | "clarifying"
    robot: str = "connected"  # "connected" | "unavailable"
    holding: bool = False
    model: str = "ready"  # "ready" | "training" | "generic"
    reminiscence: int = 0  # tables seen so far
    speaker: str = ""


EVENT_TYPES: dict[str, type[Event]] = {
    cls.kind: cls
    for cls in (Reply, Progress, ImageShown, Motion, GraspResult, MemoryChanged, Status)
}


def event_from_dict(d: dict[str, Any]) -> Event:
    """The inverse of `Event.to_dict`; raises ValueError on anything malformed."""
    kind = d.get("kind") if isinstance(d, dict) else None
    if not isinstance(kind, str) or kind not in EVENT_TYPES:
        raise ValueError(f"not an event: {str(d)[:80]}")
    cls = EVENT_TYPES[kind]
    kwargs = {}
    try:
        for f in fields(cls):
            if f.name not in d:
                continue
            v = d[f.name]
            if isinstance(v, dict) and "b64" in v:
                v = base64.b64decode(v["b64"], validate=True)
            if f.name == "boxes":
                v = tuple((_box(b), str(label)) for b, label in v)
            elif f.type in _PLAIN and not isinstance(v, _PLAIN[f.type]):
                raise TypeError(f"{f.name} must be {f.type}, not {type(v).__name__}")
            kwargs[f.name] = v
        return cls(**kwargs)
    except (TypeError, ValueError, OverflowError, binascii.Error) as exc:
        raise ValueError(f"malformed {kind} event: {exc}") from None


# the plain field types an event sent over the network is checked against (bool is an int,
# so an int field takes true; a float field takes whole numbers)
_PLAIN: dict[str, type | tuple[type, ...]] = {
    "str": str, "int": int, "float": (int, float), "bool": bool, "bytes": bytes,
}  # fmt: skip
_MAX_COORD = 1 << 20  # [px] a box coordinate past this is not one of a camera frame


def _box(b: Any) -> Box:
    x1, y1, x2, y2 = (int(x) for x in b)
    if not all(abs(v) <= _MAX_COORD for v in (x1, y1, x2, y2)):
        raise ValueError(f"a box of {[x1, y1, x2, y2]} px")
    return (x1, y1, x2, y2)


Listener = Callable[[Event], None]


class EventBus:
    """Thread-safe publish / subscribe. A listener that raises is logged, not propagated."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._listeners: list[Listener] = []

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        with self._lock:
            self._listeners.append(listener)

        def unsubscribe() -> None:
            with self._lock:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return unsubscribe

    def publish(self, event: Event) -> None:
        with self._lock:
            listeners = list(self._listeners)
        for listener in listeners:
            try:
                listener(event)
            except Exception:  # one broken view must not stop the agent
                log.exception("event listener failed on %s", event.kind)
