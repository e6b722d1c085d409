"""The instance head's pieces that need no training data."""

from __future__ import annotations

import numpy as np

from agent.head import penalise_lookalikes, project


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
