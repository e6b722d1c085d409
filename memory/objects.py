"""Users and their personal objects: add, find, rename, paraphrase and forget."""

from __future__ import annotations

import json
import logging
import sqlite3
from collections.abc import Iterable

from memory.base import Base, clean_name, name_key
from memory.errors import AmbiguousObjectError, DuplicateNameError, UnknownRecordError
from memory.records import ForgetReport, ObjectRecord, UserRecord

log = logging.getLogger(__name__)

#: Words that say whose (or which) a thing is, never what it is: alone they are no name
#: (`pga memory rename wallet "my "` must not call it "my").
_NOT_NAMES = frozenset(
    {"my", "mine", "your", "yours", "his", "her", "hers", "its", "our", "ours", "their"}
    | {"theirs", "the", "a", "an"}
)


def _user(row: sqlite3.Row) -> UserRecord:
    return UserRecord(id=row["id"], name=row["name"], created=row["created"])


def _object(row: sqlite3.Row) -> ObjectRecord:
    return ObjectRecord(
        id=row["id"],
        owner=row["owner"],
        name=row["name"],
        paraphrases=tuple(json.loads(row["paraphrases"])),
        instance_hint=row["instance_hint"],
        created=row["created"],
        updated=row["updated"],
    )


def _clean_paraphrases(name: str, paraphrases: Iterable[str], drop_bad: bool = False) -> list[str]:
    """Cleaned, without duplicates (case-insensitive) and without the name itself.
    ``drop_bad``: leave out (instead of refusing) ones that are no longer accepted — stored
    by an older pga, e.g. with control characters — so the object can still be renamed."""
    if isinstance(paraphrases, str):
        raise TypeError("paraphrases must be a list of strings, not one string")
    seen = {name_key(name)}
    out: list[str] = []
    for p in paraphrases:
        try:
            cleaned = clean_name(p, "paraphrase")
        except ValueError:
            if not drop_bad:
                raise
            log.warning("dropped a stored paraphrase that is no longer accepted: %r", p)
            continue
        key = name_key(cleaned)
        if key not in seen:
            seen.add(key)
            out.append(cleaned)
    return out


