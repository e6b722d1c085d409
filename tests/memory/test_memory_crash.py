"""kill -9 in the middle of writes leaves a consistent memory, with every commit in it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from memory import Memory

WRITER = Path(__file__).with_name("memory_crash_writer.py")
ROOT = Path(__file__).resolve().parents[2]
KILLS = 12
DIM = 32  # memory_crash_writer.DIM


def _wait_for(log: Path, text: str, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if log.exists() and text in log.read_text():
            return
        time.sleep(0.01)
    raise AssertionError(f"the writer never printed {text!r}: {log.read_text()!r}")


def _committed(
    log: Path,
) -> tuple[dict[int, tuple[int, int]], set[int], set[int], set[int]]:
    """Images committed (id → first and last node), deleted, being deleted, models committed."""
    images: dict[int, tuple[int, int]] = {}
    deleted: set[int] = set()
    deleting: set[int] = set()
    models: set[int] = set()
    for line in log.read_text().splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0] == "image":
            images[int(parts[1])] = (int(parts[2]), int(parts[3]))
        elif len(parts) == 2 and parts[0] == "deleted":
            deleted.add(int(parts[1]))
        elif len(parts) == 2 and parts[0] == "deleting":
            deleting.add(int(parts[1]))
        elif len(parts) == 2 and parts[0] == "model":
            models.add(int(parts[1]))
    return images, deleted, deleting, models


def test_kill_9_during_writes_leaves_the_memory_consistent(tmp_path: Path) -> None:
    root = tmp_path / "mem"
    rng = np.random.default_rng(2024)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    images: dict[int, tuple[int, int]] = {}
    deleted: set[int] = set()
    deleting: set[int] = set()  # a deletion the kill may have cut off: either state is right
    models: set[int] = set()
    for k in range(KILLS):
        log = tmp_path / f"writer-{k}.log"
        with open(log, "w") as out:
            proc = subprocess.Popen(
                [sys.executable, str(WRITER), str(root), str(k)], stdout=out, stderr=out, env=env
            )
            try:
                if k >= 2:  # the first two die while opening (or creating) the memory
                    _wait_for(log, "ready")
                    _wait_for(log, "image ")  # then let it write, and kill it at a random moment
                time.sleep(float(rng.uniform(0.0, 0.3)))
            finally:
                proc.send_signal(signal.SIGKILL)
                proc.wait()
        assert proc.returncode == -signal.SIGKILL, log.read_text()
        new_images, new_deleted, new_deleting, new_models = _committed(log)
        images.update(new_images)
        deleted |= new_deleted
        deleting |= new_deleting
        models |= new_models

        with Memory.open(root) as mem:
            assert [tuple(r) for r in mem._conn.execute("PRAGMA integrity_check")] == [("ok",)]
            assert mem.check() == []
            present = {i.id for i in mem.images("reminiscence")}
            assert set(images) - deleted - deleting <= present, "a committed image was lost"
            assert not (deleted & present), "a committed deletion was undone"
            assert models <= {m.id for m in mem.models()}
            table = mem.node_table()
            if len(table):
                # every node's embedding file loads and holds what the writer wrote for it
                expected = (table.image_ids + table.embedding_rows / 1000).astype(np.float32)
                np.testing.assert_array_equal(
                    table.embeddings(), np.repeat(expected[:, None], DIM, axis=1)
                )
            deleted |= deleting - present  # settled now
            deleting &= present
            for image_id, (first, last) in images.items():
                if image_id not in present:
                    continue
                mine = table.ids[table.image_ids == image_id]
                assert mine.tolist() == list(range(first, last + 1))
                assert (table.sources[table.image_ids == image_id] == "propagated").all()
            for image_id in present:
                assert mem.image_bytes(image_id).startswith(b"\x89PNG")
            mem.collect_garbage(min_age=0)  # orphans of the kill go; nothing referenced does
            assert mem.check() == []
    assert len(images) >= KILLS - 2, "the writer hardly wrote anything before being killed"
