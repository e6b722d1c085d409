"""A rename (or correction) the memory already holds is not reported as "nothing was
changed" when relearning from it fails afterwards."""

from __future__ import annotations

from agent.dialogue import DialogueManager, State
from tests.agent.test_stop import LookingAgent


class RenamingAgent(LookingAgent):
    def __init__(self, relearn_error: Exception | None) -> None:
        super().__init__()
        self.renamed: list[tuple[int, str]] = []
        self.relearn_error = relearn_error
        self.memory.rename_object = lambda oid, new: self.renamed.append((oid, new))

    def relearn(self, progress=None):
        if self.relearn_error is not None:
            raise self.relearn_error
        return {}


def test_a_rename_whose_relearning_fails_says_it_is_saved() -> None:
    agent = RenamingAgent(RuntimeError("disk full"))
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    texts = [r.text for r in dm.handle("rename my wallet to purse")]
    assert agent.renamed == [(1, "purse")]
    assert texts[0] == "OK — your wallet is now called purse."
    assert "saved, but I couldn't relearn" in texts[1] and "RuntimeError" in texts[1]
    assert not any("nothing was changed" in t for t in texts)
    assert dm.state is State.IDLE


def test_a_rename_that_relearns_says_only_that() -> None:
    agent = RenamingAgent(None)
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    assert [r.text for r in dm.handle("rename my wallet to purse")] == [
        "OK — your wallet is now called purse."
    ]
