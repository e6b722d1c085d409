"""Images and object nodes: storing, reading back as arrays, labelling in bulk."""

from __future__ import annotations

import numpy as np
import pytest

from memory import Memory, UnknownRecordError


def test_image_bytes_round_trip_and_are_checked(mem: Memory, png) -> None:
    data = png(20, 10, 3)
    image = mem.add_image("reminiscence", data, 20, 10, scene="demo/cluttered/17", meta={"seed": 3})
    assert mem.image_bytes(image.id) == data
    assert image.path.startswith("blobs/images/") and image.path.endswith(".png")
    assert mem.has_scene("demo/cluttered/17") and mem.has_scene("demo/cluttered/17", "reminiscence")
    assert not mem.has_scene("demo/cluttered/17", "fetch") and not mem.has_scene("demo/x")
    assert mem.images("reminiscence") == [image] and mem.images("view") == []
    assert mem.images(scene="demo/cluttered/17")[0].meta == {"seed": 3}
    jpeg = b"\xff\xd8\xff\xe0" + b"0" * 20
    assert mem.add_image("fetch", jpeg, 4, 4).path.endswith(".jpg")
    with pytest.raises(ValueError, match="PNG is 20×10"):
        mem.add_image("view", data, 10, 20)
    with pytest.raises(ValueError, match="PNG or JPEG"):
        mem.add_image("view", b"raw pixels", 2, 2)
    with pytest.raises(ValueError, match="taught, view, reminiscence, fetch"):
        mem.add_image("selfie", data, 20, 10)
    with pytest.raises(ValueError, match="JSON"):
        mem.add_image("view", data, 20, 10, meta={"x": float("nan")})
    with pytest.raises(UnknownRecordError):
        mem.add_image("view", data, 20, 10, object_id=42)
    assert len(mem.images()) == 2
    assert len(list(mem._blobs.files())) == 2  # refused images left no file behind


def test_node_table_and_embeddings_round_trip_exactly(mem: Memory, png, rng) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet")
    taught = mem.add_image("taught", png(), 16, 12, object_id=wallet.id)
    scene = mem.add_image("reminiscence", png(), 16, 12)
    e1 = rng.standard_normal((3, 384)).astype(np.float32)
    e2 = rng.standard_normal((5, 384)).astype(np.float32)
    b1 = rng.uniform(0, 5, (3, 4)) + [0, 0, 5, 5]
    b2 = rng.uniform(0, 5, (5, 4)).astype(np.float32) + np.float32([0, 0, 5, 5])
    ids1 = mem.add_nodes(
        taught.id,
        b1,
        e1,
        "dino",
        labels=[wallet.id, -1, None],
        source="taught",
        confidence=[0.25, None, None],
        is_initial=[True, False, False],
    )
    ids2 = mem.add_nodes(scene.id, b2, e2, "dino")
    other = mem.add_nodes(scene.id, b2[:1], e2[:1, :16].copy(), "clip")

    table = mem.node_table(encoder_id="dino")
    assert len(table) == 8 and table.ids.tolist() == ids1 + ids2
    assert table.image_ids.tolist() == [taught.id] * 3 + [scene.id] * 5
    assert table.image_kinds.tolist() == ["taught"] * 3 + ["reminiscence"] * 5
    np.testing.assert_array_equal(table.boxes, np.vstack([b1, b2.astype(np.float64)]))
    assert table.labels.tolist() == [wallet.id] + [-1] * 7
    assert table.sources.tolist() == ["taught"] + [""] * 7
    np.testing.assert_array_equal(table.confidences, [0.25] + [np.nan] * 7)
    assert table.is_initial.tolist() == [True] + [False] * 7
    emb = table.embeddings()
    assert emb.dtype == np.float32 and emb.shape == (8, 384)
    np.testing.assert_array_equal(emb, np.vstack([e1, e2]))

    one_file = mem.node_table(kind="taught")
    mapped = one_file.embeddings()
    assert isinstance(mapped, np.memmap) and not mapped.flags.writeable
    np.testing.assert_array_equal(mapped, e1)
    np.testing.assert_array_equal(mem.node_table(encoder_id="clip").embeddings(), e2[:1, :16])
    assert mem.node_table(encoder_id="clip").ids.tolist() == other
    assert len(mem.node_table(kind="fetch")) == 0
    assert mem.node_table(kind="fetch").embeddings().shape == (0, 0)
    with pytest.raises(Exception, match="select one encoder"):
        mem.node_table().embeddings()


def test_add_nodes_validates_before_writing(mem: Memory, png) -> None:
    image = mem.add_image("view", png(), 16, 12)
    ok = np.ones((2, 4), np.float32)
    with pytest.raises(TypeError, match="float32"):
        mem.add_nodes(image.id, [[0, 0, 1, 1]] * 2, np.ones((2, 4)), "e")
    with pytest.raises(ValueError, match="x2 >= x1"):
        mem.add_nodes(image.id, [[2, 0, 1, 1]] * 2, ok, "e")
    with pytest.raises(ValueError, match=r"\(2, D\)"):
        mem.add_nodes(image.id, [[0, 0, 1, 1]] * 2, ok[:1], "e")
    with pytest.raises(ValueError, match="finite"):
        mem.add_nodes(image.id, [[0, 0, 1, 1]] * 2, ok * np.float32("nan"), "e")
    with pytest.raises(ValueError, match="need a source"):
        mem.add_nodes(image.id, [[0, 0, 1, 1]] * 2, ok, "e", labels=[None, 1])
    with pytest.raises(UnknownRecordError, match="do not exist"):
        mem.add_nodes(image.id, [[0, 0, 1, 1]] * 2, ok, "e", labels=[None, 7], source="view")
    with pytest.raises(UnknownRecordError):
        mem.add_nodes(999, [[0, 0, 1, 1]] * 2, ok, "e")
    assert len(mem.node_table()) == 0
    assert [rel for rel, _ in mem._blobs.files()] == [image.path]
    assert mem.add_nodes(image.id, np.zeros((0, 4)), np.zeros((0, 4), np.float32), "e") == []


