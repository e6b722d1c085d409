"""Where only the own-look check ruled out the grounder's answer (`Grounding.doubted`), the
agent asks "is it this one?" instead of saying it can't see the object."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from agent.core import AgentConfig
from agent.dialogue import DialogueManager, State
from agent.head import OwnLook, among_lookalikes, looks_like_own
from skills.ground import NOT_HERE, grounding_from_probs
from tests.agent.test_stop import LookingAgent


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float32)
    return v / np.linalg.norm(v)


def test_among_lookalikes_names_the_proposal_only_the_own_look_ruled_out() -> None:
    look = OwnLook(_unit([1, 0, 0]), floor=0.9, nodes=20)
    z = np.stack([_unit([0.5, 1, 0])])  # far below the object's floor
    confident = grounding_from_probs(np.array([0.7, 0.3], dtype=np.float32), 0.05)
    g = among_lookalikes(confident, z, [4], _unit([1, 0, 0])[None], 4, 0.05, look)
    assert g.best == NOT_HERE and g.doubted == 0
    assert np.isclose(g.doubted_confidence, 0.7)
    # "not here" already won before the check: nothing to ask about
    absent = grounding_from_probs(np.array([0.2, 0.8], dtype=np.float32), 0.05)
    g = among_lookalikes(absent, z, [4], _unit([1, 0, 0])[None], 4, 0.05, look)
    assert g.best == NOT_HERE and g.doubted == NOT_HERE


class DoubtingAgent(LookingAgent):
    """One proposal on the right; the grounding is "not here", doubted or not."""

    def __init__(self, doubted: int, confidence: float = 0.7, looks_like: int = NOT_HERE) -> None:
        super().__init__()
        self.config = AgentConfig()
        self.shown: list = []
        probs = np.array([0.2, 0.8], dtype=np.float32)
        self.grounding = replace(
            grounding_from_probs(probs, 0.5),
            doubted=doubted,
            doubted_confidence=confidence,
            looks_like=looks_like,
        )

    def observe(self):
        return SimpleNamespace(proposals=[SimpleNamespace(centroid=(0.3, -0.2, 0.05))])

    def ground_object(self, obs, object_id):
        return self.grounding

    def show_image(self, obs, boxes, caption="") -> None:
        self.shown.append((boxes, caption))


def test_a_doubted_answer_is_asked_about_and_yes_tells_where_it_is() -> None:
    agent = DoubtingAgent(doubted=0)
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    replies = dm.handle("where is my wallet?")
    assert "not sure I can see your wallet" in replies[-1].text and replies[-1].asks
    assert dm.state == State.CONFIRMING and agent.shown[-1][0] == [(0, "this one?")]
    replies = dm.handle("yes")
    assert replies[-1].text == "Your wallet is on the right of the table — I've boxed it."
    assert dm.pending is None


def test_a_doubted_answer_denied_is_not_seen() -> None:
    dm = DialogueManager(DoubtingAgent(doubted=0), speaker="Alex")  # type: ignore[arg-type]
    dm.handle("where is my wallet?")
    assert dm.handle("no")[-1].text == "OK — I can't see your wallet on the table."


def test_without_a_doubted_proposal_it_just_can_t_see_it() -> None:
    agent = DoubtingAgent(doubted=NOT_HERE)
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    replies = dm.handle("where is my wallet?")
    assert replies[-1].text == "I can't see your wallet on the table."
    assert dm.pending is None and agent.shown[-1][0] == []


def test_a_doubted_guess_the_agent_would_not_have_trusted_anyway_is_not_asked_about() -> None:
    agent = DoubtingAgent(doubted=0, confidence=0.2)  # under AgentConfig.min_confidence
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    assert dm.handle("where is my wallet?")[-1].text == "I can't see your wallet on the table."
    assert dm.pending is None


def test_looks_like_own_is_the_most_alike_proposal_only_above_the_usual_bar() -> None:
    look = OwnLook(_unit([1, 0, 0]), floor=0.8, nodes=20, usual=0.9)
    z = np.stack([_unit([1, 0.6, 0]), _unit([1, 0.1, 0]), _unit([0, 1, 0])])
    assert looks_like_own(z, look) == 1
    assert looks_like_own(z[[0, 2]], look) == NOT_HERE  # 0.86 < 0.9: not its usual look
    assert looks_like_own(z, OwnLook(look.mean, floor=None, nodes=3)) == NOT_HERE


def test_among_lookalikes_names_what_looks_like_the_object_where_the_grounder_says_not_here():
    look = OwnLook(_unit([1, 0, 0]), floor=0.8, nodes=20, usual=0.9)
    z = np.stack([_unit([0, 1, 0]), _unit([1, 0.1, 0])])
    absent = grounding_from_probs(np.array([0.1, 0.2, 0.7], dtype=np.float32), 0.05)
    g = among_lookalikes(absent, z, [4], _unit([1, 0, 0])[None], 4, 0.05, look)
    assert g.best == NOT_HERE and g.doubted == NOT_HERE and g.looks_like == 1
    # a confident answer is left as it is: nothing to ask about
    sure = grounding_from_probs(np.array([0.05, 0.9, 0.05], dtype=np.float32), 0.05)
    g = among_lookalikes(sure, z, [4], _unit([1, 0, 0])[None], 4, 0.05, look)
    assert g.best == 1 and g.looks_like == NOT_HERE


def test_not_here_beside_something_that_looks_like_it_is_asked_about() -> None:
    agent = DoubtingAgent(doubted=NOT_HERE, looks_like=0)
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    replies = dm.handle("where is my wallet?")
    assert replies[-1].text == "I'm not sure I can see your wallet — is it the one on the right?"
    assert replies[-1].asks and agent.shown[-1][0] == [(0, "this one?")]
    assert dm.handle("yes")[-1].text == "Your wallet is on the right of the table — I've boxed it."
    dm.handle("where is my wallet?")
    assert dm.handle("no")[-1].text == "OK — I can't see your wallet on the table."


def test_an_unusual_looking_answer_is_asked_about_before_fetching() -> None:
    look = OwnLook(_unit([1, 0, 0]), floor=0.5, nodes=20, usual=0.95)
    z = np.stack([_unit([1, 0.5, 0]), _unit([0, 1, 0])])  # the best: 0.89, under usual
    sure = grounding_from_probs(np.array([0.9, 0.05, 0.05], dtype=np.float32), 0.05)
    g = among_lookalikes(sure, z, [4], _unit([1, 0, 0])[None], 4, 0.05, look)
    assert g.best == 0 and g.unusual
    usual = replace(look, usual=0.8)
    assert not among_lookalikes(sure, z, [4], _unit([1, 0, 0])[None], 4, 0.05, usual).unusual


class UnusualAgent(DoubtingAgent):
    def __init__(self) -> None:
        super().__init__(doubted=NOT_HERE)
        probs = np.array([0.9, 0.1], dtype=np.float32)
        self.grounding = replace(grounding_from_probs(probs, 0.05), unusual=True)
        self.fetched: list[int] = []


def test_fetch_of_an_unusual_looking_one_asks_and_no_leaves_it(monkeypatch) -> None:
    agent = UnusualAgent()
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    monkeypatch.setattr(dm, "_do_fetch", lambda obs, oid, i, *a: agent.fetched.append(i) or ["ok"])
    replies = dm.handle("bring me my wallet")
    assert replies[-1].text == (
        "Is this your wallet, the one on the right? It looks a little different from usual."
    )
    assert replies[-1].asks and agent.shown[-1][0] == [(0, "this one?")] and not agent.fetched
    assert dm.handle("no")[-1].text == "OK — then I can't see your wallet on the table."
    assert not agent.fetched
    dm.handle("bring me my wallet")
    assert dm.handle("yes")[-1].text == "ok" and agent.fetched == [0]


def test_inspect_of_an_unusual_looking_one_says_where_and_that_it_is_not_sure() -> None:
    dm = DialogueManager(UnusualAgent(), speaker="Alex")  # type: ignore[arg-type]
    assert dm.handle("where is my wallet?")[-1].text == (
        "Your wallet is on the right of the table — I've boxed it. It looks a little different "
        "from usual, though, so I am not sure."
    )
    assert dm.pending is None


def test_own_looks_knows_the_usual_look_only_from_enough_table_nodes() -> None:
    from agent.head import OWN_USUAL_MIN_NODES, own_looks

    rng = np.random.default_rng(0)
    n = OWN_USUAL_MIN_NODES
    z = rng.normal(size=(2 * n, 4)).astype(np.float32) + np.array([5, 0, 0, 0], np.float32)
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    labels = np.array([1] * n + [2] * (n - 1) + [-1])
    looks = own_looks(z, labels, np.array(["propagated"] * (2 * n), dtype=object))
    assert looks[1].usual is not None and looks[1].floor is not None
    assert looks[1].floor <= looks[1].usual
    assert looks[2].usual is None and looks[2].floor is not None  # one node short


class LabellingAgent(DoubtingAgent):
    """Keeps what the dialogue stores: frames (node ids 100, 101, …) and labels."""

    def __init__(self, **kw) -> None:
        super().__init__(doubted=NOT_HERE, **kw)
        self.labels: list = []
        self.frames = 0
        self.memory.set_labels = lambda ids, labels, source: self.labels.append(
            (list(ids), list(labels), source)
        )

    def store_fetch_image(self, obs) -> list[int]:
        self.frames += 1
        return [100, 101]


def test_a_yes_about_a_boxed_candidate_is_kept_as_a_label_and_a_no_is_not() -> None:
    agent = LabellingAgent(looks_like=0)
    dm = DialogueManager(agent, speaker="Alex")  # type: ignore[arg-type]
    dm.handle("where is my wallet?")
    dm.handle("no")
    assert agent.labels == [] and agent.frames == 0  # "not mine" may be someone else's
    dm.handle("where is my wallet?")
    dm.handle("yes")
    assert agent.labels == [([100], [1], "corrected")] and agent.frames == 1


def test_no_usual_look_where_the_taught_picture_itself_is_not_usual() -> None:
    """Where most of an object's table labels are its look-alikes, their mean is theirs, and
    the person's own picture of it falls below the bar: then there is no usual look."""
    from agent.head import OWN_USUAL_MIN_NODES, own_looks

    n = OWN_USUAL_MIN_NODES + 5
    rng = np.random.default_rng(1)
    lookalikes = rng.normal([5, 0, 0, 0], 0.3, size=(n, 4)).astype(np.float32)
    lookalikes /= np.linalg.norm(lookalikes, axis=1, keepdims=True)
    for taught, has_usual in (([5, 0, 0, 0], True), ([2, 3, 0, 0], False)):
        z = np.vstack([lookalikes, _unit(taught)[None]])
        sources = np.array(["propagated"] * n + ["taught"], dtype=object)
        look = own_looks(z, np.ones(n + 1, int), sources)[1]
        assert (look.usual is not None) is has_usual
        assert look.floor is not None  # the floor is kept either way
