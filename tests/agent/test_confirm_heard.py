"""A command heard only just clearly enough is confirmed before the arm moves or the memory
changes ("Did you say …?"): the dialogue, the recogniser's flag, push-to-talk and remote audio."""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
import pytest

from agent.dialogue import DialogueManager, State
from tests.agent.test_stop import LookingAgent


class FetchingAgent(LookingAgent):
    """Just enough agent for a fetch turn: `observe` records that the fetch began."""

    def __init__(self) -> None:
        super().__init__()
        self.fetches = 0

    def observe(self):
        self.fetches += 1
        raise RuntimeError("the test ends the fetch here")


def test_an_unsure_fetch_is_asked_about_and_done_on_yes() -> None:
    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    replies = dm.handle("bring me my wallet", unsure=True)
    assert [r.text for r in replies] == ["Did you say “bring me my wallet”?"]
    assert replies[-1].asks and dm.state == State.CONFIRMING
    assert agent.fetches == 0  # nothing done yet
    dm.handle("yes")
    assert agent.fetches == 1 and dm.pending is None


def test_a_yes_says_which_words_were_heard_right() -> None:
    """The words confirmed are kept once for the voice profile to learn from; a no, or a
    command not asked about, confirms nothing."""
    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm.handle("bring me my wallet", unsure=True)
    assert dm.take_heard_confirmed() is None, "asked, not yet confirmed"
    dm.handle("yes")
    assert dm.take_heard_confirmed() == "bring me my wallet"
    assert dm.take_heard_confirmed() is None, "once"
    dm.handle("bring me my wallet", unsure=True)
    dm.handle("no")
    dm.handle("bring me my wallet")
    assert dm.take_heard_confirmed() is None
    dm.handle("bring me my wallet", unsure=True)
    dm.handle("yes")
    dm.handle("what can you do")  # a turn later: that yes is no longer this turn's
    assert dm.take_heard_confirmed() is None


def test_an_unsure_fetch_answered_no_is_not_done() -> None:
    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm.handle("bring me my wallet", unsure=True)
    assert [r.text for r in dm.handle("no")] == ["OK — please say it again."]
    assert agent.fetches == 0 and dm.pending is None and dm.state == State.IDLE


def test_an_open_yes_no_question_gives_way_and_yes_runs_the_new_command() -> None:
    from agent.dialogue import Pending

    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm.pending = Pending(on_yes=lambda: ["the old question's yes"])  # e.g. "Forget your …?"
    replies = dm.handle("bring me my wallet", unsure=True)
    assert replies[-1].text == "Did you say “bring me my wallet”?"
    dm.handle("yes")
    assert agent.fetches == 1 and dm.pending is None  # the fetch, not the stale question


def test_an_open_clarifying_question_may_take_an_unsure_command_as_its_answer() -> None:
    from agent.dialogue import Pending

    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    answers: list = []
    dm.pending = Pending(choose=lambda text: answers.append(text) or ["the blue one, then."])
    replies = dm.handle("bring me my wallet", unsure=True)
    assert answers == ["bring me my wallet"] and replies[-1].text == "the blue one, then."


def test_another_persons_clarifying_question_does_not_skip_the_confirmation() -> None:
    from agent.dialogue import Pending

    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm.pending = Pending(choose=lambda text: ["Alex's answer"], speaker="Alex")
    replies = dm.handle("bring me my wallet", "Sam", unsure=True)
    assert replies[-1].text == "Did you say “bring me my wallet”?"
    assert agent.fetches == 0


def test_only_actions_are_confirmed_and_only_when_unsure() -> None:
    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    assert dm.handle("help", unsure=True)[0].text.startswith("Here is what")  # answered
    assert dm.pending is None
    dm.handle("bring me my wallet")  # typed, or heard clearly: done at once
    assert agent.fetches == 1


def test_the_recogniser_marks_a_trusted_but_narrow_transcript_unsure() -> None:
    from agent.voice.config import RecognizerConfig
    from agent.voice.recognizer import Transcript

    bar = RecognizerConfig().confirm_below
    assert Transcript("get my wallet", bar - 0.05, True).unsure
    assert not Transcript("get my wallet", bar + 0.05, True).unsure
    assert not Transcript("get my wallet", 0.1, True).unsure  # not trusted at all: not ok
    with pytest.raises(ValueError, match="confirm_below"):
        RecognizerConfig(confirm_below=1.5)


