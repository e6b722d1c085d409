"""Messages the chat's worker threads and the agent's event stream post to the app."""

from __future__ import annotations

from PIL import Image
from textual.message import Message

from agent.events import Event, Reply
from tui.memory_view import ObjectSummary


class AgentEvent(Message):
    """An event from the agent's bus (posted from whichever thread published it)."""

    def __init__(self, event: Event) -> None:
        super().__init__()
        self.event = event


class TurnDone(Message):
    def __init__(self, replies: list[Reply]) -> None:
        super().__init__()
        self.replies = replies


class TurnFailed(Message):
    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text


class ServiceReady(Message):
    pass


class ServiceFailed(Message):
    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text


class ModelsReady(Message):
    pass


class MemoryLoaded(Message):
    def __init__(self, seq: int, summaries: list[ObjectSummary]) -> None:
        super().__init__()
        self.seq = seq
        self.summaries = summaries


class RobotDone(Message):
    """A /show, /arrange or /camera finished: what to say and what the camera sees now."""

    def __init__(self, text: str, image: Image.Image | None, caption: str) -> None:
        super().__init__()
        self.text = text
        self.image = image
        self.caption = caption


class Notice(Message):
    """A line from the chat itself (class `note` or `error`), not from the agent."""

    def __init__(self, text: str, kind: str = "note") -> None:
        super().__init__()
        self.text = text
        self.kind = kind


class Heard(Message):
    """Push-to-talk heard this ("" when it was not sure; `unsure`: only just clearly enough,
    so an action in it is confirmed first; `speaker` and `enrolled`: who was talking and
    whether they have a voice profile, None when unknown)."""

    def __init__(
        self,
        text: str,
        unsure: bool = False,
        speaker: str | None = None,
        enrolled: bool | None = None,
    ) -> None:
        super().__init__()
        self.text = text
        self.unsure = unsure
        self.speaker = speaker
        self.enrolled = enrolled
