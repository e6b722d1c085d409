"""Writes to a memory in a loop until it is killed (the kill -9 test runs this).

Usage: python memory_crash_writer.py MEMORY_DIR SEED. After each commit it prints one line:
``image ID FIRST_NODE LAST_NODE``, ``deleted ID`` or ``model ID`` (and ``deleting ID``
before a deletion). Node embeddings are
``image_id + row / 1000`` in every column, so the test can check each one it reads back.
"""

from __future__ import annotations

import struct
import sys
import zlib

import numpy as np

from memory import Memory

DIM = 32


def png(shade: int) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    raw = b"".join(b"\x00" + bytes([shade % 256]) * 8 for _ in range(8))
    header = struct.pack(">IIBBBBB", 8, 8, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw))


def embeddings(image_id: int, n: int) -> np.ndarray:
    return np.repeat((image_id + np.arange(n) / 1000)[:, None], DIM, axis=1).astype(np.float32)


def step(mem: Memory, object_id: int, rng: np.random.Generator, i: int) -> str:
    n = int(rng.integers(1, 60))
    image = mem.add_image("reminiscence", png(i), 8, 8, scene=f"crash/{i}")
    ids = mem.add_nodes(
        image.id, np.tile([0.0, 0.0, 4.0, 4.0], (n, 1)), embeddings(image.id, n), "enc"
    )
    mem.set_labels(ids, [object_id] * n, "propagated", rng.uniform(size=n))
    return f"image {image.id} {ids[0]} {ids[-1]}"


def main() -> None:
    root, seed = sys.argv[1], int(sys.argv[2])
    rng = np.random.default_rng(seed)
    with Memory.open(root) as mem:
        user = mem.ensure_user("Anna")
        wallet = mem.find_object(user.id, "wallet") or mem.add_object(user.id, "wallet")
        print("ready", flush=True)
        i = 0
        while True:
            i += 1
            if i % 5 == 0:
                with mem.transaction():  # a whole teach step at once
                    line = step(mem, wallet.id, rng, i)
            else:
                line = step(mem, wallet.id, rng, i)
            print(line, flush=True)
            if i % 7 == 0:
                oldest = mem.images("reminiscence")[0]
                print(f"deleting {oldest.id}", flush=True)  # a kill now may or may not delete it
                mem.delete_image(oldest.id)
                print(f"deleted {oldest.id}", flush=True)
            if i % 11 == 0:
                model = mem.add_model("personal", rng.bytes(4096), "enc", {"objects": [wallet.id]})
                print(f"model {model.id}", flush=True)


if __name__ == "__main__":
    main()