def test_push_to_talk_passes_the_flag_on() -> None:
    from tui.voice import _heard_of

    assert _heard_of(SimpleNamespace(text=" get my keys ", ok=True, unsure=True)) == (
        "get my keys",
        True,
    )
    assert _heard_of(SimpleNamespace(text="get my keys", ok=True)) == ("get my keys", False)
    assert _heard_of(SimpleNamespace(text="x", ok=False, unsure=True)) == ("", False)
    assert _heard_of("get my keys") == ("get my keys", False)


def test_remote_audio_heard_unsurely_is_confirmed_by_the_agent() -> None:
    from agent.events import Reply
    from agent.remote.server import RemoteServer

    calls: list = []

    class Agent:
        def say(self, text, speaker=None, unsure=False):
            calls.append((text, speaker, {"unsure": True} if unsure else {}))
            return [Reply("Did you say “get my keys”?" if unsure else "Fetching.", asks=unsure)]

    answers: list = []
    server = RemoteServer.__new__(RemoteServer)
    server.agent = Agent()  # type: ignore[assignment]
    server.transcribe = lambda wav: SimpleNamespace(text="get my keys", ok=True, unsure=True)
    server._reply = lambda query, payload: answers.append(payload)  # type: ignore[method-assign]
    request = SimpleNamespace(text=None, wav=b"RIFF", id="7", unsure=False)
    item = SimpleNamespace(request=request, user="Sam", query=None, received=time.monotonic())
    server._answer(item)  # type: ignore[arg-type]
    assert calls == [("get my keys", "Sam", {"unsure": True})]
    assert answers and "Did you say" in str(answers[0])


def test_pga_say_audio_heard_unsurely_asks_and_stops(monkeypatch, tmp_path, capsys) -> None:
    import argparse

    import agent.service
    import agent.voice
    from agent.events import Reply
    from agent.talk_cli import _say
    from agent.voice.recognizer import Transcript

    said: list = []

    class Service:
        def __init__(self, cfg) -> None:
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc) -> None:
            pass

        def say(self, text, speaker=None, unsure=False):
            said.append((text, unsure))
            return [Reply("Did you say “get my keys”?", asks=True)]

    heard = Transcript("get my keys", 0.6, True)  # trusted, under confirm_below
    speakers: list = []

    def transcribe(audio, rate, memory=None, speaker=None):
        speakers.append(speaker)  # whose voice profile to use
        return heard

    monkeypatch.setattr(agent.voice, "read_wav", lambda path: np.zeros(16000, np.int16))
    monkeypatch.setattr(agent.voice, "transcribe", transcribe)
    monkeypatch.setattr(agent.service, "AgentService", Service)
    args = argparse.Namespace(text=None, audio="x.wav", memory=str(tmp_path / "m"),
                              household="demo", connect=None, user=None)  # fmt: skip
    assert _say(args) == 0
    assert said == [("get my keys", True)]
    assert speakers == ["Alex"]  # the demo household's speaker, as the agent will assume
    out = capsys.readouterr().out
    assert "Did you say" in out and 'type it: pga say "get my keys"' in out


def test_pga_say_audio_refuses_words_too_and_a_bad_file_before_the_memory(tmp_path, capsys) -> None:
    import argparse

    from agent.talk_cli import _say
    from agent.voice import AudioError

    mem = tmp_path / "typo"
    args = argparse.Namespace(text="hello", audio=str(tmp_path / "a.wav"), memory=str(mem),
                              household="demo", connect=None, user=None)  # fmt: skip
    assert _say(args) == 2
    assert "not both" in capsys.readouterr().err
    with pytest.raises(AudioError, match="cannot read"):
        _say(argparse.Namespace(**{**vars(args), "text": None}))
    assert not mem.exists()  # nothing made at the mistyped path


def test_an_open_question_is_answered_only_by_the_person_asked() -> None:
    agent = FetchingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm.handle("bring me my wallet", "Alex", unsure=True)
    assert dm.pending is not None and dm.pending.speaker == "Alex"
    replies = dm.handle("yes", "Sam")
    assert [r.text for r in replies] == ["That was Alex's question — Alex, yes or no?"]
    assert agent.fetches == 0 and dm.pending is not None  # still Alex's to answer
    dm.handle("yes", "Alex")
    assert agent.fetches == 1 and dm.pending is None
