"""The committed schema-v1 memory (tests/fixtures/memory_v1) keeps opening, whole.

Every later schema version must pass this: a copy of the fixture is opened (and so migrated)
and everything in it is read back. The values below are what
tests/fixtures/make_memory_fixture.py wrote; never regenerate the fixture to make this pass.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from memory import Memory
from memory.paths import DB_NAME

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "memory_v1"
DIM = 8


def embedding(k: int) -> np.ndarray:
    return (k * 0.125 + np.arange(DIM) / 64).astype(np.float32)


@pytest.fixture
def fixture_copy(tmp_path: Path) -> Path:
    dest = tmp_path / "memory_v1"
    shutil.copytree(FIXTURE, dest)
    return dest


def test_the_fixture_is_committed_closed_and_at_version_1() -> None:
    assert (FIXTURE / DB_NAME).is_file()
    assert not list(FIXTURE.glob(f"{DB_NAME}-*")), "the fixture must have no -wal/-shm"
    header = (FIXTURE / DB_NAME).read_bytes()[:100]
    assert int.from_bytes(header[60:64], "big") == 1  # user_version


def test_the_v1_fixture_opens_and_reads_back(fixture_copy: Path) -> None:
    with Memory.open(fixture_copy) as mem:
        assert mem.check() == []
        (anna,) = mem.list_users()
        assert anna.name == "Anna"
        wallet, pills = mem.list_objects(anna.id)
        assert (wallet.name, wallet.paraphrases) == ("wallet", ("my purse", "the brown wallet"))
        assert wallet.instance_hint == "wallet_brown"
        assert (pills.name, pills.paraphrases) == ("sleeping pills", ("my pills",))
        assert mem.find_object("anna", "My Pills") == pills

        images = mem.images()
        assert [i.kind for i in images] == ["taught", "view", "reminiscence", "reminiscence"]
        assert [i.scene for i in images] == [
            "demo/teach/0",
            "demo/teach/0/view/0",
            "demo/cluttered/0",
            "demo/cluttered/1",
        ]
        assert images[0].meta == {"camera": "wrist"} and images[0].object_id == wallet.id
        assert all((i.width, i.height) == (16, 12) for i in images)
        for image in images:
            data = mem.image_bytes(image.id)
            assert data.startswith(b"\x89PNG") and len(data) > 30
        assert mem.has_scene("demo/cluttered/1") and not mem.has_scene("demo/cluttered/2")

        table = mem.node_table()
        assert len(table) == 8
        assert table.labels.tolist() == [
            wallet.id,
            -1,
            wallet.id,
            wallet.id,
            pills.id,
            -1,
            -1,
            pills.id,
        ]
        assert table.sources.tolist() == [
            "taught",
            "",
            "view",
            "propagated",
            "propagated",
            "corrected",
            "",
            "corrected",
        ]
        assert table.fixed.tolist() == [True, False, True, False, False, True, False, True]
        np.testing.assert_array_equal(
            table.confidences, [1.0, np.nan, 0.9, 0.8, 0.7, np.nan, np.nan, 1.0]
        )
        assert table.is_initial.tolist() == [True] + [False] * 7
        assert table.boxes[0].tolist() == [1, 2, 9, 10]
        assert set(table.encoder_ids.tolist()) == {"dino-vits16"}
        np.testing.assert_array_equal(
            table.embeddings(), np.stack([embedding(k) for k in range(8)])
        )
        crop = mem.node_crop(int(table.ids[0]))
        assert crop is not None and crop.startswith(b"\x89PNG")
        assert mem.node_crop(int(table.ids[1])) is None

        personal = mem.latest_model("personal")
        assert personal is not None and mem.model_bytes(personal.id) == b"fixture-checkpoint-v1"
        assert personal.trained_on == {"objects": [wallet.id, pills.id], "nodes": 6}
        assert personal.metrics == {"iou50": 0.5}
        generic = mem.latest_model("generic")
        assert generic is not None and mem.model_bytes(generic.id) == b"generic-checkpoint"

        (teach,) = [mem.get_teach(1)]
        assert (teach.object_id, teach.state, teach.new_object) == (wallet.id, "done", True)
        assert mem.unfinished_teaches() == []

        stats = mem.stats()
        assert stats.images == {"taught": 1, "view": 1, "reminiscence": 2, "fetch": 0}
        assert stats.labelled_nodes == {"taught": 1, "view": 1, "propagated": 2, "corrected": 1}


def test_the_fixture_stays_editable(fixture_copy: Path, png) -> None:
    with Memory.open(fixture_copy) as mem:
        wallet = mem.find_object("Anna", "wallet")
        assert wallet is not None
        report = mem.forget_object(wallet.id)
        assert (report.images_removed, report.models_marked_stale) == (2, 1)
        assert mem.check() == []
        assert mem.latest_model("personal") is None
