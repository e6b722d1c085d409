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
    # (push-to-talk, memory, speaker, transcript) of what push-to-talk last heard, until the
    # turn it started is done; and of the last two heard unsurely (an action in them is asked
    # about, and a "yes" makes them ones to learn from), until a turn not heard unsurely
    _heard: tuple[Any, Any, Any, Any] | None = None
    _awaiting_yes: tuple[tuple[Any, Any, Any, Any], ...] = ()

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
        self._learn_after_turn(text, unsure)  # after the reply: it takes about half a second

    def _keep_heard(self, ptt: PushToTalk, memory: Any, speaker: str | None) -> None:
        """What push-to-talk just heard, kept for `_learn_after_turn`."""
        transcript = ptt.take_heard()
        if transcript is None:
            return
        entry = (ptt, memory, speaker, transcript)
        self._heard = entry
        if getattr(transcript, "ok", False) and getattr(transcript, "unsure", False) is True:
            self._awaiting_yes = (*self._awaiting_yes[-1:], entry)

    def _learn_after_turn(self, text: str, unsure: bool) -> None:
        """The speaker's voice profile learns from what push-to-talk heard for this turn, if
        it was heard clearly and the speaker is still who it was ("this is Bob" is not Alex's
        voice), and from a command heard unsurely that this turn confirmed with "yes" to
        "Did you say …?"."""
        heard, self._heard = self._heard, None
        dialogue = getattr(self.service, "dialogue", None)
        take = getattr(dialogue, "take_heard_confirmed", None)
        words = take() if callable(take) else None
        if heard is None and not self._awaiting_yes:
            return  # nothing push-to-talk heard (typed turns): agent.voice stays unloaded
        from agent.voice.usage import same_words

        notes = []
        if isinstance(words, str):
            for entry in self._awaiting_yes:
                if same_words(words, entry[3].text):
                    self._awaiting_yes = tuple(e for e in self._awaiting_yes if e is not entry)
                    ptt, memory, speaker, transcript = entry
                    notes.append(ptt.learn(memory, speaker, transcript, confirmed=True))
                    break
        if not unsure:
            self._awaiting_yes = ()
        if heard is not None and same_words(heard[3].text, text):
            ptt, memory, speaker, transcript = heard
            if speaker == getattr(dialogue, "speaker", None):
                notes.append(ptt.learn(memory, speaker, transcript))  # never raises
        for note in notes:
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
            agent = self.service.agent
            objects = agent.known_objects() if agent is not None else []
            memory = getattr(agent, "memory", None)
            speaker = getattr(getattr(self.service, "dialogue", None), "speaker", None)
            text, unsure = ptt.listen(stop, objects, memory, speaker)  # heard as recorded
            self._keep_heard(ptt, memory, speaker)  # learned from after its turn
            self.post_message(Heard(text, unsure, speaker, ptt.enrolled(memory, speaker)))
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
