"""`ChatApp`: the terminal chat with the robot, a view of the agent's events.

The service's slow calls (`start`, `say`, the robot's `sim_*` and `camera`) run in thread
workers, so the UI never freezes; the agent's events arrive on its own threads and are posted
to the app as messages. "stop" typed while the robot works, Esc and Ctrl+C reach
`service.stop()` at once.
"""

from __future__ import annotations

import logging
import os
import threading
import time
from dataclasses import replace
from typing import Any, ClassVar

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.reactive import reactive
from textual.widgets import Footer, Header, Input

from agent.events import Event, GraspResult, ImageShown, MemoryChanged, Motion, Progress, Reply
from tui.commands import Arrange, Command, CommandError, Show, Simple, is_stop, parse_command
from tui.household import Choice
from tui.images import shown_image
from tui.messages import (
    AgentEvent,
    Heard,
    MemoryLoaded,
    ModelsReady,
    Notice,
    RobotDone,
    ServiceFailed,
    ServiceReady,
    TurnDone,
    TurnFailed,
)
from tui.screens import HelpScreen, PickerScreen
from tui.screenshot import save_both
from tui.service import REMOTE_ONLY, ChatService
from tui.status import StatusView
from tui.voice import stop_speaking
from tui.widgets import (
    CameraPane,
    ChatMessage,
    MemoryPanel,
    ProgressPanel,
    PromptInput,
    StatusLine,
)
from tui.workers import ChatWorkers

log = logging.getLogger(__name__)

QUIT_WINDOW_S = 3.0  # [s] a second Ctrl+C within this long quits
ROBOT_POLL_S = 0.5  # [s] how often the status line reads the robot's published state
IDLE_PROMPT = "say something — “this is my sleeping pills”, “bring me my wallet”, /help"
BUSY_PROMPT = "the robot is working — type stop or press Esc to halt it"
SCREENSHOT_ENV = "PGA_SCREENSHOTS"  # folder F12 writes chat-NN.svg/png to (default: here)

ENROL_HINT_AFTER = 2  # misses in a row before push-to-talk suggests a voice profile


