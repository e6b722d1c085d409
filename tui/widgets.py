"""The chat's widgets: messages, the input line with history, the camera pane, the memory
panel, the progress bars and the status line.

`textual_image` is imported here, at import time, because it asks the terminal what it can
draw (Kitty, Sixel, half-cell) and that is impossible once the app runs.
"""

from __future__ import annotations

import sys
from typing import ClassVar

from PIL import Image as PILImage
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Input, Label, Markdown, ProgressBar, Static
from textual_image.widget import HalfcellImage
from textual_image.widget import Image as AutoImage

from tui.memory_view import ObjectSummary

# In a terminal the best protocol it offers; without one (tests, SVG screenshots) half-cell
# blocks, which show the picture where textual-image's unicode fallback would not.
ImageWidget = AutoImage if sys.__stdout__ is not None and sys.__stdout__.isatty() else HalfcellImage

PROGRESS_TASKS = (  # Progress.task -> label
    ("capture", "looking at it"),
    ("propagation", "finding it"),
    ("finetune", "fine-tuning"),
    ("reminiscence", "Reminiscence"),
    ("fetch", "fetching"),
)


class ChatMessage(Markdown):
    """One message: `user`, `agent`, `note` (from the chat itself) or `error`."""

    DEFAULT_CSS = """
    ChatMessage { margin: 0 1 1 1; padding: 0 1; }
    ChatMessage.user { background: $primary 15%; border-left: thick $primary; margin-left: 8; }
    ChatMessage.agent { background: $surface; border-left: thick $success; margin-right: 4; }
    ChatMessage.note { color: $text-muted; border-left: thick $secondary; }
    ChatMessage.error { background: $error 15%; border-left: thick $error; }
    """


class PromptInput(Input):
    """The input line; up / down walk through what was typed before."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("up", "history(-1)", "Previous", show=False),
        Binding("down", "history(1)", "Next", show=False),
    ]

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.history: list[str] = []
        self._index = 0
        self._draft = ""

    def remember(self, text: str) -> None:
        if text and (not self.history or self.history[-1] != text):
            self.history.append(text)
        self._index = len(self.history)
        self._draft = ""

    def action_history(self, step: int) -> None:
        if not self.history:
            return
        if self._index == len(self.history):
            self._draft = self.value
        self._index = max(0, min(len(self.history), self._index + step))
        self.value = self._draft if self._index == len(self.history) else self.history[self._index]
        self.cursor_position = len(self.value)


class CameraPane(Vertical):
    """The robot's camera image with the grounded boxes drawn on it, and a caption."""

    DEFAULT_CSS = """
    CameraPane { height: auto; border: round $secondary; border-title-color: $text; }
    CameraPane > #camera-image { width: auto; height: 21; margin: 0 1; }
    CameraPane > #camera-caption { color: $text-muted; width: 100%; content-align: center middle; }
    """

    def compose(self) -> ComposeResult:
        yield ImageWidget(None, id="camera-image")
        yield Label("no picture yet", id="camera-caption")

    def on_mount(self) -> None:
        self.border_title = "camera"

    def show(self, image: PILImage.Image, caption: str) -> None:
        self.query_one("#camera-image", ImageWidget).image = image
        self.query_one("#camera-caption", Label).update(caption or " ")


class MemoryRow(Horizontal):
    DEFAULT_CSS = """
    MemoryRow { height: auto; min-height: 2; margin-bottom: 1; }
    MemoryRow > .thumb { width: 6; height: 3; margin-right: 1; }
    MemoryRow > .facts { width: 1fr; }
    """

    def __init__(self, summary: ObjectSummary) -> None:
        super().__init__(classes="memory-row")
        self.summary = summary

    def compose(self) -> ComposeResult:
        s = self.summary
        if s.thumb is not None:
            yield ImageWidget(s.thumb, classes="thumb")
        yield Static(
            f"[b]{s.owner}'s {s.name}[/b]\n{s.views} views · found in {s.propagated} places",
            classes="facts",
        )


class MemoryPanel(VerticalScroll):
    """The personal objects the robot knows."""

    DEFAULT_CSS = """
    MemoryPanel { height: 1fr; border: round $secondary; padding: 0 1; }
    MemoryPanel > .empty { color: $text-muted; }
    """

    def on_mount(self) -> None:
        self.border_title = "memory"

    def compose(self) -> ComposeResult:
        yield Static("nothing yet — show me something of yours", classes="empty")

    async def show(self, summaries: list[ObjectSummary]) -> None:
        await self.remove_children()
        if not summaries:
            await self.mount(Static("nothing yet — show me something of yours", classes="empty"))
            return
        await self.mount_all([MemoryRow(s) for s in summaries])

    @property
    def names(self) -> list[str]:
        """'Alex's sleeping pills', … as listed."""
        return [f"{r.summary.owner}'s {r.summary.name}" for r in self.query(MemoryRow)]


class ProgressPanel(Vertical):
    """One bar per kind of slow work, and one for the robot starting up."""

    DEFAULT_CSS = """
    ProgressPanel { height: auto; border: round $secondary; padding: 0 1; }
    ProgressPanel Horizontal { height: 1; }
    ProgressPanel .bar-label { width: 14; }
    ProgressPanel ProgressBar { width: auto; }
    ProgressPanel Bar { width: 20; }
    ProgressPanel .bar-message { width: 1fr; color: $text-muted; margin-left: 1; }
    ProgressPanel #row-starting.-done { display: none; }
    """

    def compose(self) -> ComposeResult:
        with Horizontal(id="row-starting"):
            yield Label("starting", classes="bar-label")
            yield ProgressBar(total=None, show_eta=False, id="bar-starting")
            yield Label("starting the robot…", classes="bar-message", id="msg-starting")
        for task, label in PROGRESS_TASKS:
            with Horizontal(id=f"row-{task}"):
                yield Label(label, classes="bar-label")
                yield ProgressBar(total=1.0, show_eta=False, id=f"bar-{task}")
                yield Label("", classes="bar-message", id=f"msg-{task}")

    def on_mount(self) -> None:
        self.border_title = "progress"

    def update_task(self, task: str, fraction: float, message: str = "") -> None:
        if task not in dict(PROGRESS_TASKS):
            return
        self.query_one(f"#bar-{task}", ProgressBar).update(progress=max(0.0, min(1.0, fraction)))
        if message:
            self.query_one(f"#msg-{task}", Label).update(message)

    def fraction(self, task: str) -> float:
        bar = self.query_one(f"#bar-{task}", ProgressBar)
        return float(bar.progress) / float(bar.total or 1.0)

    def started(self, message: str = "") -> None:
        """The robot is up (or failed to start): the start-up row goes."""
        self.query_one("#row-starting").add_class("-done")
        if message:
            self.query_one("#msg-starting", Label).update(message)


class StatusLine(Static):
    DEFAULT_CSS = """
    StatusLine { height: 1; background: $panel; padding: 0 1; }
    """
