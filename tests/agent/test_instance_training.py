"""Training the instance encoder: batches drawn by look-alike group (`agent.instance`)."""

from __future__ import annotations

import numpy as np

from agent.instance import batch_classes


def test_a_batch_takes_whole_lookalike_groups() -> None:
    # 40 classes: eight groups of four look-alikes, then eight objects without any
    class_group = np.array([c // 4 for c in range(32)] + list(range(8, 16)))
    rng = np.random.default_rng(0)
    for _ in range(50):
        chosen = batch_classes(class_group, 12, rng)
        assert len(chosen) == len(set(chosen.tolist())) == 12
        groups = np.unique(class_group[chosen])
        whole = [
            int((class_group[chosen] == g).sum()) == int((class_group == g).sum()) for g in groups
        ]
        assert sum(not w for w in whole) <= 1  # every group but the last one taken is whole


def test_batches_repeat_with_the_seed_and_vary_without() -> None:
    class_group = np.repeat(np.arange(10), 3)
    a = [batch_classes(class_group, 6, np.random.default_rng(1)).tolist() for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(1)
    draws = {tuple(sorted(batch_classes(class_group, 6, rng).tolist())) for _ in range(20)}
    assert len(draws) > 5