class ChatApp(ChatWorkers):
    """The chat. `service` is an `AgentService` (started here unless `start=False`) or a fake
    with the same attributes; the caller closes it after `run()`."""

    TITLE = "pga"
    SUB_TITLE = "a robot that learns your own things"
    CSS = """
    #main { height: 1fr; }
    #left { width: 1fr; }
    #chat { height: 1fr; }
    #prompt { margin: 0 1; }
    #right { width: 62; }
    """
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("f1", "help", "Help"),
        Binding("question_mark", "help", "Help", show=False),
        Binding("ctrl+o", "pick", "Show object"),
        Binding("ctrl+t", "talk", "Talk"),
        Binding("escape", "stop", "Stop"),
        Binding("ctrl+c", "interrupt", "Stop/quit", show=False, priority=True),
        Binding("ctrl+q", "quit", "Quit", priority=True),
        Binding("q", "quit", "Quit", show=False),
        Binding("f12", "save_screenshot", "Screenshot", show=False),
    ]

    busy: reactive[bool] = reactive(False)

    def __init__(
        self,
        service: ChatService,
        *,
        household: str = "demo",
        start: bool = True,
        voice: bool = False,
        choices: list[Choice] | None = None,
    ) -> None:
        super().__init__()
        self.service = service
        self.household = household
        self.voice = voice
        self._missed_in_a_row = 0  # push-to-talk turns not heard clearly, in a row
        self.ready = False
        # "tcp/HOST:PORT as NAME" when attached to a `pga serve` (tui.remote): no sim commands
        self.remote: str | None = getattr(service, "remote", None)
        cfg = getattr(service, "cfg", None)  # AgentService's ServiceConfig
        self.status = StatusView(reminiscence_goal=int(getattr(cfg, "reminiscence", 0) or 0))
        self.choices = choices
        self._start = start
        self._unsubscribe: Any = None
        self._shown: set[Reply] = set()
        self._last_interrupt = 0.0
        self._memory_seq = 0
        self._talk_stop: threading.Event | None = None
        self._arrangements = 0
        self._screenshots = 0

    # -- layout ------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        yield Header(icon="◆")
        yield StatusLine(self.status.render(), id="status")
        with Horizontal(id="main"):
            with Vertical(id="left"):
                yield VerticalScroll(id="chat")
                yield PromptInput(placeholder=IDLE_PROMPT, id="prompt")
            with Vertical(id="right"):
                yield CameraPane(id="camera")
                yield ProgressPanel(id="progress")
                yield MemoryPanel(id="memory")
        yield Footer()

    def on_mount(self) -> None:
        self.query_one("#chat", VerticalScroll).anchor()
        self.query_one("#prompt", PromptInput).focus()
        self._unsubscribe = self.service.bus.subscribe(self._from_agent)
        if self.choices is None:
            self._load_choices()
        if self._start and callable(getattr(self.service, "start", None)):
            self.say_note(
                f"Connecting to the agent on {self.remote}…"
                if self.remote
                else "Starting the robot… you can read the help (F1) meanwhile."
            )
            self._start_service()
        else:
            self.post_message(ServiceReady())
        self.set_interval(ROBOT_POLL_S, self._poll_robot)

    def _from_agent(self, event: Event) -> None:
        """The bus listener: runs on the agent's threads (or this one), posts to the app."""
        self.post_message(AgentEvent(event))

    def on_unmount(self) -> None:
        if self._unsubscribe is not None:
            self._unsubscribe()

    # -- chat messages -----------------------------------------------------------------------
    def _post(self, text: str, kind: str) -> ChatMessage:
        message = ChatMessage(text, classes=kind)
        self.query_one("#chat", VerticalScroll).mount(message)
        return message

    def say_note(self, text: str) -> None:
        self._post(text, "note")

    def say_error(self, text: str) -> None:
        self._post(text, "error")

    def _show_reply(self, reply: Reply) -> None:
        if reply in self._shown:  # a reply arrives on the bus and as say()'s result
            return
        self._shown.add(reply)
        self._post(reply.text, "agent")
        if self.voice:
            self._speak(reply.speech or reply.text)

    def _set_status(self, status: StatusView) -> None:
        self.status = status
        self.query_one("#status", StatusLine).update(status.render())

    def watch_busy(self, busy: bool) -> None:
        for prompt in self.query("#prompt").results(PromptInput):
            prompt.placeholder = BUSY_PROMPT if busy else IDLE_PROMPT

    # -- input -------------------------------------------------------------------------------
    @on(Input.Submitted, "#prompt")
    def _submitted(self, event: Input.Submitted) -> None:
        prompt = self.query_one("#prompt", PromptInput)
        text = event.value.strip()
        prompt.clear()
        if text:
            prompt.remember(text)
            self.submit(text)

    def submit(self, text: str, unsure: bool = False) -> None:
        """What happens when the person says `text` (typed or heard; `unsure`: heard only
        just clearly enough — the agent confirms an action first)."""
        try:
            command = parse_command(text)
        except CommandError as exc:
            self.say_error(str(exc))
            return
        if command is not None:
            self._run_command(command)
            return
        self._post(text, "user")
        if is_stop(text) and self.busy:
            self.action_stop()
        elif self.busy:
            self.say_note("I'm still busy with the last request — type *stop* or press Esc.")
        elif not self.ready:
            self.say_note("The robot is still starting — one moment, please.")
        else:
            self.busy = True
            self._turn(text, unsure)

    def _run_command(self, command: Command) -> None:
        sim = {Show: "/show", Arrange: "/arrange"}.get(type(command))
        if isinstance(command, Simple) and command.name == "camera":
            sim = "/camera"
        if self.remote and sim:
            self.say_error(f"`{sim}` is {REMOTE_ONLY}")
            return
        if self.busy and isinstance(command, Show | Arrange):
            self.say_note("The robot is working — wait until it's done, or type *stop*.")
            return
        if isinstance(command, Show):
            if command.name is None:
                self.action_pick()
            else:
                self._robot_action("show", command.name)
        elif isinstance(command, Arrange):
            self._arrangements += 1
            seed = command.seed if command.seed is not None else self._arrangements
            self._robot_action("arrange", command.kind, seed)
        elif command.name == "help":
            self.action_help()
        elif command.name == "camera":
            self._robot_action("camera")
        elif command.name == "stop":
            self.action_stop()
        elif command.name == "quit":
            self.exit(0)

    # -- actions -----------------------------------------------------------------------------
    def action_help(self) -> None:
        if not isinstance(self.screen, HelpScreen):
            self.push_screen(HelpScreen())

    def action_pick(self) -> None:
        if self.remote:
            self.say_error(f"Picking an object to show is {REMOTE_ONLY}")
            return
        if not self.choices:
            self.say_note(
                f"I have no list of the objects in household *{self.household}* — "
                "type `/show NAME` instead."
            )
            return
        self.push_screen(PickerScreen(self.choices), callback=self._picked)

    def _picked(self, name: str | None) -> None:
        if name:
            self._robot_action("show", name)

    def action_stop(self) -> None:
        """Halt the arm now (and stop speaking)."""
        stop_speaking()
        self.say_note("Stopping the arm.")
        self._stop_service()

    def action_interrupt(self) -> None:
        """Ctrl+C: stop the arm; a second Ctrl+C soon after quits."""
        now = time.monotonic()
        if now - self._last_interrupt < QUIT_WINDOW_S:
            self._quit()
            return
        self._last_interrupt = now
        self._stop_service()
        self.say_note("Stopped the arm. Press **Ctrl+C** again to quit.")

    async def action_quit(self) -> None:
        self._quit()

    def _quit(self) -> None:
        if self.busy:  # let the turn's worker return before the app goes
            self._stop_service()
        if self._talk_stop is not None:
            self._talk_stop.set()
        self.exit(0)

    def action_save_screenshot(self) -> None:
        """F12: the screen as SVG and PNG, for bug reports and the README."""
        self._screenshots += 1
        folder = os.environ.get(SCREENSHOT_ENV) or "."
        try:
            svg, png = save_both(self, folder, f"chat-{self._screenshots:02d}")
        except OSError as exc:
            self.notify(f"could not save a screenshot: {exc}", severity="error")
            return
        self.notify(f"saved {svg} and {png.name}")

    def action_talk(self) -> None:
        if self._talk_stop is not None:  # the second press ends the recording
            self._talk_stop.set()
            return
        self._talk_stop = threading.Event()
        self._talk(self._talk_stop)

    def _poll_robot(self) -> None:
        robot = self.service.robot
        latest = getattr(robot, "latest_state", None)
        state = latest() if callable(latest) else None
        if state is not None:
            updated = self.status.with_robot_state(bool(state.moving), bool(state.holding))
            if updated != self.status:
                self._set_status(updated)

    def refresh_memory(self) -> None:
        self._memory_seq += 1
        self._refresh_memory(self._memory_seq)

    # -- messages from the workers and the agent ---------------------------------------------
    def on_service_ready(self, _: ServiceReady) -> None:
        self.ready = True
        dialogue = self.service.dialogue
        speaker = getattr(dialogue, "speaker", "") if dialogue is not None else ""
        warming = self._start and callable(getattr(self.service.agent, "warm_up", None))
        self._set_status(
            replace(
                self.status,
                robot="connected",
                speaker=speaker or self.status.speaker,
                model="loading" if warming else self.status.model,
            )
        )
        self.query_one(ProgressPanel).started()
        self.refresh_memory()
        if self._start and self.remote:
            self.say_note(
                f"Connected to the agent on {self.remote}. Hello {speaker or 'there'}! "
                "Press F1 for help."
            )
        elif self._start:
            self.say_note(f"The robot is ready. Hello {speaker or 'there'}! Press F1 for help.")
            self._robot_action("camera")

    def on_service_failed(self, message: ServiceFailed) -> None:
        self._set_status(replace(self.status, robot="unavailable"))
        self.query_one(ProgressPanel).started("the robot did not start")
        self.say_error(message.text)

    def on_models_ready(self, _: ModelsReady) -> None:
        self._set_status(replace(self.status, model="ready"))

    def on_turn_done(self, message: TurnDone) -> None:
        for reply in message.replies:
            self._show_reply(reply)
        self.busy = False
        self.refresh_memory()
        dialogue = self.service.dialogue
        speaker = getattr(dialogue, "speaker", "")
        if speaker and speaker != self.status.speaker:
            self._set_status(replace(self.status, speaker=speaker))

    def on_turn_failed(self, message: TurnFailed) -> None:
        self.busy = False
        self.say_error(message.text)

    def on_robot_done(self, message: RobotDone) -> None:
        if message.text:
            self._post(message.text, "note")
        if message.image is not None:
            self.query_one(CameraPane).show(message.image, message.caption)

    def on_notice(self, message: Notice) -> None:
        self._post(message.text, message.kind)

    def on_heard(self, message: Heard) -> None:
        if message.text:
            self._missed_in_a_row = 0
            self.submit(message.text, message.unsure)
            return
        self._missed_in_a_row += 1
        note = "I didn't catch that — say it again, or type it."
        if self._missed_in_a_row == ENROL_HINT_AFTER and message.enrolled is False:
            who = message.speaker or "NAME"
            note += (f" If I often mishear you, `pga voice enrol --user {who}` teaches me your "
                     "voice at once: you read 20 short sentences. (I also learn it, more "
                     "slowly, from the commands I hear clearly.)")  # fmt: skip
        self.say_note(note)

    async def on_memory_loaded(self, message: MemoryLoaded) -> None:
        if message.seq == self._memory_seq:  # an older read finishing late is dropped
            await self.query_one(MemoryPanel).show(message.summaries)

    def on_agent_event(self, message: AgentEvent) -> None:
        event = message.event
        progress = self.query_one(ProgressPanel)
        if isinstance(event, Reply):
            self._show_reply(event)
        elif isinstance(event, Progress):
            progress.update_task(event.task, event.fraction, event.message)
        elif isinstance(event, ImageShown):
            try:
                image = shown_image(event.png, event.boxes)
            except ValueError as exc:
                log.warning("bad image from the agent: %s", exc)
            else:
                self.query_one(CameraPane).show(image, event.caption)
        elif isinstance(event, MemoryChanged):
            if event.change == "taught":
                progress.update_task("capture", 1.0, "done")
            self.refresh_memory()
        elif isinstance(event, Motion) and event.state == "idle":
            if 0.0 < progress.fraction("fetch") < 1.0:
                progress.update_task("fetch", 1.0, "done")
        elif isinstance(event, GraspResult) and not event.ok:
            progress.update_task("fetch", progress.fraction("fetch"), f"failed: {event.reason}")
        updated = self.status.apply(event)
        if self.remote and updated.robot != self.status.robot:
            if updated.robot == "unavailable":
                self.say_error(
                    f"**The agent went away** ({self.remote}). Is `pga serve` still running? "
                    "The chat reconnects by itself when it is back."
                )
            elif self.status.robot == "unavailable":
                self.say_note("The agent is back.")
        if updated != self.status:
            self._set_status(updated)
