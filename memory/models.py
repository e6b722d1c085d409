"""Grounding-model checkpoints and what they were trained on."""

from __future__ import annotations

import sqlite3
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from memory.base import Base, json_dict, to_json
from memory.records import MODEL_KINDS, ModelRecord, check_choice


def _model(row: sqlite3.Row) -> ModelRecord:
    return ModelRecord(
        id=row["id"],
        kind=row["kind"],
        path=row["path"],
        encoder_id=row["encoder_id"],
        created=row["created"],
        trained_on=json_dict(row["trained_on"]),
        metrics=json_dict(row["metrics"]),
        stale=bool(row["stale"]),
        stale_reason=row["stale_reason"],
        teach_id=row["teach"],
    )


def _check_trained_on(trained_on: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(trained_on)
    objects = out.get("objects", [])
    if not isinstance(objects, list | tuple) or not all(
        isinstance(x, int) and not isinstance(x, bool) for x in objects
    ):
        raise ValueError("trained_on['objects'] must be a list of object ids")
    if "objects" in out:
        out["objects"] = sorted(set(objects))
    return out


class ModelsMixin(Base):
    def add_model(
        self,
        kind: str,
        blob_bytes: bytes | Path,
        encoder_id: str,
        trained_on: Mapping[str, Any] | None = None,
        metrics: Mapping[str, Any] | None = None,
        *,
        teach_id: int | None = None,
    ) -> ModelRecord:
        """Store a checkpoint (its bytes, or a file that is copied in, streamed).

        ``trained_on`` is JSON; its ``"objects"`` list of object ids is what forgetting or
        renaming an object looks at to mark the model stale (also record e.g. ``"nodes"``, a
        count or a list of node ids). ``metrics`` is JSON with finite numbers.
        """
        check_choice(kind, MODEL_KINDS, "model kind")
        if not encoder_id:
            raise ValueError("encoder_id must name the encoder the model expects")
        trained = to_json(_check_trained_on(trained_on or {}), "trained_on")
        metrics_json = to_json(dict(metrics or {}), "metrics")
        with self._tx() as conn:
            self._require("teach_sessions", teach_id, "teach session")
            rel = self._blobs.new_path("models", ".bin")
            self._write_blob(rel, blob_bytes)
            cur = conn.execute(
                "INSERT INTO models(kind, path, encoder_id, created, trained_on, metrics, teach)"
                " VALUES (?, ?, ?, ?, ?, ?, ?) RETURNING *",
                (kind, rel, encoder_id, self._now(), trained, metrics_json, teach_id),
            )
            return _model(cur.fetchone())

    def get_model(self, model_id: int) -> ModelRecord:
        return _model(
            self._row("SELECT * FROM models WHERE id = ?", (model_id,), "model", model_id)
        )

    def models(self, kind: str | None = None) -> list[ModelRecord]:
        """Models in id order (of one kind, if given)."""
        if kind is not None:
            check_choice(kind, MODEL_KINDS, "model kind")
        with self._read() as conn:
            rows = conn.execute(
                "SELECT * FROM models WHERE ? IS NULL OR kind = ? ORDER BY id", (kind, kind)
            ).fetchall()
        return [_model(r) for r in rows]

    def latest_model(self, kind: str, include_stale: bool = False) -> ModelRecord | None:
        """The newest model of ``kind``; stale ones only if ``include_stale``."""
        check_choice(kind, MODEL_KINDS, "model kind")
        with self._read() as conn:
            row = conn.execute(
                "SELECT * FROM models WHERE kind = ? AND (? OR stale = 0)"
                " ORDER BY created DESC, id DESC LIMIT 1",
                (kind, int(include_stale)),
            ).fetchone()
        return None if row is None else _model(row)

    def model_bytes(self, model_id: int) -> bytes:
        return self._blobs.read_bytes(self.get_model(model_id).path)

    def model_path(self, model_id: int) -> Path:
        """The checkpoint's file, for loaders that want a path (read it, never write it)."""
        return self._blobs.abspath(self.get_model(model_id).path)

    def delete_model(self, model_id: int) -> None:
        with self._tx() as conn:
            model = self.get_model(model_id)
            conn.execute("DELETE FROM models WHERE id = ?", (model.id,))
            self._tx.delete_after_commit([model.path])
