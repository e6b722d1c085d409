"""Fixtures for the memory tests: a fresh memory in a temp directory, tiny real PNGs."""

from __future__ import annotations

import hashlib
import struct
import zlib
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from memory import Memory


def make_png(width: int = 16, height: int = 12, shade: int = 0) -> bytes:
    """A valid greyscale PNG (stdlib only, as the memory never encodes images itself)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    raw = b"".join(b"\x00" + bytes([shade % 256]) * width for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def png() -> Callable[..., bytes]:
    return make_png


@pytest.fixture
def mem_dir(tmp_path: Path) -> Path:
    return tmp_path / "mem"


@pytest.fixture
def mem(mem_dir: Path) -> Iterator[Memory]:
    with Memory.open(mem_dir) as m:
        yield m


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


@pytest.fixture
def digest() -> Callable[[Path], str]:
    return file_digest
