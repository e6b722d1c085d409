"""`pga bench grasp` scores a pick on the target's own proposal, never a neighbour's."""

from __future__ import annotations

from types import SimpleNamespace

from benchmarks.grasp import own_proposal


def test_a_neighbours_box_that_the_target_overlaps_is_not_the_targets() -> None:
    # A toothbrush lying against a glasses case: the case's proposal overlaps the toothbrush's
    # true box (IoU ~0.45) but it is the case's box; the toothbrush's own, smaller proposal
    # is the one to pick.
    truth = [
        {"name": "toothbrush", "box": [169, 202, 272, 268]},
        {"name": "glasses_case", "box": [171, 221, 260, 295]},
        {"name": "hidden"},  # no box: not in view
    ]
    case = SimpleNamespace(box=(171, 221, 260, 295))
    brush = SimpleNamespace(box=(200, 202, 272, 230))
    got_iou, got = own_proposal([case, brush], truth, "toothbrush")
    assert got is brush and 0.2 < got_iou < 0.5
    # With only the case's proposal, the toothbrush has none.
    assert own_proposal([case], truth, "toothbrush") == (0.0, None)
    assert own_proposal([case], truth, "glasses_case")[1] is case
