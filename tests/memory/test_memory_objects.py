"""Users and personal objects: names, paraphrases, rename, and forgetting for real."""

from __future__ import annotations

import numpy as np
import pytest

from memory import (
    AmbiguousObjectError,
    DuplicateNameError,
    Memory,
    UnknownRecordError,
)


def test_users_are_unique_case_insensitively(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    assert mem.ensure_user("  ANNA ") == anna
    assert mem.get_user("anna") == mem.get_user(anna.id) == anna
    with pytest.raises(UnknownRecordError, match="known users: Anna"):
        mem.get_user("Ben")
    with pytest.raises(ValueError, match="empty"):
        mem.ensure_user("   ")


def test_object_names_are_unique_per_owner(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    mem.add_object(anna.id, "Wallet")
    with pytest.raises(DuplicateNameError, match="already has an object called 'Wallet'"):
        mem.add_object(anna.id, "  wallet ")
    with pytest.raises(DuplicateNameError):
        mem.add_object("anna", "WALLET")
    assert [o.name for o in mem.list_objects(anna.id)] == ["Wallet"]


def test_unicode_names_compare_case_insensitively(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    mem.add_object(anna.id, "Straße-Tasse")
    with pytest.raises(DuplicateNameError):
        mem.add_object(anna.id, "STRASSE-TASSE")


def test_two_owners_may_both_have_a_wallet(mem: Memory) -> None:
    anna, ben = mem.ensure_user("Anna"), mem.ensure_user("Ben")
    a = mem.add_object(anna.id, "wallet")
    b = mem.add_object(ben.id, "wallet")
    assert a.id != b.id
    assert mem.find_object(anna.id, "wallet") == a
    assert mem.find_object("ben", "Wallet") == b
    assert mem.list_objects() == [a, b]


def test_find_object_by_name_or_paraphrase(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    pills = mem.add_object(anna.id, "sleeping pills", ["the pills I take at night", "my pills"])
    assert mem.find_object(anna.id, "Sleeping  Pills") == pills
    assert mem.find_object(anna.id, "THE PILLS I TAKE AT NIGHT") == pills
    assert mem.find_object(anna.id, "my wallet") is None
    ben = mem.ensure_user("Ben")
    assert mem.find_object(ben.id, "my pills") is None  # another owner's paraphrase


def test_a_shared_paraphrase_is_ambiguous_but_a_name_wins(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    blue = mem.add_object(anna.id, "blue mug", ["my mug"])
    white = mem.add_object(anna.id, "white mug", ["my mug"])
    with pytest.raises(AmbiguousObjectError) as err:
        mem.find_object(anna.id, "my mug")
    assert set(err.value.candidates) == {blue.id, white.id}
    mug = mem.add_object(anna.id, "my mug")
    assert mem.find_object(anna.id, "my mug") == mug


def test_paraphrases_are_cleaned(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    obj = mem.add_object(anna.id, "wallet", ["my purse", "My  Purse", "wallet", " money "])
    assert obj.paraphrases == ("my purse", "money")
    obj = mem.set_paraphrases(obj.id, ["the brown one"])
    assert mem.get_object(obj.id).paraphrases == ("the brown one",)
    with pytest.raises(TypeError):
        mem.set_paraphrases(obj.id, "one string")  # type: ignore[arg-type]


def test_rename(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet", ["purse"])
    keys = mem.add_object(anna.id, "keys")
    model = mem.add_model("personal", b"m", "enc", {"objects": [wallet.id]})
    other = mem.add_model("personal", b"n", "enc", {"objects": [keys.id]})
    renamed = mem.rename_object(wallet.id, "Purse")
    assert renamed.name == "Purse" and renamed.paraphrases == ()
    assert renamed.updated >= wallet.updated and renamed.created == wallet.created
    assert mem.find_object(anna.id, "purse") == renamed
    assert mem.find_object(anna.id, "wallet") is None
    assert mem.get_model(model.id).stale and "renamed" in (
        mem.get_model(model.id).stale_reason or ""
    )
    assert not mem.get_model(other.id).stale
    with pytest.raises(DuplicateNameError):
        mem.rename_object(wallet.id, "KEYS")
    assert mem.rename_object(wallet.id, "purse").name == "purse"  # a change of case only
    with pytest.raises(UnknownRecordError):
        mem.rename_object(999, "x")


def _teach(mem: Memory, owner: int, name: str, png, k: int) -> tuple[int, list[int]]:
    obj = mem.add_object(owner, name)
    taught = mem.add_image("taught", png(shade=k), 16, 12, object_id=obj.id)
    view = mem.add_image("view", png(shade=k + 1), 16, 12, object_id=obj.id)
    n1 = mem.add_nodes(
        taught.id,
        [[0, 0, 5, 5], [5, 5, 9, 9]],
        np.full((2, 4), k, np.float32),
        "enc",
        labels=[obj.id, None],
        source="taught",
        is_initial=[True, False],
        crops=[png(4, 4), None],
    )
    n2 = mem.add_nodes(
        view.id,
        [[1, 1, 6, 6]],
        np.full((1, 4), k, np.float32),
        "enc",
        labels=[obj.id],
        source="view",
    )
    return obj.id, n1 + n2


def test_forget_is_a_real_edit(mem: Memory, png) -> None:
    anna = mem.ensure_user("Anna")
    wallet, _ = _teach(mem, anna.id, "wallet", png, 1)
    keys, keys_nodes = _teach(mem, anna.id, "keys", png, 5)
    scene = mem.add_image("reminiscence", png(shade=9), 16, 12, scene="s/0")
    r_nodes = mem.add_nodes(
        scene.id, np.tile([0.0, 0, 2, 2], (4, 1)), np.zeros((4, 4), np.float32), "enc"
    )
    mem.set_labels(r_nodes[:2], [wallet, keys], "propagated", 0.7)
    mem.set_labels(r_nodes[2:3], [wallet], "corrected", 1.0)
    both = mem.add_model("personal", b"both", "enc", {"objects": [wallet, keys], "nodes": 9})
    keys_only = mem.add_model("personal", b"keys", "enc", {"objects": [keys]})
    generic = mem.add_model("generic", b"g", "enc")
    wallet_images = {i.id for i in mem.images(object_id=wallet)}
    table = mem.node_table()
    mine = np.isin(table.image_ids, list(wallet_images))
    wallet_files = [mem.image_path(i) for i in wallet_images]
    wallet_files += [
        mem.root / table.embedding_files[k] for k in set(table.embedding_file_index[mine].tolist())
    ]
    wallet_files += [
        mem.root / r[0]
        for r in mem._conn.execute(
            "SELECT crop FROM nodes WHERE crop IS NOT NULL AND image IN (?, ?)",
            sorted(wallet_images),
        )
    ]
    assert len(wallet_files) == 5 and all(f.is_file() for f in wallet_files)

    report = mem.forget_object(wallet)

    assert (report.object.name, report.images_removed, report.nodes_removed) == ("wallet", 2, 3)
    assert report.labels_cleared == 2 and report.models_marked_stale == 1
    with pytest.raises(UnknownRecordError):
        mem.get_object(wallet)
    assert mem.find_object(anna.id, "wallet") is None
    # its taught/view images, nodes and files are gone; the keys' are all there
    assert [i.object_id for i in mem.images(["taught", "view"])] == [keys, keys]
    table = mem.node_table()
    assert set(table.ids.tolist()) == set(keys_nodes) | set(r_nodes)
    assert wallet not in table.labels.tolist()
    # reminiscence nodes stay, unlabelled where they pointed at the wallet
    labels = dict(zip(table.ids.tolist(), table.labels.tolist(), strict=True))
    assert [labels[n] for n in r_nodes] == [-1, keys, -1, -1]
    # models that knew the wallet are stale: the next model must not know it
    assert mem.get_model(both.id).stale and "forgotten" in (
        mem.get_model(both.id).stale_reason or ""
    )
    assert not mem.get_model(keys_only.id).stale and not mem.get_model(generic.id).stale
    assert mem.latest_model("personal") == mem.get_model(keys_only.id)
    files = {rel for rel, _ in mem._blobs.files()}
    assert files == {i.path for i in mem.images()} | set(table.embedding_files) | {
        mem.get_model(m.id).path for m in mem.models()
    } | {r[0] for r in mem._conn.execute("SELECT crop FROM nodes WHERE crop IS NOT NULL")}
    assert not any(f.exists() for f in wallet_files)
    assert mem.check() == []
    stats = mem.stats()
    assert [s.name for s in stats.per_object] == ["keys"]
    assert stats.per_object[0].nodes == {"taught": 1, "view": 1, "propagated": 1, "corrected": 0}
    np.testing.assert_array_equal(mem.node_table(kind="taught").embeddings(), np.full((2, 4), 5))


def test_forget_rolls_back_unfinished_teaches(mem: Memory) -> None:
    anna = mem.ensure_user("Anna")
    wallet = mem.add_object(anna.id, "wallet")
    session = mem.begin_teach(wallet.id)
    mem.forget_object(wallet.id)
    assert mem.unfinished_teaches() == []
    gone = mem.get_teach(session.id)
    assert (gone.state, gone.object_id) == ("rolled_back", None)


def test_a_user_with_objects_cannot_be_deleted_behind_our_back(mem: Memory) -> None:
    import sqlite3

    anna = mem.ensure_user("Anna")
    mem.add_object(anna.id, "wallet")
    with pytest.raises(sqlite3.IntegrityError), mem.transaction() as conn:
        conn.execute("DELETE FROM users WHERE id = ?", (anna.id,))
    assert mem.list_users() == [anna]
