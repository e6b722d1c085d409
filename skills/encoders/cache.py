"""Embedding cache keyed by (image digest, box, encoder id): in memory (LRU), optionally on disk.

The disk cache is a directory of `.npy` files, one per crop, named by a hash of the key and
grouped in one sub-directory per encoder id; files are written atomically (temp + rename), so
a crash never leaves half a vector, and a file that does not load is recomputed. The directory
is created on the first write, never when the cache is made.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
import threading
from collections import OrderedDict
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

DEFAULT_MEMORY_ENTRIES = 4096  # crops kept in memory: 4096 × 1472 float32 ≈ 24 MB


def image_digest(image: np.ndarray) -> str:
    """A 128-bit hash of the pixels and the shape (~1 ms for a 640×480 frame)."""
    h = hashlib.blake2b(digest_size=16)
    h.update(repr((image.shape, str(image.dtype))).encode())
    h.update(np.ascontiguousarray(image).data)
    return h.hexdigest()


def crop_key(encoder_id: str, digest: str, box: np.ndarray) -> str:
    """The cache key of one crop: exact box coordinates (repr of the floats), no rounding."""
    coords = ",".join(repr(float(v)) for v in box)
    return f"{encoder_id}|{digest}|{coords}"


class EmbeddingCache:
    """Thread-safe LRU of unit vectors, with an optional `.npy` directory behind it.

    `memory_entries=0` keeps nothing in memory; `directory=None` (default) keeps nothing on
    disk. One cache may be shared by several encoders: the encoder id is part of every key.
    """

    def __init__(
        self, memory_entries: int = DEFAULT_MEMORY_ENTRIES, directory: str | Path | None = None
    ) -> None:
        if memory_entries < 0:
            raise ValueError(f"memory_entries must be >= 0, got {memory_entries}")
        self.memory_entries = memory_entries
        self.directory = Path(directory).expanduser() if directory is not None else None
        self._lru: OrderedDict[str, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._lru)

    def get(self, key: str) -> np.ndarray | None:
        """The stored vector (read-only) or None; a disk hit is promoted to memory."""
        with self._lock:
            vec = self._lru.get(key)
            if vec is not None:
                self._lru.move_to_end(key)
                self.hits += 1
                return vec
        vec = self._read(key)
        with self._lock:
            if vec is None:
                self.misses += 1
            else:
                self.hits += 1
                self._remember(key, vec)
        return vec

    def put(self, key: str, vec: np.ndarray) -> np.ndarray:
        """Store a copy of `vec` (float32, read-only) and return that copy."""
        stored = np.array(vec, dtype=np.float32, copy=True)
        stored.setflags(write=False)
        with self._lock:
            self._remember(key, stored)
        self._write(key, stored)
        return stored

    def clear(self) -> None:
        """Forget the in-memory entries (files on disk stay)."""
        with self._lock:
            self._lru.clear()

    def _remember(self, key: str, vec: np.ndarray) -> None:
        if self.memory_entries == 0:
            return
        self._lru[key] = vec
        self._lru.move_to_end(key)
        while len(self._lru) > self.memory_entries:
            self._lru.popitem(last=False)

    def _path(self, key: str) -> Path:
        assert self.directory is not None
        encoder_id = key.split("|", 1)[0]
        group = hashlib.sha256(encoder_id.encode()).hexdigest()[:16]
        name = hashlib.sha256(key.encode()).hexdigest()[:40]
        return self.directory / group / f"{name}.npy"

    def _read(self, key: str) -> np.ndarray | None:
        if self.directory is None:
            return None
        path = self._path(key)
        if not path.is_file():
            return None
        try:
            vec = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            log.warning("embedding cache file %s does not load (%s); recomputing", path, exc)
            return None
        vec = vec.astype(np.float32, copy=False)
        vec.setflags(write=False)
        return vec

    def _write(self, key: str, vec: np.ndarray) -> None:
        if self.directory is None:
            return
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npy")
        try:
            with os.fdopen(fd, "wb") as f:
                np.save(f, vec, allow_pickle=False)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
