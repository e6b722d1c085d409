"""Label propagation (skills/propagate.py): the vectorised version against the reference, and
the behaviour of Algorithm 1 on small graphs built so that each rule decides the outcome."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.propagation_scale import INVALID_SHARE, scale_benchmark, synthetic_graph
from skills.propagate import (
    PropagationConfig,
    PropagationResult,
    best_scores,
    propagate,
    propagate_reference,
    propagation_metrics,
    suggest_threshold,
)


def _unit(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, np.float64)
    return (x / np.linalg.norm(x, axis=-1, keepdims=True)).astype(np.float32)


def _angles(*degrees: float) -> np.ndarray:
    """Unit vectors in the plane: φ between two of them is the cosine of their angle."""
    r = np.radians(degrees)
    return np.stack([np.cos(r), np.sin(r)], axis=1).astype(np.float32)


def _seeded(n: int, seeds: dict[int, int], initial: tuple[int, ...] = ()):
    labels = np.full(n, -1)
    fixed = np.zeros(n, bool)
    for i, u in seeds.items():
        labels[i], fixed[i] = u, True
    init = np.zeros(n, bool)
    init[list(initial)] = True
    return labels, fixed, init


def _both(e, labels, fixed, initial=None, **cfg) -> tuple[PropagationResult, PropagationResult]:
    config = PropagationConfig(**cfg)
    return propagate_reference(e, labels, fixed, initial, config), propagate(
        e, labels, fixed, initial, config
    )


def _assert_same(ref: PropagationResult, vec: PropagationResult) -> None:
    np.testing.assert_array_equal(vec.labels, ref.labels)
    assert vec.changed == ref.changed and vec.iterations == ref.iterations
    np.testing.assert_array_equal(vec.propagated, ref.propagated)
    np.testing.assert_allclose(vec.confidence, ref.confidence, atol=1e-4, equal_nan=True)


def _random_graph(rng: np.random.Generator):
    n = int(rng.integers(5, 160))
    dim = int(rng.integers(2, 24))
    objects = int(rng.integers(1, 7))
    if rng.random() < 0.5:  # clusters around the objects
        centres = _unit(rng.standard_normal((objects + 2, dim)))
        e = _unit(centres[rng.integers(0, objects + 2, n)] + 0.5 * rng.standard_normal((n, dim)))
    else:
        e = _unit(rng.standard_normal((n, dim)))
    n_seed = int(rng.integers(1, max(2, n // 3)))
    seeds = rng.choice(n, n_seed, replace=False)
    labels, fixed, _ = _seeded(n, {int(i): int(k % objects) for k, i in enumerate(seeds)})
    initial = np.zeros(n, bool)
    if rng.random() < 0.6:
        initial[seeds[:objects]] = True
    return e, labels, fixed, initial


@pytest.mark.parametrize("seed", range(24))
def test_vectorised_equals_reference_on_random_graphs(seed: int) -> None:
    rng = np.random.default_rng(seed)
    e, labels, fixed, initial = _random_graph(rng)
    threshold = float(rng.uniform(-0.3, 0.8))
    chunk = int(rng.integers(1, 50))
    for init in (initial, None):
        _assert_same(*_both(e, labels, fixed, init, threshold=threshold, chunk_rows=chunk))


@pytest.mark.parametrize("seed", range(8))
def test_vectorised_equals_reference_with_exact_ties_and_boundary_scores(seed: int) -> None:
    """Nodes drawn from a handful of vectors: many exact ties, scores exactly at the threshold.
    float32 scoring alone gets some of these wrong; the error bound must send them to float64."""
    rng = np.random.default_rng(100 + seed)
    for _ in range(25):
        n, dim, objects = (
            int(rng.integers(10, 100)),
            int(rng.integers(2, 6)),
            int(rng.integers(1, 5)),
        )
        pool = rng.integers(-1, 2, size=(int(rng.integers(2, 7)), dim)).astype(np.float64)
        pool[np.all(pool == 0, axis=1), 0] = 1.0
        pool = _unit(pool)
        e = pool[rng.integers(0, len(pool), n)]
        seeds = rng.choice(n, min(n, 2 * objects), replace=False)
        labels, fixed, _ = _seeded(n, {int(i): k % objects for k, i in enumerate(seeds)})
        initial = np.zeros(n, bool)
        if rng.random() < 0.5:
            initial[seeds[:objects]] = True
        exact = [0.0, 0.5, 1 / 3, -0.5, float(pool[0].astype(np.float64) @ pool[1])]
        threshold = float(rng.choice(exact))
        _assert_same(*_both(e, labels, fixed, initial, threshold=threshold, chunk_rows=16))


@pytest.mark.parametrize("seed", range(3))
def test_vectorised_equals_reference_on_clustered_memory_graphs(seed: int) -> None:
    g = synthetic_graph(400, 6, 32, seed)
    calibrated = suggest_threshold(g.embeddings, g.labels, g.fixed, g.initial)
    for threshold in (calibrated - 0.1, calibrated + 0.1, calibrated):
        ref, vec = _both(g.embeddings, g.labels, g.fixed, g.initial, threshold=threshold)
        _assert_same(ref, vec)
    assert vec.propagated.sum() > 50  # the calibrated run labels the objects' appearances


@pytest.mark.parametrize("seed", range(16))
def test_vectorised_equals_reference_with_per_label_thresholds(seed: int) -> None:
    rng = np.random.default_rng(500 + seed)
    e, labels, fixed, initial = _random_graph(rng)
    n_labels = int(labels.max()) + 1
    bars = tuple(float(v) for v in rng.uniform(-0.3, 0.9, n_labels))
    threshold = float(rng.uniform(-0.5, 0.3))
    _assert_same(*_both(e, labels, fixed, initial, threshold=threshold, label_thresholds=bars))


@pytest.mark.parametrize("seed", range(6))
def test_per_label_thresholds_agree_on_exact_ties_and_boundary_scores(seed: int) -> None:
    rng = np.random.default_rng(700 + seed)
    for _ in range(25):
        n, dim, objects = int(rng.integers(10, 80)), int(rng.integers(2, 5)), 3
        pool = rng.integers(-1, 2, size=(5, dim)).astype(np.float64)
        pool[np.all(pool == 0, axis=1), 0] = 1.0
        pool = _unit(pool)
        e = pool[rng.integers(0, len(pool), n)]
        seeds = rng.choice(n, min(n, 2 * objects), replace=False)
        labels, fixed, _ = _seeded(n, {int(i): k % objects for k, i in enumerate(seeds)})
        exact = [0.0, 0.5, -0.5, float(pool[0].astype(np.float64) @ pool[1])]
        bars = tuple(float(rng.choice(exact)) for _ in range(objects))
        _assert_same(*_both(e, labels, fixed, None, threshold=-1.0, label_thresholds=bars,
                            chunk_rows=16))  # fmt: skip


def test_per_label_bars_on_near_ties_below_float32_precision() -> None:
    # Candidates whose scores for objects 0 and 1 differ by ~1e-8 .. 1e-6: more than score_tol,
    # within float32's error. Object 0's bar is high, object 1's low, so which of the two
    # wins decides whether the node is labelled at all: the vectorised float32 pass must send
    # these rows to float64 even when its own winner is below its bar.
    rng = np.random.default_rng(11)
    dim = 64
    a, b = _unit(rng.standard_normal(dim)), _unit(rng.standard_normal(dim))
    b = _unit(b - (b @ a) * a)  # orthogonal seeds
    mid = _unit(a + b).astype(np.float64)
    side = (a.astype(np.float64) - b) / np.sqrt(2.0)
    eps = rng.choice([-1.0, 1.0], 300) * 10.0 ** rng.uniform(-8.0, -6.0, 300)
    cand = _unit(mid[None] + eps[:, None] * side[None])
    e = np.concatenate([np.stack([a, b]), cand]).astype(np.float32)
    labels, fixed, _ = _seeded(len(e), {0: 0, 1: 1})
    ref, vec = _both(
        e, labels, fixed, threshold=0.1, label_thresholds=(0.99, 0.3), max_iterations=1
    )
    _assert_same(ref, vec)
    assert 0 < (ref.labels[2:] == 1).sum() < len(cand)  # both sides of the tie occur


def test_a_label_bar_rejects_its_own_candidates_only() -> None:
    # Seeds of objects 0 (0°) and 1 (90°); candidates at 10° (to object 0, S = cos 10°) and
    # 80° (to object 1, S = cos 10°). A bar of 0.99 on object 0 leaves its candidate
    # unlabelled — it does not go to object 1 instead — and object 1's is taken as before.
    e = _angles(0.0, 90.0, 10.0, 80.0)
    labels, fixed, _ = _seeded(4, {0: 0, 1: 1})
    for r in _both(e, labels, fixed, threshold=0.5, label_thresholds=(0.99, 0.5)):
        assert r.labels.tolist() == [0, 1, -1, 1]
    for r in _both(e, labels, fixed, threshold=0.5, label_thresholds=(0.5, 0.5)):
        assert r.labels.tolist() == [0, 1, 0, 1]
    with pytest.raises(ValueError, match="2 labels"):
        propagate(e, labels, fixed, None, PropagationConfig(label_thresholds=(0.5,)))
    with pytest.raises(ValueError, match="finite"):
        PropagationConfig(label_thresholds=(0.5, math.nan))


def test_an_exact_tie_goes_to_the_lower_object_index() -> None:
    # the candidate (index 2) lies exactly between the seeds of objects 0 and 1
    e = np.concatenate([_angles(0.0, 90.0), _angles(45.0)])
    for first, second in ((0, 1), (1, 0)):
        labels, fixed, _ = _seeded(3, {0: first, 1: second})
        for r in _both(e, labels, fixed, threshold=0.5):
            assert r.labels[2] == 0
            assert r.confidence[2] == pytest.approx(math.cos(math.radians(45.0)), abs=1e-6)


def _crossing_pair() -> np.ndarray:
    """Seeds of objects 0 (0°) and 1 (90°), candidates at 40° and 48°: the 48° node goes to
    object 1 on the seeds alone, to object 0 once it sees the 40° node labelled 0."""
    return _angles(0.0, 90.0, 40.0, 48.0)


def test_inplace_and_batch_order_differ_where_order_matters() -> None:
    labels, fixed, _ = _seeded(4, {0: 0, 1: 1})
    cfg = PropagationConfig(threshold=0.5)
    batch = propagate_reference(_crossing_pair(), labels, fixed, config=cfg, order="batch")
    inplace = propagate_reference(_crossing_pair(), labels, fixed, config=cfg, order="inplace")
    # in place: 40° -> 0, then 48° already sees it -> 0; the next pass changes nothing
    assert inplace.labels[2:].tolist() == [0, 0] and inplace.changed == (2, 0)
    # batch: both decide on the seeds (0, 1), then each sees the other and they swap every pass
    assert batch.labels[2:].tolist() == [0, 1] and batch.changed == (2, 2, 2)
    assert batch.order == "batch" and inplace.order == "inplace"
    # in place follows index order: visiting the 48° node first sends both to object 1
    swapped = _crossing_pair()[[0, 1, 3, 2]]
    first_48 = propagate_reference(swapped, labels, fixed, config=cfg, order="inplace")
    assert first_48.labels[2:].tolist() == [1, 1]
    _assert_same(batch, propagate(_crossing_pair(), labels, fixed, config=cfg))


def test_inplace_and_batch_order_agree_on_separated_clusters() -> None:
    rng = np.random.default_rng(5)
    centres = _unit(np.eye(4, 16))
    e = _unit(centres[rng.integers(0, 4, 120)] + 0.15 * rng.standard_normal((120, 16)))
    labels, fixed, _ = _seeded(124, {120 + u: u for u in range(4)})
    e = np.concatenate([e, centres])
    cfg = PropagationConfig(threshold=0.5)
    batch = propagate_reference(e, labels, fixed, config=cfg, order="batch")
    inplace = propagate_reference(e, labels, fixed, config=cfg, order="inplace")
    np.testing.assert_array_equal(batch.labels, inplace.labels)
    assert (batch.labels >= 0).all()


def test_fixed_labels_never_change() -> None:
    # node 2 is a correction: labelled object 1 but lying on object 0's seed; node 3 is a
    # person's "none of mine" (fixed, −1) right beside object 0
    e = _angles(0.0, 90.0, 1.0, 2.0, 5.0, 85.0)
    labels, fixed, _ = _seeded(6, {0: 0, 1: 1, 2: 1, 3: -1})
    for r in _both(e, labels, fixed, threshold=0.3):
        assert r.labels[:4].tolist() == [0, 1, 1, -1]
        assert np.isnan(r.confidence[:4]).all() and not r.propagated[:4].any()
        assert r.labels[5] == 1  # propagation still runs around them
    rng = np.random.default_rng(9)
    for _ in range(5):
        e, labels, fixed, initial = _random_graph(rng)
        for r in _both(e, labels, fixed, initial, threshold=-1.0):
            np.testing.assert_array_equal(r.labels[fixed], labels[fixed])


def test_the_taught_image_weight_changes_a_decision() -> None:
    # object 0: taught image at 10°, one view at 120°; object 1: one view at 60°; candidate 0°
    e = _angles(10.0, 120.0, 60.0, 0.0)
    labels, fixed, initial = _seeded(4, {0: 0, 1: 0, 2: 1}, initial=(0,))
    # ×11: (11 cos 10° + cos 120°) / 12 = 0.861 > cos 60°; unweighted: 0.242 < 0.5
    for r in _both(e, labels, fixed, initial, threshold=0.2):
        assert r.labels[3] == 0
        assert r.confidence[3] == pytest.approx((11 * math.cos(math.radians(10)) - 0.5) / 12)
    unweighted = _both(e, labels, fixed, initial, threshold=0.2, taught_weight=1.0)
    no_initial = _both(e, labels, fixed, None, threshold=0.2)
    for r in (*unweighted, *no_initial):
        assert r.labels[3] == 1


def test_a_threshold_above_every_similarity_propagates_nothing() -> None:
    rng = np.random.default_rng(3)
    e, labels, fixed, initial = _random_graph(rng)
    for r in _both(e, labels, fixed, initial, threshold=1.0):
        np.testing.assert_array_equal(r.labels, labels)
        assert not r.propagated.any() and r.changed == (0,)


def test_propagated_nodes_join_the_labelled_set_and_do_not_vote_for_themselves() -> None:
    # a chain 0°-30°-60°: the 60° node is reached only through the propagated 30° node
    e = _angles(0.0, 30.0, 60.0, *[180.0] * 7)
    labels, fixed, _ = _seeded(10, {0: 0})
    for r in _both(e, labels, fixed, threshold=0.6):
        assert r.labels[:3].tolist() == [0, 0, 0] and r.changed == (1, 1, 0)
    # a node left labelled 0 by an earlier run (not fixed) far from object 0: without its own
    # vote it scores cos 100° and loses the label; with it, it would score 0.41 > 0.2
    e = _angles(0.0, 100.0)
    labels = np.array([0, 0])
    for r in _both(e, labels, np.array([True, False]), threshold=0.2):
        assert r.labels[1] == -1 and r.changed == (1, 0)


def test_stopping_rule_fewer_than_ten_percent_changed() -> None:
    # one candidate near the seed, the rest far away: that one change is 1/n_free of O^R
    for n_free, passes in ((10, 2), (11, 1)):
        e = _angles(0.0, 10.0, *[180.0] * (n_free - 1))
        labels, fixed, _ = _seeded(n_free + 1, {0: 0})
        for r in _both(e, labels, fixed, threshold=0.5):
            # 1 of 10 is not fewer than 10 %: a second pass; 1 of 11 is: stop after one
            assert r.iterations == passes and r.changed[0] == 1 and r.n_free == n_free


def test_at_most_max_iterations_passes() -> None:
    labels, fixed, _ = _seeded(4, {0: 0, 1: 1})
    for r in _both(_crossing_pair(), labels, fixed, threshold=0.5):
        assert r.iterations == 3 and r.changed == (2, 2, 2)  # batch order oscillates
    for r in _both(_crossing_pair(), labels, fixed, threshold=0.5, max_iterations=5):
        assert r.iterations == 5


def test_chunk_size_does_not_change_the_result() -> None:
    g = synthetic_graph(700, 5, 24, 1)
    threshold = suggest_threshold(g.embeddings, g.labels, g.fixed, g.initial)
    runs = [
        propagate(
            g.embeddings, g.labels, g.fixed, g.initial, PropagationConfig(threshold, chunk_rows=c)
        )
        for c in (1, 7, 64, 100_000)
    ]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.labels, runs[0].labels)
        assert r.changed == runs[0].changed
        np.testing.assert_allclose(r.confidence, runs[0].confidence, atol=1e-5, equal_nan=True)
    assert runs[0].propagated.sum() > 100


def test_no_labels_and_no_candidates() -> None:
    e = _angles(0.0, 10.0)
    for r in _both(e, np.array([-1, -1]), np.zeros(2, bool)):
        assert r.labels.tolist() == [-1, -1] and r.changed == (0,)
    for r in _both(e, np.array([0, 1]), np.ones(2, bool)):
        assert r.iterations == 0 and r.labels.tolist() == [0, 1]


def test_inputs_are_checked_with_advice() -> None:
    e = _angles(0.0, 10.0)
    labels, fixed, _ = _seeded(2, {0: 0})
    with pytest.raises(ValueError, match="normalised"):
        propagate(2 * e, labels, fixed)
    with pytest.raises(ValueError, match="fixed"):
        propagate(e, labels, fixed, np.array([False, True]))
    with pytest.raises(ValueError, match="bool"):
        propagate(e, labels, fixed.astype(int))
    with pytest.raises(ValueError, match="taught_weight"):
        PropagationConfig(taught_weight=0.0)


def test_suggested_threshold_separates_object_appearances_from_the_rest() -> None:
    g = synthetic_graph(3000, 10, 64, 2)
    scores = best_scores(g.embeddings, g.labels, g.fixed, g.initial)
    threshold = suggest_threshold(g.embeddings, g.labels, g.fixed, g.initial)
    free = ~g.fixed
    objects, others = scores[free & (g.truth >= 0)], scores[free & (g.truth < 0)]
    assert np.median(others) < threshold < np.median(objects)
    assert np.isnan(scores[g.fixed]).all()
    r = propagate(g.embeddings, g.labels, g.fixed, g.initial, PropagationConfig(threshold))
    m = propagation_metrics(r.labels, g.truth, g.is_object_box, r.propagated, g.fixed)
    # far better than labelling at random: merged boxes (half a personal object) do get labels
    assert m.coverage_mean > 0.9 and m.accuracy > 0.6 and m.invalid_rate < INVALID_SHARE
    with pytest.raises(ValueError, match="distinct"):
        suggest_threshold(_angles(0.0, 0.0), np.array([0, -1]), np.array([True, False]))


def test_metrics_on_a_hand_made_example() -> None:
    #            0   1   2   3   4   5   6   7
    pred = [0, 1, 0, 0, 1, -1, 1, 0]
    true = [0, 1, 0, 1, 1, 1, -1, -1]
    valid = [True, True, True, True, True, True, True, False]
    fixed = [True, True, False, False, False, False, False, False]
    prop = [False, False, True, True, True, False, True, True]
    m = propagation_metrics(*(np.array(a) for a in (pred, true, valid, prop, fixed)))
    # propagated: 2 (right), 3 (wrong object), 4 (right), 6 (not an object of hers), 7 (box
    # of background): 2 of 5 right; 1 of 5 on an invalid box
    assert m.accuracy == pytest.approx(2 / 5) and m.invalid_rate == pytest.approx(1 / 5)
    # object 0 among candidates: node 2 (found); object 1: nodes 3, 4, 5 (only 4 found)
    assert m.coverage == pytest.approx({0: 1.0, 1: 1 / 3})
    assert m.coverage_mean == pytest.approx(2 / 3) and m.n_propagated == 5
    assert set(m.flat()) == {"accuracy", "coverage_mean", "invalid_rate", "n_propagated"}
    nothing = [False] * 8
    none = propagation_metrics(*(np.array(a) for a in (pred, true, valid, nothing, fixed)))
    assert math.isnan(none.accuracy) and none.n_propagated == 0


def test_scale_benchmark_runs_small() -> None:
    out = scale_benchmark(sizes=(700, 1200), objects=5, dim=16, seed=0, reference_dim=32)
    ref = out["reference"]
    assert ref["labels_agree"] and ref["speedup"] > 1.0 and 0.0 <= ref["inplace_disagreement"] <= 1
    size = out["sizes"][1200]
    assert size["dim"] == 16 and size["time_s"]["min"] <= size["time_s"]["median"]
    assert size["peak_rss_mb"] > size["input_mb"] > 0 and size["n_propagated"] > 0
