"""Aligned embedding files (schema v2): a second encoder's vectors of the same nodes."""

from __future__ import annotations

import numpy as np
import pytest

from memory import Memory


def _unit(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    x = rng.normal(size=(n, d)).astype(np.float32)
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def _image(mem: Memory, png) -> int:
    return mem.add_image("reminiscence", png(), 16, 12, scene="t/sparse/0").id


BOXES = [[0, 0, 4, 4], [5, 5, 9, 9], [2, 3, 8, 10]]


def test_nodes_keep_their_aligned_vectors_row_for_row(mem: Memory, png, rng) -> None:
    main, side = _unit(rng, 3, 8), _unit(rng, 3, 5)
    img = _image(mem, png)
    mem.add_nodes(img, BOXES, main, "enc/v1", aligned={"side/v1": side})
    other = mem.add_nodes(_image(mem, png), BOXES[:2], main[:2], "enc/v1")  # none aligned
    table = mem.node_table(encoder_id="enc/v1", aligned="side/v1")
    assert table.aligned_embeddings() is None  # one image lacks them
    ((emb_id, image_id, boxes),) = mem.missing_aligned("side/v1")
    assert image_id != img and np.array_equal(boxes, np.array(BOXES[:2], float))
    mem.add_aligned(emb_id, side[:2] * 0.5, "side/v1")
    got = mem.node_table(encoder_id="enc/v1", aligned="side/v1").aligned_embeddings()
    assert np.allclose(got, np.vstack([side, side[:2] * 0.5]))
    assert np.allclose(mem.node_table(encoder_id="enc/v1").embeddings()[:3], main)
    assert mem.check() == []
    assert len(other) == 2
    # Replacing keeps one aligned file per encoder; the old file is gone after the commit.
    before = {p for p, _ in mem._blobs.files()}
    mem.add_aligned(emb_id, side[:2], "side/v1")
    after = {p for p, _ in mem._blobs.files()}
    assert len(after) == len(before) and after != before
    assert mem.check() == []


def test_deleting_the_image_deletes_its_aligned_files(mem: Memory, png, rng) -> None:
    img = _image(mem, png)
    mem.add_nodes(img, BOXES, _unit(rng, 3, 8), "enc/v1", aligned={"side/v1": _unit(rng, 3, 5)})
    files = {p for p, _ in mem._blobs.files()}
    assert sum("embeddings" in p for p in files) == 2
    mem.delete_image(img)
    assert not any("embeddings" in p for p, _ in mem._blobs.files())
    assert mem._conn.execute("SELECT count(*) FROM embeddings").fetchone()[0] == 0
    assert mem.check() == []


def test_bad_aligned_vectors_change_nothing(mem: Memory, png, rng) -> None:
    img = _image(mem, png)
    with pytest.raises(ValueError):
        mem.add_nodes(img, BOXES, _unit(rng, 3, 8), "enc/v1", aligned={"side/v1": _unit(rng, 2, 5)})
    with pytest.raises(ValueError, match="another encoder"):
        mem.add_nodes(img, BOXES, _unit(rng, 3, 8), "enc/v1", aligned={"enc/v1": _unit(rng, 3, 5)})
    assert len(mem.node_table()) == 0
    mem.add_nodes(img, BOXES, _unit(rng, 3, 8), "enc/v1")
    ((emb_id, _, _),) = mem.missing_aligned("side/v1")
    with pytest.raises(ValueError):
        mem.add_aligned(emb_id, np.full((3, 5), np.nan, np.float32), "side/v1")
    with pytest.raises(ValueError):
        mem.add_aligned(emb_id, _unit(rng, 4, 5), "side/v1")
    assert mem.missing_aligned("side/v1") != []
    assert mem.check() == []