def test_set_labels_on_100k_nodes_in_one_transaction(mem: Memory, png) -> None:
    anna = mem.ensure_user("Anna")
    wallet, keys = mem.add_object(anna.id, "wallet"), mem.add_object(anna.id, "keys")
    image = mem.add_image("reminiscence", png(), 16, 12)
    n = 100_000
    ids = mem.add_nodes(image.id, np.zeros((n, 4)), np.zeros((n, 2), np.float32), "enc")
    labels = np.where(np.arange(n) % 2 == 0, wallet.id, keys.id)
    conf = np.linspace(0, 1, n)
    changes_before = mem._conn.total_changes
    assert mem.set_labels(ids, labels, "propagated", conf) == n
    table = mem.node_table()
    np.testing.assert_array_equal(table.labels, labels)
    np.testing.assert_array_equal(table.confidences, conf)
    assert set(table.sources.tolist()) == {"propagated"}
    assert mem._conn.total_changes - changes_before == n
    assert mem.stats().labelled_nodes["propagated"] == n
    assert mem.clear_labels(source="propagated", object_id=keys.id) == n // 2
    assert mem.clear_labels(source="propagated") == n // 2
    assert (mem.node_table().labels == -1).all()


def test_set_labels_changes_nothing_when_an_id_is_unknown(mem: Memory, png) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet")
    image = mem.add_image("reminiscence", png(), 16, 12)
    ids = mem.add_nodes(image.id, np.zeros((3, 4)), np.zeros((3, 2), np.float32), "enc")
    with pytest.raises(UnknownRecordError, match=r"\[12345\]"):
        mem.set_labels([*ids, 12345], [wallet.id] * 4, "propagated", 0.5)
    with pytest.raises(UnknownRecordError, match="do not exist"):
        mem.set_labels(ids, [wallet.id, 99, None], "corrected")
    with pytest.raises(ValueError, match="repeat"):
        mem.set_labels([ids[0], ids[0]], [wallet.id] * 2, "corrected")
    assert (mem.node_table().labels == -1).all()


def test_propagation_does_not_overwrite_what_a_person_said(mem: Memory, png) -> None:
    anna = mem.ensure_user("Anna")
    wallet, keys = mem.add_object(anna.id, "wallet"), mem.add_object(anna.id, "keys")
    image = mem.add_image("reminiscence", png(), 16, 12)
    ids = mem.add_nodes(image.id, np.zeros((3, 4)), np.zeros((3, 2), np.float32), "enc")
    mem.set_labels(ids[:1], [wallet.id], "corrected", 1.0)
    mem.set_labels(ids[1:2], [wallet.id], "propagated", 0.6)
    assert mem.set_labels(ids, [keys.id] * 3, "propagated", 0.9) == 2
    table = mem.node_table()
    assert table.labels.tolist() == [wallet.id, keys.id, keys.id]
    assert table.sources.tolist() == ["corrected", "propagated", "propagated"]
    assert table.fixed.tolist() == [True, False, False]
    assert mem.set_labels(ids[:1], [None], "corrected") == 1  # "no, that's none of mine"
    table = mem.node_table()
    assert (table.labels[0], table.sources[0], bool(table.fixed[0])) == (-1, "corrected", True)
    assert mem.set_labels(ids, [keys.id] * 3, "propagated") == 2  # the "none" stays
    assert mem.node_table().labels.tolist() == [-1, keys.id, keys.id]
    assert mem.set_labels(ids[1:2], [None], "propagated") == 1  # a plain clear
    assert mem.node_table().sources.tolist() == ["corrected", "", "propagated"]
    assert mem.clear_labels(source="corrected") == 1
    assert mem.node_table().sources.tolist() == ["", "", "propagated"]
    assert mem.set_labels(ids, [wallet.id] * 3, "propagated", overwrite_human=True) == 3


def test_a_failed_transaction_leaves_neither_rows_nor_files(mem: Memory, png) -> None:
    with pytest.raises(RuntimeError), mem.transaction():
        image = mem.add_image("reminiscence", png(), 16, 12)
        mem.add_nodes(image.id, np.zeros((2, 4)), np.zeros((2, 3), np.float32), "enc")
        mem.add_model("generic", b"weights", "enc")
        raise RuntimeError("crash in the middle of a teach step")
    assert mem.images() == [] and len(mem.node_table()) == 0 and mem.models() == []
    assert list(mem._blobs.files()) == []


def test_a_failed_inner_step_rolls_back_only_itself(mem: Memory, png) -> None:
    with mem.transaction():
        kept = mem.add_image("reminiscence", png(), 16, 12)
        with pytest.raises(ValueError), mem.transaction():
            mem.add_image("reminiscence", png(shade=1), 16, 12)
            raise ValueError("inner")
    assert mem.images() == [kept]
    assert [rel for rel, _ in mem._blobs.files()] == [kept.path]


def test_delete_image_removes_its_nodes_and_files(mem: Memory, png) -> None:
    image = mem.add_image("fetch", png(), 16, 12)
    mem.add_nodes(
        image.id, np.zeros((2, 4)), np.zeros((2, 3), np.float32), "enc", crops=[png(2, 2), None]
    )
    assert len(list(mem._blobs.files())) == 3
    mem.delete_image(image.id)
    assert mem.images() == [] and len(mem.node_table()) == 0
    assert list(mem._blobs.files()) == []
    assert mem.check() == []
