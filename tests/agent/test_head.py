"""The instance head's pieces that need no training data."""

from __future__ import annotations

import numpy as np

from agent.head import (
    OWN_MIN_NODES,
    OwnLook,
    among_lookalikes,
    own_looks,
    penalise_lookalikes,
    project,
    prototypes,
    unlike_own_look,
)
from skills.ground import NOT_HERE, grounding_from_probs


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float32)
    return v / np.linalg.norm(v)


def test_a_proposal_more_like_another_known_object_loses() -> None:
    protos = np.stack([_unit([1, 0, 0]), _unit([0, 1, 0])])  # vitamins, sleeping pills
    z = np.stack([_unit([0.3, 1, 0]), _unit([1, 0.3, 0])])  # proposal 0 looks like the pills
    probs = np.array([0.6, 0.3, 0.1], dtype=np.float32)  # the grounder prefers proposal 0
    out = penalise_lookalikes(probs, z, protos, target=0)  # "my vitamins"
    assert out.argmax() == 1
    assert np.isclose(out.sum(), 1.0)
    # Proposal 1 and "not here" keep their ratio: nothing is boosted.
    assert np.isclose(out[1] / out[2], probs[1] / probs[2], rtol=1e-4)


def test_nothing_changes_without_another_object_to_tell_apart() -> None:
    probs = np.array([0.2, 0.7, 0.1], dtype=np.float32)
    z = np.stack([_unit([1, 0]), _unit([0, 1])])
    assert penalise_lookalikes(probs, z, _unit([1, 0])[None], target=0) is probs


def test_an_absent_object_stays_absent() -> None:
    protos = np.stack([_unit([1, 0, 0]), _unit([0, 1, 0])])
    z = np.stack([_unit([0, 1, 0.2])])  # only the other object is on the table
    probs = np.array([0.3, 0.7], dtype=np.float32)
    out = penalise_lookalikes(probs, z, protos, target=0)
    assert out[-1] > probs[-1]


def test_project_without_a_head_is_the_identity() -> None:
    x = np.random.default_rng(0).normal(size=(4, 6)).astype(np.float32)
    assert np.array_equal(project(x, None), x)
    w = np.random.default_rng(1).normal(size=(6, 3)).astype(np.float32)
    assert np.allclose(np.linalg.norm(project(x, w), axis=1), 1.0, atol=1e-5)


def test_prototypes_are_unit_means_per_object() -> None:
    z = np.array([[1, 0], [1, 0.2], [0, 1], [5, 5]], dtype=np.float32)
    ids, protos = prototypes(z, np.array([7, 7, 3, -1]))
    assert ids == [3, 7]
    assert np.allclose(protos[0], [0, 1]) and np.allclose(protos[1], _unit([2, 0.2]))


def test_among_lookalikes_grounds_the_person_s_object_not_its_lookalike() -> None:
    z = np.stack([_unit([0.3, 1, 0]), _unit([1, 0.3, 0])])
    ids, protos = prototypes(np.stack([_unit([1, 0, 0]), _unit([0, 1, 0])]), np.array([4, 9]))
    g = grounding_from_probs(np.array([0.6, 0.3, 0.1], dtype=np.float32), 0.05)
    assert g.best == 0
    assert among_lookalikes(g, z, ids, protos, 4, 0.05).best == 1  # object 4 looks like row 1
    assert among_lookalikes(g, z, ids, protos, 12, 0.05) is g  # an object the memory lacks
    only_other = among_lookalikes(
        grounding_from_probs(np.array([0.55, 0.45], dtype=np.float32), 0.05),
        z[:1], ids, protos, 4, 0.05,
    )  # fmt: skip
    assert only_other.best == NOT_HERE


def _spread(centre, n: int, scale: float, seed: int = 0) -> np.ndarray:
    """n unit rows scattered around `centre`."""
    noise = np.random.default_rng(seed).normal(scale=scale, size=(n, len(centre)))
    z = np.asarray(centre, dtype=np.float32) + noise
    return (z / np.linalg.norm(z, axis=1, keepdims=True)).astype(np.float32)


