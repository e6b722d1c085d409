"""What every part of :class:`memory.Memory` shares: the connection, the blobs, helpers."""

from __future__ import annotations

import json
import sqlite3
import time
import unicodedata
from collections.abc import Iterable, Iterator, Mapping
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import Any

from memory.blobs import BlobStore
from memory.db import Transactions
from memory.errors import MemoryStoreError, UnknownRecordError

#: Longest user or object name or paraphrase accepted [characters].
MAX_NAME_LENGTH = 200


def clean_name(name: str, what: str = "name") -> str:
    """``name`` with runs of whitespace collapsed; empty or overlong names are refused, and so
    are names holding control or format characters (an escape sequence would be printed raw
    to a terminal by `pga memory list`)."""
    if not isinstance(name, str):
        raise TypeError(f"{what} must be a string, got {type(name).__name__}")
    cleaned = " ".join(name.split())
    if not cleaned:
        raise ValueError(f"{what} must not be empty")
    if len(cleaned) > MAX_NAME_LENGTH:
        raise ValueError(f"{what} is longer than {MAX_NAME_LENGTH} characters")
    bad = next((c for c in cleaned if unicodedata.category(c) in ("Cc", "Cf")), None)
    if bad is not None:
        raise ValueError(f"{what} must not contain control characters (it holds {bad!r})")
    return cleaned


def name_key(name: str) -> str:
    """The form names are compared in: NFKC, whitespace collapsed, case-folded (Unicode-wide)."""
    return unicodedata.normalize("NFKC", " ".join(name.split())).casefold()


def to_json(value: Any, what: str) -> str:
    try:
        return json.dumps(value, allow_nan=False, sort_keys=True)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{what} must be JSON (numbers finite): {e}") from e


class Base:
    """The shared state; the public API lives in the mixins and :class:`memory.Memory`."""

    root: Path
    db_path: Path
    _conn: sqlite3.Connection
    _tx: Transactions
    _blobs: BlobStore

    def __init__(self, root: Path, db_path: Path, conn: sqlite3.Connection) -> None:
        self.root = root
        self.db_path = db_path
        conn.row_factory = sqlite3.Row
        self._conn = conn
        self._blobs = BlobStore(root)
        self._tx = Transactions(conn, self._blobs)
        self._closed = False

    def transaction(self) -> AbstractContextManager[sqlite3.Connection]:
        """Group several changes into one transaction: ``with memory.transaction(): ...``.

        Every public change already runs in its own transaction; inside this block they join
        it (as savepoints), so either all of them are committed or none.
        """
        self._require_open()
        return self._tx()

    @contextmanager
    def _read(self) -> Iterator[sqlite3.Connection]:
        self._require_open()
        with self._tx.lock:
            yield self._conn

    def _require_open(self) -> None:
        if self._closed:
            raise MemoryStoreError(f"the memory at {self.root} is closed")

    @staticmethod
    def _now() -> float:
        return time.time()

    def _row(self, sql: str, params: Iterable[Any], what: str, ident: object) -> sqlite3.Row:
        with self._read() as conn:
            row = conn.execute(sql, tuple(params)).fetchone()
        if row is None:
            raise UnknownRecordError(f"no {what} with id {ident!r} in the memory at {self.root}")
        return row

    def _exists(self, table: str, ident: int) -> bool:
        with self._read() as conn:
            return (
                conn.execute(f"SELECT 1 FROM {table} WHERE id = ?", (ident,)).fetchone() is not None
            )

    def _require(self, table: str, ident: int | None, what: str) -> None:
        if ident is not None and not self._exists(table, int(ident)):
            raise UnknownRecordError(f"no {what} with id {ident!r} in the memory at {self.root}")

    def _write_blob(self, rel: str, data: bytes | Path) -> None:
        """Write a blob inside the current transaction (deleted again if it rolls back)."""
        if isinstance(data, Path):
            self._blobs.write_file(rel, data)
        else:
            self._blobs.write_bytes(rel, bytes(data))
        self._tx.wrote(rel)

    def _delete_images(self, conn: sqlite3.Connection, image_ids: list[int]) -> tuple[int, int]:
        """Delete images inside the current transaction; their nodes and embedding rows
        cascade, and their files are unlinked after the commit. Returns (images, nodes)."""
        if not image_ids:
            return 0, 0
        ids = json.dumps(sorted(set(image_ids)))
        chosen = "IN (SELECT value FROM json_each(?))"
        files = [r[0] for r in conn.execute(f"SELECT path FROM images WHERE id {chosen}", (ids,))]
        files += [
            r[0] for r in conn.execute(f"SELECT path FROM embeddings WHERE image {chosen}", (ids,))
        ]
        files += [
            r[0]
            for r in conn.execute(
                f"SELECT crop FROM nodes WHERE image {chosen} AND crop IS NOT NULL", (ids,)
            )
        ]
        (nodes,) = conn.execute(
            f"SELECT count(*) FROM nodes WHERE image {chosen}", (ids,)
        ).fetchone()
        removed = conn.execute(f"DELETE FROM images WHERE id {chosen}", (ids,)).rowcount
        self._tx.delete_after_commit(files)
        return int(removed), int(nodes)


def json_dict(text: str) -> dict[str, Any]:
    value = json.loads(text)
    return dict(value) if isinstance(value, Mapping) else {"value": value}
