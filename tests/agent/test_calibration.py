"""The propagation threshold from a memory's own runner-up scores (no truth)."""

from __future__ import annotations

import numpy as np

from agent.learning import PASSES, propagate_labels
from memory import Memory


def _near(rng: np.random.Generator, axis: np.ndarray, cos: float) -> np.ndarray:
    """A unit vector at cosine `cos` (± a little) to the unit `axis`."""
    other = rng.normal(size=axis.shape)
    other -= (other @ axis) * axis
    other /= np.linalg.norm(other)
    c = cos + rng.uniform(-0.02, 0.02)
    return c * axis + np.sqrt(1 - c * c) * other


def test_look_alikes_beside_the_object_set_the_threshold(tmp_path) -> None:
    from tests.memory.conftest import make_png

    rng = np.random.default_rng(0)
    dim = 16
    me = np.eye(dim)[0]
    with Memory.open(tmp_path / "m") as mem:
        owner = mem.ensure_user("Alex")
        obj = mem.add_object(owner.id, "mug")
        img = mem.add_image("taught", make_png(), 16, 12, object_id=obj.id)
        mem.add_nodes(img.id, [[0, 0, 4, 4]], me[None].astype(np.float32), "e",
                      labels=[obj.id], source="taught", is_initial=[True])  # fmt: skip
        truth = [-1]
        for i in range(60):
            vecs, who = [], []
            if i < 15:  # the mug, with its look-alike beside it
                vecs += [_near(rng, me, 0.93), _near(rng, me, 0.75)]
                who += [obj.id, -1]
            elif i < 40:  # only the look-alike
                vecs.append(_near(rng, me, 0.75))
                who.append(-1)
            vecs += [_near(rng, me, 0.0) for _ in range(2)]  # other things
            who += [-1, -1]
            im = mem.add_image("reminiscence", make_png(), 16, 12, scene=f"h/sparse/{i}")
            boxes = [[k, 0, k + 2, 2] for k in range(len(vecs))]
            mem.add_nodes(im.id, boxes, np.array(vecs, np.float32), "e")
            truth += who
        table = mem.node_table(encoder_id="e")
    res = propagate_labels(table, table.embeddings(), None, views=True, calibrate=True)
    truth = np.array(truth)
    prop = res.sources == "propagated"
    bar = res.thresholds[obj.id]
    assert 0.76 < bar < 0.93, bar  # above the look-alikes, below the mug
    # the mug found in (nearly) every picture of it; of the 25 pictures with only its
    # look-alike, only one whose look-alike beats every look-alike seen beside the mug
    assert (truth[prop] == obj.id).sum() >= 13
    assert (truth[prop] != obj.id).sum() <= 2
    assert res.iterations <= PASSES
    # The look-alikes that beat the runner-ups' 95 % quantile but not their highest are the
    # *likely* ones (fine-tuning weighs them little); never a labelled node, never in a
    # picture where the mug was found for sure.
    likely = np.flatnonzero(res.likely == obj.id)
    assert len(likely) >= 1 and (res.labels[likely] == -1).all()
    sure_images = set(table.image_ids[prop].tolist())
    assert not sure_images & set(table.image_ids[likely].tolist())


def test_each_object_gets_the_highest_score_its_runner_ups_reach() -> None:
    # Two objects: in every image a node close to each of them. The runner-up to object 0
    # scores 0.5 in every image, the runner-up to object 1 scores 0.2 (one shared threshold
    # would let object 1's look-alikes in at 0.2, or cost object 0 its appearances at 0.5).
    from agent.learning import calibrated_thresholds
    from skills.propagate import PropagationConfig

    e0, e1 = np.eye(3)[0], np.eye(3)[1]
    a = np.array([0.9, 0.2, np.sqrt(1 - 0.81 - 0.04)])  # like object 0
    b = np.array([0.5, 0.8, np.sqrt(1 - 0.25 - 0.64)])  # like object 1
    n_images = 6
    emb = np.array([e0, e1] + [v for _ in range(n_images) for v in (a, b)], dtype=np.float32)
    labels = np.array([0, 1] + [-1] * (2 * n_images))
    fixed = labels >= 0
    image_ids = np.array([100, 101] + [i for i in range(n_images) for _ in (a, b)])
    config = PropagationConfig(threshold=0.99)
    bars = calibrated_thresholds(emb, labels, fixed, fixed, image_ids, config)
    np.testing.assert_allclose(bars, [0.5, 0.2], atol=1e-6)
    # An object seen in too few images keeps the configured threshold.
    few = calibrated_thresholds(emb[:8], labels[:8], fixed[:8], fixed[:8], image_ids[:8], config)
    np.testing.assert_allclose(few, [0.99, 0.99])


def test_a_propagated_box_far_bigger_than_the_object_is_dropped() -> None:
    # Ten propagated boxes of one object, ~40 x 60 px (perspective: ±15 %), and one that
    # merged it with a neighbour (90 x 60 px): only the merged one loses its label. A fixed
    # node (a close-up view, much bigger) neither counts nor is dropped.
    from agent.learning import drop_oversized

    sizes = [(40, 60), (44, 66), (36, 54), (40, 62), (42, 58), (38, 60), (40, 60), (46, 64),
             (34, 52), (40, 60), (90, 60), (300, 280)]  # fmt: skip
    boxes = np.array([[0, 0, w, h] for w, h in sizes], np.float64)
    labels = np.zeros(len(sizes), np.int64)
    fixed = np.zeros(len(sizes), bool)
    fixed[-1] = True
    out = drop_oversized(labels, boxes, fixed)
    assert out.tolist() == [0] * 10 + [-1, 0]
    # With too few propagated boxes to know the object's size, nothing is judged.
    few = drop_oversized(labels[-4:], boxes[-4:], fixed[-4:])
    assert few.tolist() == [0, 0, 0, 0]
