"""The wrong answers personal fine-tuning shows beside a view: surely not the object."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from agent.personal import surely_not


def test_only_nodes_that_are_surely_another_thing_are_wrong_answers() -> None:
    # image 1: object 7 (taught) and a cup beside it; image 2: object 7's view;
    # image 3: unlabelled nodes (one may be object 7 itself, unfound) and object 8;
    # image 4: a node a person said is none of theirs.
    table = SimpleNamespace(image_ids=np.array([1, 1, 2, 3, 3, 3, 4]))
    labels = np.array([7, -1, 7, -1, -1, 8, -1])
    sources = np.array(["taught", "", "view", "", "", "propagated", "corrected"])
    got = surely_not(table, labels, sources, 7)
    assert got.tolist() == [False, True, False, False, False, True, True]
    # for object 8 the other proposals of image 3 are surely not it; object 7's nodes too
    got8 = surely_not(table, labels, sources, 8)
    assert got8.tolist() == [True, False, True, True, True, False, True]
