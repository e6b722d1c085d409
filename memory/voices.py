"""Voice profiles: a person's speaker adaptation of the speech recogniser (`pga voice enrol`).

One per user, its file (pocketsphinx's MLLR text, `agent.voice.adapt`) kept as a blob like a
model checkpoint, so backup, export and import carry it; replacing or deleting it removes the
old file after the commit.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from memory.base import Base, json_dict, to_json
from memory.records import VoiceProfileRecord


def _profile(row: sqlite3.Row) -> VoiceProfileRecord:
    return VoiceProfileRecord(
        user_id=row["user"], path=row["path"], created=row["created"], info=json_dict(row["info"])
    )


class VoicesMixin(Base):
    def set_voice_profile(
        self, user_id: int, data: bytes, info: Mapping[str, Any] | None = None
    ) -> VoiceProfileRecord:
        """Store (or replace) the voice profile of user ``user_id``; ``info`` is JSON."""
        if not data:
            raise ValueError("a voice profile cannot be empty")
        info_json = to_json(dict(info or {}), "info")
        with self._tx() as conn:
            self._require("users", user_id, "user")
            old = conn.execute("SELECT path FROM voice_profiles WHERE user = ?", (user_id,))
            old_path = old.fetchone()
            rel = self._blobs.new_path("voices", ".mllr")
            self._write_blob(rel, data)
            cur = conn.execute(
                "INSERT INTO voice_profiles(user, path, created, info) VALUES (?, ?, ?, ?)"
                " ON CONFLICT(user) DO UPDATE SET path = excluded.path,"
                " created = excluded.created, info = excluded.info RETURNING *",
                (user_id, rel, self._now(), info_json),
            )
            record = _profile(cur.fetchone())
            if old_path is not None:
                self._tx.delete_after_commit([old_path[0]])
            return record

    def voice_profile(self, user_id: int) -> VoiceProfileRecord | None:
        with self._read() as conn:
            row = conn.execute("SELECT * FROM voice_profiles WHERE user = ?", (user_id,)).fetchone()
        return None if row is None else _profile(row)

    def voice_profiles(self) -> list[VoiceProfileRecord]:
        with self._read() as conn:
            rows = conn.execute("SELECT * FROM voice_profiles ORDER BY user").fetchall()
        return [_profile(r) for r in rows]

    def voice_profile_path(self, user_id: int) -> Path | None:
        """The profile's file, for the recogniser to load (read it, never write it)."""
        profile = self.voice_profile(user_id)
        return None if profile is None else self._blobs.abspath(profile.path)

    def delete_voice_profile(self, user_id: int) -> bool:
        """Remove user ``user_id``'s voice profile; False when there was none."""
        with self._tx() as conn:
            row = conn.execute(
                "DELETE FROM voice_profiles WHERE user = ? RETURNING path", (user_id,)
            ).fetchone()
            if row is None:
                return False
            self._tx.delete_after_commit([row[0]])
            return True
