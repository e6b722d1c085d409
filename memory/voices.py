"""Voice profiles: a person's speaker adaptation of the speech recogniser (`pga voice enrol`).

One per user: its files (pocketsphinx's MLLR text, `agent.voice.adapt`: one for speech as it
is, optionally one for denoised speech) kept as blobs like a model checkpoint, so backup,
export and import carry them; replacing or deleting a profile removes the old files after the
commit.

Beside a profile, its *learning* (``voice_learning``, schema v4): the statistics it is solved
from, growing with each command heard from the person (``agent.voice.usage``), and whether they
want that at all. Deleting a profile clears them too (the switch stays as it was).
"""

from __future__ import annotations

import dataclasses
import sqlite3
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from memory.base import Base, json_dict, to_json
from memory.records import VoiceLearningRecord, VoiceProfileRecord


def _profile(row: sqlite3.Row) -> VoiceProfileRecord:
    return VoiceProfileRecord(
        user_id=row["user"],
        path=row["path"],
        created=row["created"],
        info=json_dict(row["info"]),
        denoised_path=row["denoised_path"],
    )


def _learning(row: sqlite3.Row) -> VoiceLearningRecord:
    return VoiceLearningRecord(
        user_id=row["user"],
        enabled=bool(row["enabled"]),
        commands=row["commands"],
        solved_at=row["solved_at"],
        from_enrolment=bool(row["from_enrolment"]),
        statistics=row["statistics"],
        denoised_statistics=row["denoised_statistics"],
        updated=row["updated"],
    )


class VoicesMixin(Base):
    def set_voice_profile(
        self,
        user_id: int,
        data: bytes,
        info: Mapping[str, Any] | None = None,
        denoised: bytes | None = None,
    ) -> VoiceProfileRecord:
        """Store (or replace) the voice profile of user ``user_id``: ``data``, and optionally
        ``denoised`` (the adaptation for denoised speech); ``info`` is JSON."""
        if not data or denoised == b"":
            raise ValueError("a voice profile cannot be empty")
        info_json = to_json(dict(info or {}), "info")
        with self._tx() as conn:
            self._require("users", user_id, "user")
            old = conn.execute(
                "SELECT path, denoised_path FROM voice_profiles WHERE user = ?", (user_id,)
            ).fetchone()
            rel = self._blobs.new_path("voices", ".mllr")
            self._write_blob(rel, data)
            rel_denoised = None
            if denoised is not None:
                rel_denoised = self._blobs.new_path("voices", ".mllr")
                self._write_blob(rel_denoised, denoised)
            cur = conn.execute(
                "INSERT INTO voice_profiles(user, path, denoised_path, created, info)"
                " VALUES (?, ?, ?, ?, ?) ON CONFLICT(user) DO UPDATE SET path = excluded.path,"
                " denoised_path = excluded.denoised_path, created = excluded.created,"
                " info = excluded.info RETURNING *",
                (user_id, rel, rel_denoised, self._now(), info_json),
            )
            record = _profile(cur.fetchone())
            if old is not None:
                self._tx.delete_after_commit([p for p in old if p is not None])
            return record

    def voice_profile(self, user_id: int) -> VoiceProfileRecord | None:
        with self._read() as conn:
            row = conn.execute("SELECT * FROM voice_profiles WHERE user = ?", (user_id,)).fetchone()
        return None if row is None else _profile(row)

    def voice_profiles(self) -> list[VoiceProfileRecord]:
        with self._read() as conn:
            rows = conn.execute("SELECT * FROM voice_profiles ORDER BY user").fetchall()
        return [_profile(r) for r in rows]

    def voice_profile_path(self, user_id: int, denoised: bool = False) -> Path | None:
        """The profile's file (or its file for denoised speech), for the recogniser to load
        (read it, never write it); None when there is none."""
        profile = self.voice_profile(user_id)
        if profile is None:
            return None
        rel = profile.denoised_path if denoised else profile.path
        return None if rel is None else self._blobs.abspath(rel)

    def delete_voice_profile(self, user_id: int) -> bool:
        """Remove user ``user_id``'s voice profile and what it was learning from (whether
        they want it to learn stays as it was); False when there was neither."""
        with self._tx() as conn:
            row = conn.execute(
                "DELETE FROM voice_profiles WHERE user = ? RETURNING path, denoised_path",
                (user_id,),
            ).fetchone()
            learned = conn.execute(
                "UPDATE voice_learning SET commands = 0, solved_at = 0, from_enrolment = 0,"
                " statistics = NULL, denoised_statistics = NULL, updated = ? WHERE user = ?"
                " AND (statistics IS NOT NULL OR denoised_statistics IS NOT NULL"
                " OR commands > 0)",
                (self._now(), user_id),
            ).rowcount
            if row is not None:
                self._tx.delete_after_commit([p for p in row if p is not None])
            return row is not None or learned > 0

    def voice_learning(self, user_id: int) -> VoiceLearningRecord | None:
        """What user ``user_id``'s voice profile learns from (None: nothing recorded yet,
        which means learning is on and has nothing)."""
        with self._read() as conn:
            row = conn.execute("SELECT * FROM voice_learning WHERE user = ?", (user_id,)).fetchone()
        return None if row is None else _learning(row)

    def update_voice_learning(
        self,
        user_id: int,
        change: Callable[[VoiceLearningRecord], VoiceLearningRecord | None],
    ) -> VoiceLearningRecord:
        """Read, change and write user ``user_id``'s voice learning in one transaction (two
        processes adding a command each lose neither): ``change`` gets the stored record (a
        fresh one when there is none) and returns the new one, or None to leave it."""
        with self._tx() as conn:
            self._require("users", user_id, "user")
            row = conn.execute("SELECT * FROM voice_learning WHERE user = ?", (user_id,)).fetchone()
            old = VoiceLearningRecord(user_id) if row is None else _learning(row)
            new = change(old)
            if new is None:
                return old
            new = dataclasses.replace(new, user_id=user_id, updated=self._now())
            for name in ("commands", "solved_at"):
                value = getattr(new, name)
                if not isinstance(value, int) or value < 0:
                    raise ValueError(f"voice learning: {name} must be a whole number >= 0")
            for name in ("statistics", "denoised_statistics"):
                value = getattr(new, name)
                if value is not None and (not isinstance(value, bytes) or not value):
                    raise ValueError(f"voice learning: {name} must be bytes or None")
            cur = conn.execute(
                "INSERT INTO voice_learning(user, enabled, commands, solved_at, from_enrolment,"
                " statistics, denoised_statistics, updated) VALUES (?, ?, ?, ?, ?, ?, ?, ?)"
                " ON CONFLICT(user) DO UPDATE SET enabled = excluded.enabled,"
                " commands = excluded.commands, solved_at = excluded.solved_at,"
                " from_enrolment = excluded.from_enrolment, statistics = excluded.statistics,"
                " denoised_statistics = excluded.denoised_statistics, updated = excluded.updated"
                " RETURNING *",
                (
                    user_id, int(new.enabled), new.commands, new.solved_at,
                    int(new.from_enrolment), new.statistics, new.denoised_statistics, new.updated,
                ),
            )  # fmt: skip
            return _learning(cur.fetchone())

    def voice_learnings(self) -> list[VoiceLearningRecord]:
        with self._read() as conn:
            rows = conn.execute("SELECT * FROM voice_learning ORDER BY user").fetchall()
        return [_learning(r) for r in rows]
