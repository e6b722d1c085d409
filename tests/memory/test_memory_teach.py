"""The teach journal: finishing or rolling back a teach after a crash."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from memory import Memory, TeachStateError, UnknownRecordError


def _half_teach(mem: Memory, png, *, new: bool, name: str = "wallet"):
    anna = mem.ensure_user("Anna")
    with mem.transaction():
        obj = mem.find_object(anna.id, name) or mem.add_object(anna.id, name)
        session = mem.begin_teach(obj.id, new_object=new)
    image = mem.add_image("taught", png(), 16, 12, object_id=obj.id, teach_id=session.id)
    mem.add_nodes(
        image.id,
        [[0, 0, 4, 4]],
        np.ones((1, 2), np.float32),
        "enc",
        labels=[obj.id],
        source="taught",
        is_initial=[True],
    )
    mem.advance_teach(session.id, "captured")
    return obj, session, image


def test_a_teach_moves_forward_only(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    obj = mem.add_object(anna.id, "wallet")
    s = mem.begin_teach(obj.id)
    assert (s.state, s.finished) == ("started", False)
    assert mem.advance_teach(s.id, "stored").state == "stored"  # skipping is fine
    assert mem.advance_teach(s.id, "stored").state == "stored"
    with pytest.raises(TeachStateError, match="cannot go back"):
        mem.advance_teach(s.id, "captured")
    with pytest.raises(ValueError, match="teach state"):
        mem.advance_teach(s.id, "rolled_back")
    assert mem.advance_teach(s.id, "done").finished
    with pytest.raises(TeachStateError, match="already done"):
        mem.advance_teach(s.id, "done")
    with pytest.raises(TeachStateError, match="forget"):
        mem.rollback_teach(s.id)
    with pytest.raises(UnknownRecordError):
        mem.begin_teach(999)


def test_an_unfinished_teach_is_found_after_a_restart(mem_dir: Path, png) -> None:
    with Memory.open(mem_dir) as mem:
        _obj, session, _image = _half_teach(mem, png, new=True)
    with Memory.open(mem_dir) as mem:
        (found,) = mem.unfinished_teaches()
        assert found.id == session.id and found.state == "captured" and found.new_object


def test_rolling_back_a_new_object_teach_forgets_the_object(mem: Memory, png) -> None:
    other, other_session, _ = _half_teach(mem, png, new=True, name="keys")
    mem.advance_teach(other_session.id, "done")
    obj, session, image = _half_teach(mem, png, new=True)
    model = mem.add_model("personal", b"m", "enc", {"objects": [obj.id]}, teach_id=session.id)
    path = mem.image_path(image.id)
    rolled = mem.rollback_teach(session.id)
    assert (rolled.state, rolled.object_id) == ("rolled_back", None)
    assert mem.find_object("anna", "wallet") is None
    assert not path.exists() and mem.models() == []
    assert not (mem.root / model.path).exists()
    assert mem.unfinished_teaches() == []
    assert mem.rollback_teach(session.id) == rolled  # idempotent
    assert [o.name for o in mem.list_objects()] == ["keys"] and other.id
    assert len(mem.node_table()) == 1
    assert mem.check() == []


def test_rolling_back_a_reteach_keeps_the_object_and_earlier_teaching(mem: Memory, png) -> None:
    obj, first, first_image = _half_teach(mem, png, new=True)
    mem.advance_teach(first.id, "done")
    _, again, again_image = _half_teach(mem, png, new=False)
    scene = mem.add_image("reminiscence", png(), 16, 12)
    (node,) = mem.add_nodes(scene.id, [[0, 0, 1, 1]], np.ones((1, 2), np.float32), "enc")
    mem.set_labels([node], [obj.id], "propagated", 0.8)
    mem.rollback_teach(again.id)
    assert mem.get_object(obj.id) == obj
    assert [i.id for i in mem.images()] == [first_image.id, scene.id]
    table = mem.node_table()
    assert table.labels.tolist() == [obj.id, -1]
    assert table.sources.tolist() == ["taught", ""]
    assert again_image.id not in table.image_ids
