"""The grounding model on toy data: Eq. 3, learning, 'not here', fine-tuning, persistence."""

from __future__ import annotations

import numpy as np
import pytest

from skills.ground import (
    GEOMETRY_DIM,
    NOT_HERE,
    FrameInput,
    Grounder,
    GrounderConfig,
    TrainConfig,
    TrainExample,
    eq3_loss,
    geometry_features,
)

DV, DT = 32, 16


def _unit(x: np.ndarray) -> np.ndarray:
    return (x / np.linalg.norm(x, axis=-1, keepdims=True)).astype(np.float32)


@pytest.fixture(scope="module")
def toy():
    """6 object kinds with a visual prototype each and a text prototype each."""
    rng = np.random.default_rng(0)
    vis, txt = _unit(rng.normal(size=(6, DV))), _unit(rng.normal(size=(6, DT)))

    def frame(kinds, rng):
        v = _unit(vis[kinds] + 0.15 * rng.normal(size=(len(kinds), DV)))
        g = rng.normal(scale=0.3, size=(len(kinds), GEOMETRY_DIM)).astype(np.float32)
        return FrameInput(v, g)

    def examples(n, rng, absent=0.15):
        out = []
        for _ in range(n):
            kinds = rng.choice(6, size=rng.integers(2, 6), replace=False)
            f = frame(kinds, rng)
            if rng.random() < absent:
                missing = next(k for k in range(6) if k not in kinds)
                out.append(TrainExample(f, txt[missing], NOT_HERE))
            else:
                i = int(rng.integers(len(kinds)))
                out.append(TrainExample(f, txt[kinds[i]], i))
        return out

    return vis, txt, frame, examples


def test_eq3_is_the_negative_log_likelihood_of_the_right_box() -> None:
    import torch

    logits = torch.tensor([[2.0, 0.0, -1.0, 0.5]])  # 3 proposals + "not here"
    loss = eq3_loss(logits, torch.tensor([0]))
    p = torch.softmax(logits, dim=1)[0, 0]
    assert float(loss) == pytest.approx(-float(torch.log(p)), rel=1e-6)
    w = torch.tensor([1.0, 3.0])
    two = torch.tensor([[2.0, 0.0, -1.0, 0.5], [0.0, 1.0, 0.0, 0.0]])
    expected = (1 * -torch.log_softmax(two, 1)[0, 0] + 3 * -torch.log_softmax(two, 1)[1, 3]) / 4
    assert float(eq3_loss(two, torch.tensor([0, 3]), w)) == pytest.approx(float(expected))


def test_a_model_trained_on_a_tiny_set_grounds_it(toy) -> None:
    _, _, _, examples = toy
    rng = np.random.default_rng(1)
    train, test = examples(400, rng), examples(100, rng)
    g = Grounder(GrounderConfig(visual_dim=DV, text_dim=DT))
    losses = g.fit(train, TrainConfig(epochs=25, batch_size=32, lr=3e-3))
    assert losses[-1] < losses[0] * 0.3
    g.threshold = 0.3
    right = sum(g.ground(e.frame, e.text).best == e.target for e in test)
    assert right / len(test) > 0.9


def test_absent_object_returns_not_here(toy) -> None:
    _, txt, frame, examples = toy
    g = Grounder(GrounderConfig(visual_dim=DV, text_dim=DT))
    g.fit(examples(500, np.random.default_rng(2), absent=0.3), TrainConfig(epochs=25, lr=3e-3))
    f = frame(np.array([0, 1, 2]), np.random.default_rng(3))
    assert g.ground(f, txt[5]).best == NOT_HERE
    assert g.ground(f, txt[1]).best == 1


def test_fine_tuning_on_a_new_name_keeps_the_old_ones(toy) -> None:
    _vis, _txt, frame, examples = toy
    rng = np.random.default_rng(4)
    g = Grounder(GrounderConfig(visual_dim=DV, text_dim=DT))
    g.fit(examples(500, rng), TrainConfig(epochs=25, lr=3e-3))
    g.threshold = 0.3
    # A personal name for kind 0 (a new text vector), learned from a few examples.
    name = _unit(rng.normal(size=DT))
    personal = []
    for _ in range(40):
        kinds = rng.choice(np.arange(1, 6), size=3, replace=False)
        kinds = np.concatenate([[0], kinds])
        perm = rng.permutation(4)
        personal.append(
            TrainExample(frame(kinds[perm], rng), name, int(np.argwhere(perm == 0)[0, 0]))
        )
    before = [e for e in examples(100, np.random.default_rng(5)) if e.target != NOT_HERE]
    acc_before = np.mean([g.ground(e.frame, e.text).best == e.target for e in before])
    tuned = g.copy()
    tuned.fit(personal + examples(80, rng), TrainConfig(epochs=15, lr=1e-3, anchor=1e-3))
    f = frame(np.array([3, 0, 2]), rng)
    assert tuned.ground(f, name).best == 1
    acc_after = np.mean([tuned.ground(e.frame, e.text).best == e.target for e in before])
    assert acc_after >= acc_before - 0.05


def test_save_and_load_give_the_same_answers(toy) -> None:
    _, txt, frame, examples = toy
    g = Grounder(GrounderConfig(visual_dim=DV, text_dim=DT), threshold=0.4)
    g.fit(examples(100, np.random.default_rng(6)), TrainConfig(epochs=3))
    h = Grounder.from_bytes(g.to_bytes())
    f = frame(np.array([1, 2]), np.random.default_rng(7))
    np.testing.assert_allclose(g.probabilities(f, txt[1]), h.probabilities(f, txt[1]), atol=1e-6)
    assert h.threshold == 0.4


def test_geometry_features_rank_left_and_front() -> None:
    boxes = np.array([[10, 10, 50, 50], [300, 200, 360, 280]])
    cents = np.array([[0.30, 0.20, 0.05], [0.45, -0.10, 0.05]])
    rgb = np.zeros((480, 640, 3), dtype=np.uint8)
    rgb[10:50, 10:50] = (200, 30, 30)
    f = geometry_features(boxes, (640, 480), cents, np.array([0.1, 0.05]), rgb)
    assert f.shape == (2, GEOMETRY_DIM)
    assert f[0, 8] < f[1, 8], "object 0 (y = +0.2) is to the left in the camera's view"
    assert f[0, 9] < f[1, 9], "object 0 (x = 0.30) is in front of object 1 (x = 0.45)"
    assert f[0, 14] > 0.5, "the red box is saturated"
