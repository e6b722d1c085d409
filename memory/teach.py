"""The teach journal: a teach that a crash cut off can be finished or rolled back.

A teach moves forward through ``started → captured → stored → propagated → finetuned →
done`` (it may skip states); :meth:`TeachMixin.rollback_teach` ends it from any unfinished state.
Images and models stored with ``teach_id`` belong to the teach and go when it is rolled back.
"""

from __future__ import annotations

import sqlite3

from memory.errors import TeachStateError
from memory.objects import ObjectsMixin
from memory.records import TEACH_STATES, TeachSession, check_choice

_FORWARD = TEACH_STATES[: TEACH_STATES.index("done") + 1]


def _session(row: sqlite3.Row) -> TeachSession:
    return TeachSession(
        id=row["id"],
        object_id=row["object"],
        state=row["state"],
        new_object=bool(row["new_object"]),
        started=row["started"],
        updated=row["updated"],
    )


class TeachMixin(ObjectsMixin):
    def begin_teach(self, object_id: int, *, new_object: bool = False) -> TeachSession:
        """Start the journal of a teach of ``object_id``.

        ``new_object=True`` says this teach created the object, so rolling it back forgets the
        object too. Create both atomically::

            with memory.transaction():
                obj = memory.add_object("anna", "wallet")
                session = memory.begin_teach(obj.id, new_object=True)
        """
        with self._tx() as conn:
            self._require("objects", object_id, "object")
            now = self._now()
            cur = conn.execute(
                "INSERT INTO teach_sessions(object, state, new_object, started, updated)"
                " VALUES (?, 'started', ?, ?, ?) RETURNING *",
                (object_id, int(new_object), now, now),
            )
            return _session(cur.fetchone())

    def get_teach(self, session_id: int) -> TeachSession:
        row = self._row(
            "SELECT * FROM teach_sessions WHERE id = ?", (session_id,), "teach session", session_id
        )
        return _session(row)

    def advance_teach(self, session_id: int, state: str) -> TeachSession:
        """Record that the teach reached ``state`` (forward only; the same state is a no-op)."""
        check_choice(state, _FORWARD, "teach state")
        with self._tx() as conn:
            session = self.get_teach(session_id)
            if session.finished:
                raise TeachStateError(f"teach {session_id} is already {session.state}")
            if _FORWARD.index(state) < _FORWARD.index(session.state):
                raise TeachStateError(
                    f"teach {session_id} is at {session.state!r}; it cannot go back to {state!r}"
                )
            cur = conn.execute(
                "UPDATE teach_sessions SET state = ?, updated = ? WHERE id = ? RETURNING *",
                (state, self._now(), session_id),
            )
            return _session(cur.fetchone())

    def unfinished_teaches(self) -> list[TeachSession]:
        """Teaches neither done nor rolled back (to finish or roll back after a restart)."""
        with self._read() as conn:
            rows = conn.execute(
                "SELECT * FROM teach_sessions WHERE state NOT IN ('done', 'rolled_back')"
                " ORDER BY id"
            ).fetchall()
        return [_session(r) for r in rows]

    def rollback_teach(self, session_id: int) -> TeachSession:
        """Undo what an unfinished teach added, in one transaction.

        Its images (with their nodes and files) and models go. If the teach created its object,
        the object is forgotten (:meth:`forget_object`); otherwise the object's propagated labels
        are cleared, as they may come from this teach (propagate again from what remains).
        Rolling back a rolled-back teach is a no-op; a finished one is refused (forget instead).
        """
        with self._tx() as conn:
            session = self.get_teach(session_id)
            if session.state == "rolled_back":
                return session
            if session.state == "done":
                raise TeachStateError(
                    f"teach {session_id} is done; forget or correct the object instead"
                )
            images = [
                r[0] for r in conn.execute("SELECT id FROM images WHERE teach = ?", (session_id,))
            ]
            self._delete_images(conn, images)
            models = conn.execute(
                "DELETE FROM models WHERE teach = ? RETURNING path", (session_id,)
            ).fetchall()
            self._tx.delete_after_commit([r[0] for r in models])
            if session.object_id is not None:
                if session.new_object:
                    self.forget_object(session.object_id)
                else:
                    conn.execute(
                        "UPDATE nodes SET label = NULL, label_source = NULL, confidence = NULL"
                        " WHERE label = ? AND label_source = 'propagated'",
                        (session.object_id,),
                    )
            cur = conn.execute(
                "UPDATE teach_sessions SET state = 'rolled_back', updated = ? WHERE id = ?"
                " RETURNING *",
                (self._now(), session_id),
            )
            return _session(cur.fetchone())
