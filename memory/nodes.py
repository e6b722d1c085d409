"""Object nodes as numpy arrays: the table propagation and fine-tuning read in one go."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from memory.errors import MemoryCorruptError, MemoryStoreError
from memory.records import HUMAN_SOURCES, LABEL_SOURCES, check_choice

#: ``NodeTable.labels`` value of a node without a label.
NO_LABEL = -1


@dataclass(frozen=True, eq=False)
class NodeTable:
    """Every selected node, one row each, in node-id order.

    ``labels`` is the object id or :data:`NO_LABEL`; ``sources`` the label source or ``""``
    (``"corrected"`` with :data:`NO_LABEL` is a person's "that is none of mine");
    ``confidences`` NaN where none was given; ``boxes`` are ``x1, y1, x2, y2`` in pixels of the
    node's image. ``embeddings()`` loads the matching ``(N, D)`` float32 matrix.
    """

    root: Path
    ids: np.ndarray  # (N,) int64
    image_ids: np.ndarray  # (N,) int64
    image_kinds: np.ndarray  # (N,) str
    boxes: np.ndarray  # (N, 4) float64
    encoder_ids: np.ndarray  # (N,) str
    labels: np.ndarray  # (N,) int64
    sources: np.ndarray  # (N,) str
    confidences: np.ndarray  # (N,) float64
    is_initial: np.ndarray  # (N,) bool
    embedding_files: tuple[str, ...]  # relative paths, indexed by embedding_file_index
    embedding_file_index: np.ndarray  # (N,) int64
    embedding_rows: np.ndarray  # (N,) int64
    # the files aligned to each node's embedding file (`node_table(aligned=...)`), -1 = none
    aligned_files: tuple[str, ...] = ()
    aligned_file_index: np.ndarray | None = None  # (N,) int64

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    @property
    def fixed(self) -> np.ndarray:
        """(N,) bool: labels a person gave (taught, view, corrected, a corrected "none"
        included), which propagation must keep as they are."""
        return np.isin(self.sources, HUMAN_SOURCES)

    def embeddings(self) -> np.ndarray:
        """The ``(N, D)`` float32 embeddings in node order.

        When every node is one whole ``.npy`` file in order, this is that file memory-mapped
        read-only; otherwise rows are gathered from memory-mapped files into a new array.
        """
        if len(self) == 0:
            return np.zeros((0, 0), dtype=np.float32)
        mapped = [self._load(rel) for rel in self.embedding_files]
        dims = {m.shape[1] for m in mapped}
        if len(dims) != 1:
            raise MemoryStoreError(
                f"the selected nodes have embeddings of sizes {sorted(dims)}; "
                "select one encoder with node_table(encoder_id=...)"
            )
        if len(mapped) == 1 and np.array_equal(self.embedding_rows, np.arange(len(self))):
            if mapped[0].shape[0] == len(self):
                return mapped[0]
            return mapped[0][: len(self)]
        out = np.empty((len(self), dims.pop()), dtype=np.float32)
        for i, m in enumerate(mapped):
            where = np.flatnonzero(self.embedding_file_index == i)
            out[where] = m[self.embedding_rows[where]]
        return out

    def aligned_embeddings(self) -> np.ndarray | None:
        """The ``(N, D)`` float32 vectors of the aligned encoder asked for in
        ``node_table(aligned=...)``, row for row with ``embeddings()``; None when it was not
        asked for or some node has none (an older memory: see ``Memory.missing_aligned``)."""
        idx = self.aligned_file_index
        if idx is None or len(self) == 0 or (idx < 0).any():
            return None
        mapped = [self._load(rel) for rel in self.aligned_files]
        dims = {m.shape[1] for m in mapped}
        if len(dims) != 1:
            raise MemoryStoreError(f"aligned embeddings of sizes {sorted(dims)} in one table")
        out = np.empty((len(self), dims.pop()), dtype=np.float32)
        for i, m in enumerate(mapped):
            where = np.flatnonzero(idx == i)
            out[where] = m[self.embedding_rows[where]]
        return out

    def _load(self, rel: str) -> np.ndarray:
        path = self.root / rel
        try:
            m = np.load(path, mmap_mode="r", allow_pickle=False)
        except FileNotFoundError:
            raise MemoryCorruptError(
                f"embedding file {rel} of the memory at {self.root} is missing; run "
                "`pga memory check`"
            ) from None
        if m.ndim != 2 or m.dtype != np.float32:
            raise MemoryCorruptError(f"embedding file {rel} is {m.dtype} {m.shape}, not (N, D) f4")
        return m


def check_boxes(boxes: object, n: int | None = None) -> np.ndarray:
    b = np.asarray(boxes, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 4 or (n is not None and b.shape[0] != n):
        want = f"({n}, 4)" if n is not None else "(N, 4)"
        raise ValueError(f"boxes must be {want} x1, y1, x2, y2, got shape {b.shape}")
    if not np.isfinite(b).all():
        raise ValueError("boxes must be finite")
    if (b[:, 2] < b[:, 0]).any() or (b[:, 3] < b[:, 1]).any():
        raise ValueError("boxes need x2 >= x1 and y2 >= y1")
    return b


def check_embeddings(embeddings: object, n: int) -> np.ndarray:
    e = np.asarray(embeddings)
    if e.dtype != np.float32:
        raise TypeError(f"embeddings must be float32, got {e.dtype}: pass .astype(np.float32)")
    if e.ndim != 2 or e.shape[0] != n or e.shape[1] == 0:
        raise ValueError(f"embeddings must be ({n}, D) with D > 0, got shape {e.shape}")
    if not np.isfinite(e).all():
        raise ValueError("embeddings must be finite (no NaN or inf)")
    return np.ascontiguousarray(e)


def check_labels(labels: Sequence[int | None] | np.ndarray | None, n: int) -> list[int | None]:
    """Object ids per node; ``None`` or :data:`NO_LABEL` for no label."""
    if labels is None:
        return [None] * n
    out: list[int | None] = []
    for value in labels:
        if value is None or int(value) == NO_LABEL:
            out.append(None)
        else:
            out.append(int(value))
    if len(out) != n:
        raise ValueError(f"{len(out)} labels for {n} nodes")
    return out


def check_per_node(
    value: float | Sequence[float | None] | np.ndarray | None, n: int, what: str
) -> list[float | None]:
    """A scalar (for every node), a sequence of length ``n``, or ``None``; NaN means none."""
    if value is None:
        return [None] * n
    if isinstance(value, int | float | np.floating | np.integer):
        values: list[float | None] = [float(value)] * n
    else:
        values = [None if v is None else float(v) for v in value]
        if len(values) != n:
            raise ValueError(f"{len(values)} {what} values for {n} nodes")
    return [None if v is None or np.isnan(v) else v for v in values]


def check_source(source: str | None, labels: Sequence[int | None]) -> str | None:
    if source is not None:
        check_choice(source, LABEL_SOURCES, "label source")
    elif any(label is not None for label in labels):
        raise ValueError(f"labelled nodes need a source: one of {', '.join(LABEL_SOURCES)}")
    return source
