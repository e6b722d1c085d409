"""'Stop' reaches a turn that is still looking, before the arm has moved."""

from __future__ import annotations

import threading
from types import SimpleNamespace

from agent.dialogue import DialogueManager
from agent.intents.types import KnownObject


class LookingAgent:
    """Just enough agent for a fetch turn that blocks in `observe` until released."""

    def __init__(self) -> None:
        self.turn = 0
        self.text = None
        self.bus = SimpleNamespace(publish=lambda _event: None)
        self.memory = SimpleNamespace(
            get_object=lambda _id: SimpleNamespace(id=1, name="wallet", owner=1),
            get_user=lambda _id: SimpleNamespace(name="Alex"),
        )
        self.looking = threading.Event()
        self.release = threading.Event()
        self.stop_calls = 0
        self._stop = threading.Event()
        self.stopped_when_released: bool | None = None

    def known_objects(self):
        return [KnownObject(1, "Alex", "wallet")]

    def owners(self):
        return ["Alex"]

    def reminiscence_size(self) -> int:
        return 0

    def stop(self) -> None:
        self.stop_calls += 1
        self._stop.set()

    def clear_stop(self) -> None:
        self._stop.clear()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    def observe(self):
        self.looking.set()
        self.release.wait(10)
        self.stopped_when_released = self.stopping
        raise RuntimeError("the test ends the turn here")


def test_stop_while_the_fetch_is_still_looking_stops_it() -> None:
    agent = LookingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    turn = threading.Thread(target=dm.handle, args=("bring me my wallet",))
    turn.start()
    assert agent.looking.wait(10), "the fetch never started looking"
    replies = dm.handle("stop")
    agent.release.set()
    turn.join(10)
    assert [r.text for r in replies] == ["Stopping."]
    assert agent.stop_calls == 1
    assert agent.stopped_when_released is True  # the flag survived until the turn's next step
    dm.handle("what do you know?")  # the next turn starts afresh
    assert not agent.stopping


def test_a_turn_waits_for_background_learning_instead_of_refusing() -> None:
    agent = LookingAgent()
    events: list = []
    agent.bus = SimpleNamespace(publish=events.append)
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm._lock.acquire()  # as AgentService._relearn_in_background does
    dm.background = "I'm finishing what I learned from my new pictures"
    threading.Timer(0.3, dm._lock.release).start()
    replies = dm.handle("what do you know?")
    assert not any("still busy" in r.text for r in replies)
    assert any(getattr(e, "task", "") == "relearn" for e in events)


def test_a_turn_during_another_request_is_still_refused() -> None:
    agent = LookingAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm._lock.acquire()  # someone else's request, not background work
    try:
        replies = dm.handle("what do you know?")
    finally:
        dm._lock.release()
    assert any("still busy" in r.text for r in replies)