class ObjectsMixin(Base):
    # --- users --------------------------------------------------------------------------

    def ensure_user(self, name: str) -> UserRecord:
        """The user called ``name`` (case-insensitive), created if new."""
        cleaned = clean_name(name, "user name")
        with self._tx() as conn:
            row = conn.execute("SELECT * FROM users WHERE name_key = ?", (name_key(cleaned),))
            found = row.fetchone()
            if found is not None:
                return _user(found)
            cur = conn.execute(
                "INSERT INTO users(name, name_key, created) VALUES (?, ?, ?) RETURNING *",
                (cleaned, name_key(cleaned), self._now()),
            )
            return _user(cur.fetchone())

    def get_user(self, user: int | str) -> UserRecord:
        """A user by id or by name; :class:`UnknownRecordError` if there is none."""
        with self._read() as conn:
            if isinstance(user, str):
                row = conn.execute(
                    "SELECT * FROM users WHERE name_key = ?", (name_key(user),)
                ).fetchone()
            else:
                row = conn.execute("SELECT * FROM users WHERE id = ?", (int(user),)).fetchone()
            if row is None:
                known = [r["name"] for r in conn.execute("SELECT name FROM users ORDER BY id")]
                raise UnknownRecordError(
                    f"no user {user!r} in the memory at {self.root}; known users: "
                    f"{', '.join(known) or 'none yet'} (ensure_user adds one)"
                )
        return _user(row)

    def list_users(self) -> list[UserRecord]:
        with self._read() as conn:
            return [_user(r) for r in conn.execute("SELECT * FROM users ORDER BY id")]

    def _owner_id(self, owner: int | str) -> int:
        return self.get_user(owner).id

    # --- objects ------------------------------------------------------------------------

    def add_object(
        self,
        owner: int | str,
        name: str,
        paraphrases: Iterable[str] = (),
        *,
        instance_hint: str | None = None,
    ) -> ObjectRecord:
        """A new personal object of ``owner`` (user id or name).

        Names are unique per owner, compared case-insensitively; two owners may each have a
        "wallet". ``instance_hint`` is free text such as the sim instance it was taught from.
        """
        cleaned = clean_name(name, "object name")
        phrases = _clean_paraphrases(cleaned, paraphrases)
        with self._tx() as conn:
            owner_id = self._owner_id(owner)
            self._refuse_not_a_name(conn, cleaned)
            self._refuse_duplicate(conn, owner_id, cleaned, None)
            now = self._now()
            cur = conn.execute(
                "INSERT INTO objects(owner, name, name_key, paraphrases, instance_hint, created,"
                " updated) VALUES (?, ?, ?, ?, ?, ?, ?) RETURNING *",
                (
                    owner_id,
                    cleaned,
                    name_key(cleaned),
                    json.dumps(phrases),
                    instance_hint,
                    now,
                    now,
                ),
            )
            return _object(cur.fetchone())

    @staticmethod
    def _refuse_not_a_name(conn: sqlite3.Connection, name: str) -> None:
        """Refuse "my", "the" or "Anna's" (a user of this memory) as an object's whole name."""
        key = name_key(name)
        whose = key[:-2] if key.endswith(("'s", "\u2019s")) else None
        if key in _NOT_NAMES or (
            whose and conn.execute("SELECT 1 FROM users WHERE name_key = ?", (whose,)).fetchone()
        ):
            raise ValueError(
                f"{name!r} is not an object name: it says whose (or which) it is, not what it "
                "is, like 'wallet'"
            )

    def _refuse_duplicate(
        self, conn: sqlite3.Connection, owner: int, name: str, except_id: int | None
    ) -> None:
        row = conn.execute(
            "SELECT id, name FROM objects WHERE owner = ? AND name_key = ? AND id IS NOT ?",
            (owner, name_key(name), except_id),
        ).fetchone()
        if row is not None:
            user = conn.execute("SELECT name FROM users WHERE id = ?", (owner,)).fetchone()
            who = user["name"] if user is not None else f"user {owner}"
            raise DuplicateNameError(
                f"{who} already has an object called {row['name']!r} (id {row['id']}); "
                "choose another name, or rename or forget that one"
            )

    def get_object(self, object_id: int) -> ObjectRecord:
        return _object(
            self._row("SELECT * FROM objects WHERE id = ?", (object_id,), "object", object_id)
        )

    def list_objects(self, owner: int | str | None = None) -> list[ObjectRecord]:
        with self._read() as conn:
            if owner is None:
                rows = conn.execute("SELECT * FROM objects ORDER BY id").fetchall()
            else:
                rows = conn.execute(
                    "SELECT * FROM objects WHERE owner = ? ORDER BY id", (self._owner_id(owner),)
                ).fetchall()
        return [_object(r) for r in rows]

    def find_object(self, owner: int | str, name: str) -> ObjectRecord | None:
        """The owner's object whose name, or else one of whose paraphrases, is ``name``.

        Case- and whitespace-insensitive. ``None`` when nothing matches;
        :class:`AmbiguousObjectError` when a paraphrase is shared by several objects.
        """
        key = name_key(name)
        objects = self.list_objects(owner)
        for obj in objects:
            if name_key(obj.name) == key:
                return obj
        hits = [o for o in objects if key in {name_key(p) for p in o.paraphrases}]
        if len(hits) > 1:
            names = ", ".join(f"{o.name!r} (id {o.id})" for o in hits)
            raise AmbiguousObjectError(
                f"{name!r} could mean any of {names}; ask which one", tuple(o.id for o in hits)
            )
        return hits[0] if hits else None

    def rename_object(self, object_id: int, new_name: str) -> ObjectRecord:
        """Give an object a new name (its nodes, images and labels stay with it).

        Personal models trained on it are marked stale: a grounding model learnt the old words,
        so the next fine-tune should learn the new ones. The old name is dropped from the
        paraphrases if present, and the new one removed from them.
        """
        cleaned = clean_name(new_name, "object name")
        with self._tx() as conn:
            obj = self.get_object(object_id)
            self._refuse_not_a_name(conn, cleaned)
            self._refuse_duplicate(conn, obj.owner, cleaned, obj.id)
            phrases = _clean_paraphrases(cleaned, obj.paraphrases, drop_bad=True)
            cur = conn.execute(
                "UPDATE objects SET name = ?, name_key = ?, paraphrases = ?, updated = ? "
                "WHERE id = ? RETURNING *",
                (cleaned, name_key(cleaned), json.dumps(phrases), self._now(), obj.id),
            )
            renamed = _object(cur.fetchone())
            if name_key(cleaned) != name_key(obj.name):
                self._mark_models_stale(
                    conn, obj.id, f"object {obj.id} renamed {obj.name!r} → {cleaned!r}"
                )
            return renamed

    def set_paraphrases(self, object_id: int, paraphrases: Iterable[str]) -> ObjectRecord:
        """Replace the object's paraphrases (other ways the owner refers to it)."""
        with self._tx() as conn:
            obj = self.get_object(object_id)
            phrases = _clean_paraphrases(obj.name, paraphrases)
            cur = conn.execute(
                "UPDATE objects SET paraphrases = ?, updated = ? WHERE id = ? RETURNING *",
                (json.dumps(phrases), self._now(), obj.id),
            )
            return _object(cur.fetchone())

    def _mark_models_stale(self, conn: sqlite3.Connection, object_id: int, reason: str) -> int:
        cur = conn.execute(
            "UPDATE models SET stale = 1, stale_reason = ? WHERE stale = 0 AND EXISTS ("
            " SELECT 1 FROM json_each(models.trained_on, '$.objects') WHERE value = ?)",
            (reason, object_id),
        )
        return cur.rowcount

    def forget_object(self, object_id: int) -> ForgetReport:
        """Forget an object for real, in one transaction.

        Its taught and view images go, with their nodes, embeddings and files; every other
        label pointing at it (propagated, corrected, ...) is cleared — those nodes stay,
        unlabelled; personal models trained on it are marked stale; its unfinished teach
        sessions are marked rolled back. Other objects are untouched.
        """
        with self._tx() as conn:
            obj = self.get_object(object_id)
            image_ids = [
                r[0]
                for r in conn.execute(
                    "SELECT id FROM images WHERE kind IN ('taught', 'view') AND (object = ?"
                    " OR id IN (SELECT image FROM nodes WHERE label = ?"
                    " AND label_source IN ('taught', 'view')))",
                    (obj.id, obj.id),
                )
            ]
            images, nodes = self._delete_images(conn, image_ids)
            cleared = conn.execute(
                "UPDATE nodes SET label = NULL, label_source = NULL, confidence = NULL "
                "WHERE label = ?",
                (obj.id,),
            ).rowcount
            stale = self._mark_models_stale(
                conn, obj.id, f"object {obj.id} ({obj.name!r}) was forgotten"
            )
            conn.execute(
                "UPDATE teach_sessions SET state = 'rolled_back', updated = ? "
                "WHERE object = ? AND state NOT IN ('done', 'rolled_back')",
                (self._now(), obj.id),
            )
            conn.execute("DELETE FROM objects WHERE id = ?", (obj.id,))
        return ForgetReport(obj, images, nodes, cleared, stale)
