"""Object nodes: adding them, reading them back as arrays, labelling them in bulk."""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Sequence
from typing import Any

import numpy as np

from memory.base import Base
from memory.blobs import npy_bytes
from memory.errors import UnknownRecordError
from memory.images import image_kinds, image_suffix_loose
from memory.nodes import (
    NodeTable,
    check_boxes,
    check_embeddings,
    check_labels,
    check_per_node,
    check_source,
)
from memory.records import HUMAN_SOURCES


class NodesMixin(Base):
    def add_nodes(
        self,
        image_id: int,
        boxes: np.ndarray | Sequence[Sequence[float]],
        embeddings: np.ndarray,
        encoder_id: str,
        labels: Sequence[int | None] | np.ndarray | None = None,
        source: str | None = None,
        confidence: float | Sequence[float | None] | np.ndarray | None = None,
        is_initial: Sequence[bool] | np.ndarray | None = None,
        *,
        crops: Sequence[bytes | None] | None = None,
        aligned: dict[str, np.ndarray] | None = None,
    ) -> list[int]:
        """Add N object nodes of one image; returns their ids in order.

        ``boxes`` (N, 4) x1, y1, x2, y2 [px]; ``embeddings`` (N, D) float32, stored as one
        ``.npy`` file; ``labels`` object ids (``None``/-1 for none) with one ``source`` for all
        labelled nodes; ``confidence`` a scalar or per node; ``is_initial`` marks the node of
        the image first shown in a teach; ``crops`` optional encoded crop per node;
        ``aligned`` other encoders' (N, D') vectors of the same nodes, by encoder id, stored
        as files aligned to the first (schema v2), in the same transaction.
        """
        b = check_boxes(boxes)
        n = b.shape[0]
        e = check_embeddings(embeddings, n)
        if not encoder_id:
            raise ValueError("encoder_id must name the encoder that made the embeddings")
        lab = check_labels(labels, n)
        src = check_source(source, lab)
        conf = check_per_node(confidence, n, "confidence")
        initial = [False] * n if is_initial is None else [bool(x) for x in is_initial]
        if len(initial) != n:
            raise ValueError(f"{len(initial)} is_initial values for {n} nodes")
        if crops is not None and len(crops) != n:
            raise ValueError(f"{len(crops)} crops for {n} nodes")
        side = {k: check_embeddings(v, n) for k, v in (aligned or {}).items()}
        if encoder_id in side:
            raise ValueError(f"aligned embeddings need another encoder than {encoder_id!r}")
        if n == 0:
            return []
        with self._tx() as conn:
            self._require("images", image_id, "image")
            self._require_objects(conn, lab)
            rel = self._blobs.new_path("embeddings", ".npy")
            self._write_blob(rel, npy_bytes(e))
            (emb_id,) = conn.execute(
                "INSERT INTO embeddings(image, path, encoder_id, rows, dim, created)"
                " VALUES (?, ?, ?, ?, ?, ?) RETURNING id",
                (image_id, rel, encoder_id, n, e.shape[1], self._now()),
            ).fetchone()
            for side_id, matrix in side.items():
                self._insert_aligned(conn, emb_id, image_id, side_id, matrix)
            crop_paths: list[str | None] = []
            for crop in crops or [None] * n:
                if crop is None:
                    crop_paths.append(None)
                    continue
                crop_rel = self._blobs.new_path("crops", image_suffix_loose(bytes(crop)))
                self._write_blob(crop_rel, bytes(crop))
                crop_paths.append(crop_rel)
            conn.executemany(
                "INSERT INTO nodes(image, x1, y1, x2, y2, embedding, row, encoder_id, crop,"
                " label, label_source, confidence, is_initial)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    (
                        image_id,
                        *b[i].tolist(),
                        emb_id,
                        i,
                        encoder_id,
                        crop_paths[i],
                        lab[i],
                        src if lab[i] is not None else None,
                        conf[i] if lab[i] is not None else None,
                        int(initial[i]),
                    )
                    for i in range(n)
                ),
            )
            rows = conn.execute(
                "SELECT id FROM nodes WHERE embedding = ? ORDER BY row", (emb_id,)
            ).fetchall()
            return [int(r[0]) for r in rows]

    def _insert_aligned(
        self, conn: sqlite3.Connection, emb_id: int, image_id: int, encoder_id: str, e: np.ndarray
    ) -> None:
        rel = self._blobs.new_path("embeddings", ".npy")
        self._write_blob(rel, npy_bytes(e))
        conn.execute(
            "INSERT INTO embeddings(image, path, encoder_id, rows, dim, created, aligned_to)"
            " VALUES (?, ?, ?, ?, ?, ?, ?)",
            (image_id, rel, encoder_id, e.shape[0], e.shape[1], self._now(), emb_id),
        )

    def missing_aligned(self, encoder_id: str) -> list[tuple[int, int, np.ndarray]]:
        """Embedding files (of nodes) without an aligned file of ``encoder_id``: a list of
        (embedding file id, image id, (rows, 4) boxes by row; NaN rows have no node)."""
        with self._read() as conn:
            files = conn.execute(
                "SELECT e.id, e.image, e.rows FROM embeddings e WHERE e.aligned_to IS NULL"
                " AND EXISTS (SELECT 1 FROM nodes n WHERE n.embedding = e.id)"
                " AND NOT EXISTS (SELECT 1 FROM embeddings a WHERE a.aligned_to = e.id"
                " AND a.encoder_id = ?) ORDER BY e.id",
                (encoder_id,),
            ).fetchall()
            out = []
            for emb_id, image_id, rows in files:
                boxes = np.full((int(rows), 4), np.nan)
                for r, x1, y1, x2, y2 in conn.execute(
                    "SELECT row, x1, y1, x2, y2 FROM nodes WHERE embedding = ?", (emb_id,)
                ):
                    boxes[int(r)] = (x1, y1, x2, y2)
                out.append((int(emb_id), int(image_id), boxes))
        return out

    def add_aligned(self, embedding_id: int, embeddings: np.ndarray, encoder_id: str) -> None:
        """Store ``encoder_id``'s vectors aligned to embedding file ``embedding_id`` (one row
        per row of it; rows without a node may be zeros). Replaces an older one."""
        with self._tx() as conn:
            row = conn.execute(
                "SELECT image, rows, encoder_id, aligned_to FROM embeddings WHERE id = ?",
                (int(embedding_id),),
            ).fetchone()
            if row is None:
                raise UnknownRecordError(f"no embedding file {embedding_id}")
            image_id, rows, base_encoder, aligned_to = row
            if aligned_to is not None or base_encoder == encoder_id:
                raise ValueError(f"embedding file {embedding_id} cannot take aligned vectors")
            e = np.asarray(embeddings)
            if e.dtype != np.float32 or e.ndim != 2 or e.shape[0] != rows or e.shape[1] == 0:
                raise ValueError(f"aligned embeddings must be float32 ({rows}, D), got {e.shape}")
            if not np.isfinite(e).all():
                raise ValueError("aligned embeddings must be finite")
            old = conn.execute(
                "SELECT path FROM embeddings WHERE aligned_to = ? AND encoder_id = ?",
                (int(embedding_id), encoder_id),
            ).fetchall()
            conn.execute(
                "DELETE FROM embeddings WHERE aligned_to = ? AND encoder_id = ?",
                (int(embedding_id), encoder_id),
            )
            self._insert_aligned(conn, int(embedding_id), int(image_id), encoder_id, e)
            self._tx.delete_after_commit([r[0] for r in old])

    def _require_objects(self, conn: sqlite3.Connection, labels: Sequence[int | None]) -> None:
        wanted = sorted({x for x in labels if x is not None})
        if not wanted:
            return
        found = {
            r[0]
            for r in conn.execute(
                "SELECT id FROM objects WHERE id IN (SELECT value FROM json_each(?))",
                (json.dumps(wanted),),
            )
        }
        missing = [x for x in wanted if x not in found]
        if missing:
            raise UnknownRecordError(f"labels name objects that do not exist: {missing[:10]}")

    def node_crop(self, node_id: int) -> bytes | None:
        row = self._row("SELECT crop FROM nodes WHERE id = ?", (node_id,), "node", node_id)
        return None if row["crop"] is None else self._blobs.read_bytes(row["crop"])

    def node_table(
        self,
        kind: str | Sequence[str] | None = None,
        encoder_id: str | None = None,
        aligned: str | None = None,
    ) -> NodeTable:
        """Every node (of images of ``kind``, made by ``encoder_id``) as numpy arrays; with
        ``aligned``, also where that encoder's aligned vectors are
        (``NodeTable.aligned_embeddings``)."""
        kinds = image_kinds(kind)
        clauses: list[str] = []
        params: list[Any] = []
        if kinds:
            clauses.append(f"i.kind IN ({','.join('?' * len(kinds))})")
            params += kinds
        if encoder_id is not None:
            clauses.append("n.encoder_id = ?")
            params.append(encoder_id)
        where = "WHERE " + " AND ".join(clauses) if clauses else ""
        with self._read() as conn:
            cur = conn.cursor()
            cur.row_factory = None
            rows = cur.execute(
                "SELECT n.id, n.image, i.kind, n.x1, n.y1, n.x2, n.y2, n.encoder_id,"
                " coalesce(n.label, -1), coalesce(n.label_source, ''), n.confidence,"
                " n.is_initial, e.path, n.row, a.path FROM nodes n JOIN images i ON i.id = n.image"
                " JOIN embeddings e ON e.id = n.embedding LEFT JOIN embeddings a"
                f" ON a.aligned_to = n.embedding AND a.encoder_id = ? {where} ORDER BY n.id",
                [aligned or "", *params],
            ).fetchall()
        cols = list(zip(*rows, strict=True)) if rows else [()] * 15
        side: dict[str, int] = {}
        side_index = [-1 if p is None else side.setdefault(p, len(side)) for p in cols[14]]
        files: dict[str, int] = {}
        file_index = [files.setdefault(p, len(files)) for p in cols[12]]
        n = len(rows)
        return NodeTable(
            root=self.root,
            ids=np.asarray(cols[0], dtype=np.int64),
            image_ids=np.asarray(cols[1], dtype=np.int64),
            image_kinds=np.asarray(cols[2], dtype=str),
            boxes=np.asarray(list(zip(*cols[3:7], strict=True)), dtype=np.float64).reshape(n, 4),
            encoder_ids=np.asarray(cols[7], dtype=str),
            labels=np.asarray(cols[8], dtype=np.int64),
            sources=np.asarray(cols[9], dtype=str),
            confidences=np.asarray(
                [np.nan if c is None else c for c in cols[10]], dtype=np.float64
            ),
            is_initial=np.asarray(cols[11], dtype=bool),
            embedding_files=tuple(files),
            embedding_file_index=np.asarray(file_index, dtype=np.int64),
            embedding_rows=np.asarray(cols[13], dtype=np.int64),
            aligned_files=tuple(side),
            aligned_file_index=np.asarray(side_index, dtype=np.int64) if aligned else None,
        )

    def set_labels(
        self,
        node_ids: Sequence[int] | np.ndarray,
        labels: Sequence[int | None] | np.ndarray,
        source: str,
        confidence: float | Sequence[float | None] | np.ndarray | None = None,
        *,
        overwrite_human: bool = False,
    ) -> int:
        """Label many nodes in one transaction (``executemany``; about 1 s per 100k nodes).

        A label of ``None``/-1 clears that node's label; with ``source="corrected"`` it is kept
        as a correction to *no* object (label -1, source ``"corrected"``: "that's none of
        mine"), which propagation treats as fixed. With ``source="propagated"``, nodes whose
        label a person gave (taught, view, corrected) are left alone unless ``overwrite_human``.
        Returns how many nodes changed. Unknown node or object ids raise
        :class:`UnknownRecordError` and change nothing.
        """
        ids = np.asarray(node_ids, dtype=np.int64).reshape(-1)
        n = ids.shape[0]
        lab = check_labels(labels, n)
        check_source(source, [1])
        conf = check_per_node(confidence, n, "confidence")
        if np.unique(ids).shape[0] != n:
            raise ValueError("node_ids must not repeat")
        guard = ""
        if source == "propagated" and not overwrite_human:
            guard = " AND (label_source IS NULL OR label_source NOT IN ({}))".format(
                ",".join(f"'{s}'" for s in HUMAN_SOURCES)
            )
        keeps_source = source == "corrected"  # a corrected "none" is kept as what a person said
        rows = (
            (
                lab[i],
                source if lab[i] is not None or keeps_source else None,
                conf[i] if lab[i] is not None or keeps_source else None,
                int(ids[i]),
            )
            for i in range(n)
        )
        with self._tx() as conn:
            missing = [
                r[0]
                for r in conn.execute(
                    "SELECT value FROM json_each(?) WHERE value NOT IN (SELECT id FROM nodes)"
                    " LIMIT 10",
                    (json.dumps(ids.tolist()),),
                )
            ]
            if missing:
                raise UnknownRecordError(
                    f"no nodes with ids {missing} in the memory at {self.root}"
                )
            self._require_objects(conn, lab)
            cur = conn.executemany(
                "UPDATE nodes SET label = ?, label_source = ?, confidence = ? WHERE id = ?" + guard,
                rows,
            )
            return int(cur.rowcount)

    def clear_labels(self, *, source: str, object_id: int | None = None) -> int:
        """Clear every label of ``source`` (of one object, if given); returns how many."""
        check_source(source, [1])
        sql = (
            "UPDATE nodes SET label = NULL, label_source = NULL, confidence = NULL "
            "WHERE label_source = ?"
        )
        params: list[Any] = [source]
        if object_id is not None:
            sql += " AND label = ?"
            params.append(object_id)
        with self._tx() as conn:
            return int(conn.execute(sql, params).rowcount)