def test_own_looks_come_from_table_pictures_and_need_enough_of_them_for_a_floor() -> None:
    z = np.concatenate([_spread([1, 0, 0], 8, 0.05), _spread([0, 1, 0], 2, 0.05, 1),
                        _spread([0, 0, 1], 4, 0.05, 2)])  # fmt: skip
    labels = np.array([1] * 8 + [2] * 2 + [3] * 4)
    sources = np.array(["taught"] + ["propagated"] * 7 + ["taught", "corrected"] + ["view"] * 4,
                       dtype=object)  # fmt: skip
    looks = own_looks(z, labels, sources)
    assert sorted(looks) == [1, 2]  # object 3 has views only: close-ups, not the table
    assert looks[1].nodes == 8 and looks[1].floor is not None
    assert np.isclose(looks[1].floor, np.quantile(z[:8] @ looks[1].mean, 0.05), atol=1e-6)
    assert looks[1].floor > float((z[:8] @ looks[1].mean).min())
    assert np.isclose(np.linalg.norm(looks[1].mean), 1.0, atol=1e-5)
    # nearly all of its own nodes reach the floor
    assert float(np.mean(z[:8] @ looks[1].mean >= looks[1].floor)) >= 0.875
    assert looks[2].nodes == 2 < OWN_MIN_NODES and looks[2].floor is None


def test_a_proposal_far_below_the_object_s_own_look_gives_way_to_not_here() -> None:
    look = OwnLook(_unit([1, 0, 0]), floor=0.9, nodes=20)
    z = np.stack([_unit([0.5, 1, 0])])  # cosine 0.45: far below anything the object looked like
    probs = np.array([0.7, 0.3], dtype=np.float32)
    assert unlike_own_look(probs, z, look).argmax() == 1  # "not here"
    # without a floor (too few nodes) nothing changes
    assert unlike_own_look(probs, z, OwnLook(look.mean, None, 2)) is probs


def test_proposals_as_alike_as_the_object_s_own_appearances_keep_their_odds() -> None:
    look = OwnLook(_unit([1, 0, 0]), floor=0.8, nodes=20)
    z = np.stack([_unit([1, 0.45, 0]), _unit([1, 0.1, 0]), _unit([0.2, 1, 0])])  # cos .91 .99 .2
    probs = np.array([0.5, 0.2, 0.2, 0.1], dtype=np.float32)
    out = unlike_own_look(probs, z, look)
    assert np.isclose(out.sum(), 1.0)
    assert np.isclose(out[0] / out[1], probs[0] / probs[1], rtol=1e-4)  # both above the floor
    assert np.isclose(out[0] / out[3], probs[0] / probs[3], rtol=1e-4)  # nothing is boosted
    assert out[2] < probs[2] * 0.01  # the one far below it is all but ruled out


def test_among_lookalikes_uses_the_own_look_even_with_a_single_known_object() -> None:
    z = np.stack([_unit([0.2, 1, 0])])  # only something unlike the object is on the table
    ids, protos = prototypes(_unit([1, 0, 0])[None], np.array([4]))
    g = grounding_from_probs(np.array([0.7, 0.3], dtype=np.float32), 0.05)
    assert among_lookalikes(g, z, ids, protos, 4, 0.05) is g  # no other object to tell apart
    look = OwnLook(_unit([1, 0, 0]), floor=0.8, nodes=20)
    assert among_lookalikes(g, z, ids, protos, 4, 0.05, look).best == NOT_HERE


def test_a_memory_change_makes_the_agent_rebuild_its_lookalike_space() -> None:
    from agent.core import Agent
    from agent.events import MemoryChanged, Reply

    agent = Agent(robot=object(), memory=None)
    agent._proto_cache = (("key",), "space")
    agent.bus.publish(Reply("hello"))
    assert agent._proto_cache is not None  # other events leave it
    # a forgotten object's ids may come back with the next teach: the key alone can't tell
    agent.bus.publish(MemoryChanged("forgot", 3, name="wallet"))
    assert agent._proto_cache is None


def test_the_lookalike_space_of_a_memory_with_nothing_taught_is_empty(tmp_path) -> None:
    from agent.core import Agent
    from memory import Memory

    with Memory.open(tmp_path / "memory") as mem:
        space = Agent(robot=object(), memory=mem)._lookalike_space()
    assert space.ids == [] and space.looks == {} and len(space.protos) == 0


def test_a_damaged_personal_model_falls_back_to_the_generic_one(tmp_path, caplog) -> None:
    """A checkpoint that cannot be loaded: one warning and the generic grounder, not a
    traceback on every turn (the memory is left as it is)."""
    from agent.core import Agent
    from memory import Memory

    generic = object()
    with Memory.open(tmp_path / "mem") as mem:
        mem.add_model("personal", b"not a checkpoint", "enc")
        agent = Agent(robot=object(), memory=mem, generic=generic)
        assert agent.grounder() is generic
        assert agent.grounder() is generic
        assert caplog.text.count("cannot be loaded") == 1
        assert len(mem.models("personal")) == 1
