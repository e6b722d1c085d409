"""Voice profiles: a person's speaker adaptation of the speech recogniser (`pga voice enrol`).

One per user: its files (pocketsphinx's MLLR text, `agent.voice.adapt`: one for speech as it
is, optionally one for denoised speech) kept as blobs like a model checkpoint, so backup,
export and import carry them; replacing or deleting a profile removes the old files after the
commit.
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
        user_id=row["user"],
        path=row["path"],
        created=row["created"],
        info=json_dict(row["info"]),
        denoised_path=row["denoised_path"],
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
        """Remove user ``user_id``'s voice profile; False when there was none."""
        with self._tx() as conn:
            row = conn.execute(
                "DELETE FROM voice_profiles WHERE user = ? RETURNING path, denoised_path",
                (user_id,),
            ).fetchone()
            if row is None:
                return False
            self._tx.delete_after_commit([p for p in row if p is not None])
            return True
