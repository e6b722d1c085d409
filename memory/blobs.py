"""Files beside the database: written atomically, named once, never modified in place.

A blob is written to a temporary file in its final directory, flushed and fsync'ed, renamed
into place with ``os.replace`` and its directory fsync'ed — all *before* the transaction that
refers to it commits. So a committed row always has its file; a crash can only leave a file no
row refers to (an orphan, harmless, swept by ``Memory.collect_garbage``). Files of deleted rows
are unlinked after the deleting transaction commits, for the same reason.
"""

from __future__ import annotations

import io
import logging
import os
import shutil
import uuid
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path, PurePosixPath
from typing import BinaryIO

import numpy as np

from memory.errors import MemoryCorruptError
from memory.paths import BLOB_DIR

log = logging.getLogger(__name__)

TMP_PREFIX = ".tmp-"
_COPY_CHUNK = 1 << 20  # [bytes]


def fsync_dir(path: Path) -> None:
    """Make a rename or create in ``path`` durable (a no-op where directories cannot be opened)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def make_dirs(path: Path) -> None:
    """``mkdir -p`` that fsyncs the parent of every directory it creates."""
    missing: list[Path] = []
    p = path
    while not p.exists():
        missing.append(p)
        p = p.parent
    for d in reversed(missing):
        try:
            d.mkdir()
        except FileExistsError:
            continue
        fsync_dir(d.parent)


def atomic_write(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Write ``path`` via a temp file in the same directory + fsync + ``os.replace``."""
    make_dirs(path.parent)
    tmp = path.parent / f"{TMP_PREFIX}{uuid.uuid4().hex}{path.suffix}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def npy_bytes(array: np.ndarray) -> bytes:
    """``array`` as the bytes of a ``.npy`` file (no pickles)."""
    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=False)
    return buf.getvalue()


class BlobStore:
    """The ``blobs/`` directory of one memory; paths handed in and out are relative to ``root``."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def new_path(self, category: str, suffix: str) -> str:
        """A fresh relative path ``blobs/<category>/<ab>/<uuid><suffix>``."""
        name = uuid.uuid4().hex
        return str(PurePosixPath(BLOB_DIR, category, name[:2], name + suffix))

    def abspath(self, rel: str) -> Path:
        """The file of a relative path; refuses paths that would leave the memory directory."""
        pure = PurePosixPath(rel)
        if pure.is_absolute() or ".." in pure.parts or not pure.parts or pure.parts[0] != BLOB_DIR:
            raise MemoryCorruptError(f"blob path {rel!r} is not inside {BLOB_DIR}/ of the memory")
        return self.root.joinpath(*pure.parts)

    def write_bytes(self, rel: str, data: bytes) -> None:
        def write(f: BinaryIO) -> None:
            f.write(data)

        atomic_write(self.abspath(rel), write)

    def write_file(self, rel: str, src: Path) -> None:
        """Copy ``src`` in, streamed (checkpoints can be large)."""

        def copy(f: BinaryIO) -> None:
            with open(src, "rb") as s:
                shutil.copyfileobj(s, f, _COPY_CHUNK)

        atomic_write(self.abspath(rel), copy)

    def read_bytes(self, rel: str) -> bytes:
        try:
            return self.abspath(rel).read_bytes()
        except FileNotFoundError:
            raise MemoryCorruptError(
                f"{rel} is referenced by the memory at {self.root} but missing; run "
                "`pga memory check`, and restore from a backup if it reports more"
            ) from None

    def exists(self, rel: str) -> bool:
        return self.abspath(rel).is_file()

    def delete(self, rels: Iterable[str]) -> None:
        """Unlink files of committed deletions; a failure is logged (a leftover is harmless)."""
        for rel in rels:
            try:
                self.abspath(rel).unlink(missing_ok=True)
            except OSError as e:
                log.warning("could not delete %s (harmless leftover): %s", rel, e)

    def files(self) -> Iterator[tuple[str, Path]]:
        """Every file under ``blobs/`` (temp files included), as (relative path, file)."""
        base = self.root / BLOB_DIR
        if not base.is_dir():
            return
        for dirpath, _dirs, names in os.walk(base):
            for name in names:
                p = Path(dirpath, name)
                yield p.relative_to(self.root).as_posix(), p
