"""Images: encoded bytes the caller gives (the memory never encodes or decodes pixels)."""

from __future__ import annotations

import sqlite3
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from memory.base import Base, json_dict, to_json
from memory.records import IMAGE_KINDS, ImageRecord, check_choice

_PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
_JPEG_MAGIC = b"\xff\xd8\xff"


def _image(row: sqlite3.Row) -> ImageRecord:
    return ImageRecord(
        id=row["id"],
        kind=row["kind"],
        path=row["path"],
        width=row["width"],
        height=row["height"],
        scene=row["scene"],
        object_id=row["object"],
        teach_id=row["teach"],
        created=row["created"],
        meta=json_dict(row["meta"]),
    )


def image_suffix(data: bytes, width: int, height: int) -> str:
    """``.png`` or ``.jpg`` from the magic bytes; a PNG's own size must match width × height."""
    if data.startswith(_PNG_MAGIC):
        if len(data) >= 24 and data[12:16] == b"IHDR":
            w, h = struct.unpack(">II", data[16:24])
            if (w, h) != (width, height):
                raise ValueError(f"the PNG is {w}×{h}, but width×height says {width}×{height}")
        return ".png"
    if data.startswith(_JPEG_MAGIC):
        return ".jpg"
    raise ValueError("image bytes must be PNG or JPEG (the memory stores encoded images as given)")


def image_kinds(kind: str | Sequence[str] | None) -> list[str]:
    kinds = [kind] if isinstance(kind, str) else list(kind or ())
    for k in kinds:
        check_choice(k, IMAGE_KINDS, "image kind")
    return kinds


class ImagesMixin(Base):
    # --- images -------------------------------------------------------------------------

    def add_image(
        self,
        kind: str,
        png_bytes: bytes,
        width: int,
        height: int,
        scene: str | None = None,
        meta: Mapping[str, Any] | None = None,
        *,
        object_id: int | None = None,
        teach_id: int | None = None,
    ) -> ImageRecord:
        """Store an encoded image (PNG or JPEG bytes) of ``kind`` taught/view/reminiscence/fetch.

        ``scene`` names where it came from (e.g. ``"demo/cluttered/17"``, see :meth:`has_scene`);
        ``object_id`` the personal object a taught or view image shows; ``teach_id`` the teach
        session that took it (rolled back with it). ``meta`` is any JSON.
        """
        check_choice(kind, IMAGE_KINDS, "image kind")
        if int(width) <= 0 or int(height) <= 0:
            raise ValueError(f"width and height must be positive, got {width}×{height}")
        data = bytes(png_bytes)
        suffix = image_suffix(data, int(width), int(height))
        meta_json = to_json(dict(meta or {}), "meta")
        with self._tx() as conn:
            self._require("objects", object_id, "object")
            self._require("teach_sessions", teach_id, "teach session")
            rel = self._blobs.new_path("images", suffix)
            self._write_blob(rel, data)
            cur = conn.execute(
                "INSERT INTO images(kind, path, width, height, scene, object, teach, created, meta)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?) RETURNING *",
                (
                    kind,
                    rel,
                    int(width),
                    int(height),
                    scene,
                    object_id,
                    teach_id,
                    self._now(),
                    meta_json,
                ),
            )
            return _image(cur.fetchone())

    def get_image(self, image_id: int) -> ImageRecord:
        return _image(
            self._row("SELECT * FROM images WHERE id = ?", (image_id,), "image", image_id)
        )

    def image_bytes(self, image_id: int) -> bytes:
        return self._blobs.read_bytes(self.get_image(image_id).path)

    def image_path(self, image_id: int) -> Path:
        """The image's file (read it, never write it)."""
        return self._blobs.abspath(self.get_image(image_id).path)

    def images(
        self,
        kind: str | Sequence[str] | None = None,
        *,
        scene: str | None = None,
        object_id: int | None = None,
    ) -> list[ImageRecord]:
        """Images in id order, optionally of some kinds, one scene or one object."""
        where, params = self._image_filter(image_kinds(kind), scene, object_id)
        with self._read() as conn:
            rows = conn.execute(f"SELECT * FROM images {where} ORDER BY id", params).fetchall()
        return [_image(r) for r in rows]

    @staticmethod
    def _image_filter(
        kinds: list[str], scene: str | None, object_id: int | None
    ) -> tuple[str, list[Any]]:
        clauses: list[str] = []
        params: list[Any] = []
        if kinds:
            clauses.append(f"kind IN ({','.join('?' * len(kinds))})")
            params += kinds
        if scene is not None:
            clauses.append("scene = ?")
            params.append(scene)
        if object_id is not None:
            clauses.append("object = ?")
            params.append(object_id)
        return ("WHERE " + " AND ".join(clauses) if clauses else ""), params

    def has_scene(self, scene: str, kind: str | None = None) -> bool:
        """Whether an image of ``scene`` is stored (a collection resumes past those it has)."""
        where, params = self._image_filter(image_kinds(kind), scene, None)
        with self._read() as conn:
            return (
                conn.execute(f"SELECT 1 FROM images {where} LIMIT 1", params).fetchone() is not None
            )

    def delete_image(self, image_id: int) -> None:
        """Delete an image, its nodes and their files."""
        with self._tx() as conn:
            self.get_image(image_id)
            self._delete_images(conn, [image_id])


def image_suffix_loose(data: bytes) -> str:
    """The suffix for crop bytes: ``.png``, ``.jpg``, or ``.bin`` for anything else."""
    if data.startswith(_PNG_MAGIC):
        return ".png"
    if data.startswith(_JPEG_MAGIC):
        return ".jpg"
    return ".bin"
