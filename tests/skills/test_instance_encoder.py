"""The instance encoder (`skills.encoders.instance`) and its use by the memory and propagation."""

from __future__ import annotations

import numpy as np
import pytest

from skills.encoders.exceptions import EncoderInputError
from skills.encoders.instance import (
    DIM,
    WEIGHTS_PATH,
    instance_space,
    letterbox,
    shared_instance_encoder,
)

pytestmark = pytest.mark.skipif(not WEIGHTS_PATH.exists(), reason="no instance weights")


@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    rng = np.random.default_rng(3)
    img = np.full((120, 160, 3), 180, np.uint8)
    img[20:60, 30:60] = (220, 40, 40)  # a red block
    img[30:50, 90:140] = (40, 60, 200)  # a blue one
    img[70:110, 40:80] = rng.integers(0, 255, (40, 40, 3), dtype=np.uint8)
    return img


BOXES = np.array([[30, 20, 60, 60], [90, 30, 140, 50], [40, 70, 80, 110]], float)


def test_embeddings_are_unit_deterministic_and_batch_free(scene) -> None:
    enc = shared_instance_encoder()
    assert enc is not None and enc.dim == DIM and enc.encoder_id.startswith("instance-cnn64/")
    z = enc.embed(scene, BOXES)
    assert z.shape == (3, DIM) and z.dtype == np.float32
    assert np.allclose(np.linalg.norm(z, axis=1), 1.0, atol=1e-5)
    assert np.array_equal(z, enc.embed(scene, BOXES))
    single = np.vstack([enc.embed(scene, BOXES[i : i + 1]) for i in range(3)])
    assert np.allclose(single, z, atol=1e-5)
    assert enc.embed(scene, np.zeros((0, 4))).shape == (0, DIM)
    # different objects are not the same vector; a 1-px shift barely moves one
    assert float(z[0] @ z[1]) < 0.99
    assert float(enc.embed(scene, BOXES[:1] + 1)[0] @ z[0]) > 0.9


def test_bad_input_is_refused(scene) -> None:
    enc = shared_instance_encoder()
    with pytest.raises(EncoderInputError):
        enc.embed(scene.astype(np.float32), BOXES)
    with pytest.raises(EncoderInputError):
        enc.embed(scene, [[10, 10, 5, 5]])
    with pytest.raises(EncoderInputError):
        enc.embed(scene, [[np.nan, 0, 4, 4]])


def test_the_crop_is_a_square_around_the_box(scene) -> None:
    crop = letterbox(scene, [90, 30, 140, 50])  # wide: the square takes in what is around it
    assert crop.shape == (72, 72, 3)
    assert tuple(crop[36, 36]) == (40, 60, 200) and tuple(crop[2, 36]) == (180, 180, 180)
    edge = letterbox(scene, [30, 0, 70, 10])  # the square leaves the image at the top
    assert tuple(edge[2, 36]) == (124, 116, 104)


def test_instance_space_is_unit_and_falls_back() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 6)).astype(np.float32)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = rng.normal(size=(5, 4)).astype(np.float32)
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    z = instance_space(a, b)
    assert z.shape == (5, 10) and np.allclose(np.linalg.norm(z, axis=1), 1.0, atol=1e-6)
    assert np.allclose(z @ z.T, (a @ a.T + b @ b.T) / 2, atol=1e-6)
    assert instance_space(a, None) is not None and instance_space(a, None).shape == (5, 6)


def test_an_older_memory_gains_instance_vectors_once(tmp_path, scene) -> None:
    from agent.learning import encode_png, ensure_instance_vectors, learning_table
    from memory import Memory

    enc = shared_instance_encoder()
    with Memory.open(tmp_path / "m") as mem:
        img = mem.add_image("reminiscence", encode_png(scene), 160, 120, scene="h/sparse/0")
        emb = np.eye(3, 8, dtype=np.float32)
        mem.add_nodes(img.id, BOXES, emb, "enc/v1")  # as a memory made before the encoder
        assert mem.node_table(aligned=enc.encoder_id).aligned_embeddings() is None
        assert ensure_instance_vectors(mem) == 1
        assert ensure_instance_vectors(mem) == 0  # idempotent
        table = learning_table(mem, "enc/v1")
        got = table.aligned_embeddings()
        assert got is not None and np.allclose(got, enc.embed(scene, BOXES), atol=1e-5)
        assert mem.check() == []
