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
    assert 0.76 < res.threshold < 0.93, res.threshold  # above the look-alikes, below the mug
    # the mug found in (nearly) every picture of it; of the 25 pictures with only its
    # look-alike, only the few whose look-alike scores in the runner-ups' top 5 % are taken
    assert (truth[prop] == obj.id).sum() >= 13
    assert (truth[prop] != obj.id).sum() <= 6
    assert res.iterations <= PASSES


def test_with_an_even_number_of_objects_the_higher_middle_cut_is_the_threshold() -> None:
    # Two objects: in every image a node close to each of them. The runner-up to object 0
    # scores 0.5 in every image, the runner-up to object 1 scores 0.2. The mean of the two
    # middle cuts (0.35) is a score no runner-up reaches; the threshold is the higher one.
    from agent.learning import calibrated_threshold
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
    t = calibrated_threshold(emb, labels, fixed, fixed, image_ids, config)
    assert abs(t - 0.5) < 1e-6, t
