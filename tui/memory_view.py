"""What the memory panel lists: each personal object with its owner, name, how many views the
robot took of it, where propagation found it, and a thumbnail (no textual here)."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from PIL import Image

from tui.images import decode_png, thumbnail

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ObjectSummary:
    object_id: int
    owner: str
    name: str
    views: int  # rotate-and-capture images
    propagated: int  # nodes propagation labelled with it
    thumb: Image.Image | None = None


def _view_box(memory: Any, image_id: int, object_id: int) -> tuple[float, ...] | None:
    """The box of the object's node in one of its view images (views hold one node)."""
    table = memory.node_table(kind="view")
    hits = np.flatnonzero((table.image_ids == image_id) & (table.labels == object_id))
    return tuple(float(v) for v in table.boxes[hits[0]]) if hits.size else None


def _thumb(memory: Any, object_id: int) -> Image.Image | None:
    views = memory.images(kind="view", object_id=object_id)
    if not views:
        views = memory.images(kind="taught", object_id=object_id)
    if not views:
        return None
    try:
        image = decode_png(memory.image_bytes(views[0].id))
    except ValueError as exc:
        log.warning("thumbnail of object %d: %s", object_id, exc)
        return None
    box = _view_box(memory, views[0].id, object_id) if hasattr(memory, "node_table") else None
    return thumbnail(image, box)


def summarise(memory: Any, thumbnails: bool = True) -> list[ObjectSummary]:
    """One summary per personal object, in the memory's order. Reads the memory: call it off the
    UI thread."""
    users = {u.id: u.name for u in memory.list_users()}
    stats = {s.object_id: s for s in memory.stats().per_object}
    out = []
    for o in memory.list_objects():
        s = stats.get(o.id)
        out.append(
            ObjectSummary(
                o.id,
                users.get(o.owner, "?"),
                o.name,
                s.view_images if s else 0,
                int(s.nodes.get("propagated", 0)) if s else 0,
                _thumb(memory, o.id) if thumbnails else None,
            )
        )
    return out
