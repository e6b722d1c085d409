"""The chat's thread workers: everything that may block (starting the service, a turn, the
robot's sim calls and camera, reading the memory, push-to-talk) runs here, off the UI thread,
and reports back by posting messages. Every error becomes a message for the person."""

from __future__ import annotations

import logging
import threading
from typing import Any

from PIL import Image as PILImage
from textual import work
from textual.app import App

from tui.household import Choice, household_objects
from tui.memory_view import summarise
from tui.messages import (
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
from tui.service import EXPECTED_ERRORS, ChatService, describe_error
from tui.voice import PushToTalk, VoiceUnavailable, speak

log = logging.getLogger(__name__)


class ChatWorkers(App[int]):
    """The base of `tui.app.ChatApp`: its workers."""

    service: ChatService
    choices: list[Choice] | None
    household: str
    _talk_stop: threading.Event | None
    # (push-to-talk, memory, speaker, transcript) of a command heard unsurely, until the next turn
    _awaiting_yes: tuple[Any, Any, Any, Any] | None = None

    @work(thread=True, group="service", exit_on_error=False)
    def _start_service(self) -> None:
        try:
            self.service.start()  # type: ignore[attr-defined]
        except BaseException as exc:
            log.exception("the service did not start")
            self.post_message(ServiceFailed(describe_error(exc)))
            return
        self.post_message(ServiceReady())
        warm_up = getattr(self.service.agent, "warm_up", None)
        if callable(warm_up):
            try:
                warm_up()
            except EXPECTED_ERRORS as exc:
                self.post_message(Notice(describe_error(exc), "error"))
        self.post_message(ModelsReady())

    @work(thread=True, group="turn", exit_on_error=False)
    def _turn(self, text: str, unsure: bool = False) -> None:
        try:
            replies = self.service.say(text, unsure=unsure)
        except Exception as exc:
            if not isinstance(exc, EXPECTED_ERRORS):
                log.exception("turn %r failed", text[:80])
            self.post_message(TurnFailed(describe_error(exc)))
            return
        self.post_message(TurnDone(list(replies)))
        if not unsure:  # the turn after one heard unsurely: was it a yes to "Did you say …?"
            self._learn_if_confirmed()

    def _learn_if_confirmed(self) -> None:
        """A push-to-talk command asked about and confirmed with "yes" was heard right: its
        speaker's voice profile learns from it (in this turn's worker, after the reply)."""
        awaiting, self._awaiting_yes = self._awaiting_yes, None
        take = getattr(getattr(self.service, "dialogue", None), "take_heard_confirmed", None)
        words = take() if callable(take) else None
        if awaiting is None or not isinstance(words, str):
            return
        ptt, memory, speaker, transcript = awaiting
        if words.lower().split() != str(transcript.text).lower().split():
            return  # another question was confirmed (typed, or a later one)
        note = ptt.learn(memory, speaker, transcript, confirmed=True)  # never raises
        if note:
            self.post_message(Notice(note))

    @work(thread=True, group="stop", exit_on_error=False)
    def _stop_service(self) -> None:
        try:
            self.service.stop()
        except Exception as exc:  # noqa: BLE001 - shown to the person
            self.post_message(Notice(describe_error(exc), "error"))

    @work(thread=True, group="robot", exit_on_error=False)
    def _robot_action(self, what: str, *args: Any) -> None:
        robot = self.service.robot
        if robot is None:
            self.post_message(Notice("The robot is still starting — one moment, please."))
            return
        try:
            if what == "show":
                (name,) = args
                robot.sim_place(name, spot="show")
                text = f"I've put **{name}** on the show spot. Tell me what it is: *this is my …*"
                caption = f"{name} on the show spot"
            elif what == "arrange":
                kind, seed = args
                laid = robot.sim_reset(kind, seed)
                count = len(laid.get("objects", [])) if isinstance(laid, dict) else 0
                text = f"A new **{kind}** table (seed {seed})" + (
                    f" with {count} things on it." if count else "."
                )
                caption = f"{kind} table, seed {seed}"
            else:
                text, caption = "", "the table now"
            image = PILImage.fromarray(robot.camera().rgb)
        except Exception as exc:  # noqa: BLE001 - shown to the person
            self.post_message(Notice(describe_error(exc), "error"))
            return
        self.post_message(RobotDone(text, image, caption))

    @work(thread=True, group="memory", exit_on_error=False)
    def _refresh_memory(self, seq: int) -> None:
        memory = self.service.memory
        if memory is None:
            return
        try:
            summaries = summarise(memory)
        except Exception:
            log.exception("could not read the memory for the panel")
            return
        self.post_message(MemoryLoaded(seq, summaries))

    @work(thread=True, group="household", exit_on_error=False)
    def _load_choices(self) -> None:
        self.choices = household_objects(self.household)

    @work(thread=True, group="voice", exit_on_error=False)
    def _talk(self, stop: threading.Event) -> None:
        try:
            ptt = PushToTalk.open()
            self.post_message(Notice("Listening… press **Ctrl+T** again when you're done."))
            audio = ptt.record(stop)
            agent = self.service.agent
            objects = agent.known_objects() if agent is not None else []
            memory = getattr(agent, "memory", None)
            speaker = getattr(getattr(self.service, "dialogue", None), "speaker", None)
            text, unsure = ptt.hear(audio, objects, memory, speaker)
            asked = ptt.unconfirmed()  # a "yes" to "Did you say …?" makes it one to learn from
            if asked is not None:  # (not cleared otherwise: this may be the spoken "yes")
                self._awaiting_yes = (ptt, memory, speaker, asked)
            self.post_message(Heard(text, unsure, speaker, ptt.enrolled(memory, speaker)))
            note = ptt.learn(memory, speaker)  # after the command is on its way
            if note:
                self.post_message(Notice(note))
        except VoiceUnavailable as exc:
            self.post_message(Notice(str(exc), "error"))
        except Exception as exc:
            log.exception("push-to-talk failed")
            self.post_message(Notice(describe_error(exc), "error"))
        finally:
            self._talk_stop = None

    @work(thread=True, group="speech", exit_on_error=False)
    def _speak(self, text: str) -> None:
        speak(text)
