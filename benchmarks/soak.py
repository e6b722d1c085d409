"""Soak: teach / fetch / forget cycles in the fast sim, watching for slow leaks.

One cycle, on the taught base memory (40 tables, 4 objects) and one agent service:
1. a sparse table with `book_10` on the show spot; "this is my recipe book" — capture with
   `views` views, propagation over the memory, fine-tuning (`epochs`, at most
   `finetune_seconds`);
2. "bring me my recipe book" — grounding, pick, hand-over onto the tray (timed);
3. "forget my recipe book", "yes" — forgotten, the grounder re-trained on what remains.

Measured per cycle: resident memory (RSS, /proc/self/status), open file descriptors
(/proc/self/fd), live threads (`threading.active_count()`), the fetch latency (utterance to
the arm moving, on the robot's state stream, as in `pga bench agent`) and the fetch turn's
duration. Growth is the last measurement against the first (after a warm-up cycle, so the
models' one-off loads are not counted); slowdown is the median latency of the last 20 fetches
that moved the arm against the first 20. The turn's duration depends on the outcome (a
hand-over takes 5-30 s, a question back 0.5 s), so it is compared only over fetches that ended
on the tray, as information.
"""

from __future__ import annotations

import gc
import os
import shutil
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

from benchmarks.agent import timed_turn
from benchmarks.crash import base_memory

INSTANCE, NAME = "book_10", "recipe book"
WINDOW = 20  # fetches compared, first against last
FETCH_TIMEOUT_S = 60.0


def rss_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    return 0


def open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def soak(
    cycles: int,
    views: int = 1,
    epochs: int = 1,
    finetune_seconds: float = 1.0,
    echo: Callable[[str], None] = print,
) -> dict:
    from agent.core import AgentConfig
    from agent.service import AgentService, ServiceConfig

    work = Path(tempfile.mkdtemp(prefix="pga-soak-"))
    memory = base_memory(work / "memory")
    cfg = ServiceConfig(
        household="demo",
        memory=memory,
        fast=True,
        speaker="Alex",
        reminiscence=0,
        agent=AgentConfig(views=views, finetune_epochs=epochs, finetune_seconds=finetune_seconds),
    )
    rows: list[dict] = []
    try:
        with AgentService(cfg) as svc:
            svc.agent.warm_up()
            robot = svc.robot
            for k in range(cycles + 1):  # cycle 0 warms up (first grasp, first fine-tune)
                t0 = time.monotonic()
                robot.sim_reset("sparse", 73_000 + k % 10)
                robot.sim_place(INSTANCE, spot="show")
                taught = " ".join(r.text for r in svc.say(f"this is my {NAME}"))
                t1 = time.monotonic()
                replies, latency = timed_turn(svc, f"bring me my {NAME}", FETCH_TIMEOUT_S)
                fetched = " ".join(r.text for r in replies)
                t2 = time.monotonic()
                svc.say(f"forget my {NAME}")
                forgot = " ".join(r.text for r in svc.say("yes"))
                gc.collect()
                rows.append(
                    {
                        "cycle": k,
                        "teach_ok": "Got it" in taught,
                        "fetch_ok": "Here's" in fetched,
                        "forget_ok": "forgotten" in forgot,
                        "teach_s": round(t1 - t0, 2),
                        "fetch_s": round(t2 - t1, 2),
                        "moving_s": None if latency is None else round(latency, 3),
                        "cycle_s": round(time.monotonic() - t0, 2),
                        "rss": rss_bytes(),
                        "fds": open_fds(),
                        "threads": threading.active_count(),
                        "objects": len(svc.memory.list_objects()),
                    }
                )
                r = rows[-1]
                moved = "-" if latency is None else f"{latency:.2f} s"
                echo(f"  cycle {k:>3}: teach {r['teach_s']:5.1f} s, fetch {r['fetch_s']:5.1f} s"
                     f" ({'ok' if r['fetch_ok'] else 'missed'}, moving after {moved}),"
                     f" rss {r['rss'] / 2**20:6.0f} MB,"
                     f" fds {r['fds']}, threads {r['threads']}")  # fmt: skip
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"metrics": soak_metrics(rows[1:]), "cycles": rows}


def _first_last(values: list[float]) -> tuple[float, float] | None:
    """Medians of the first and last `WINDOW` values (half of them each when fewer)."""
    if not values:
        return None
    w = min(WINDOW, max(1, len(values) // 2))
    return statistics.median(values[:w]), statistics.median(values[-w:])


def soak_metrics(rows: list[dict]) -> dict[str, float]:
    if not rows:
        return {}
    first, last = rows[0], rows[-1]
    out: dict[str, float] = {}
    moving = _first_last([r["moving_s"] for r in rows if r.get("moving_s") is not None])
    if moving:
        out |= {
            "soak_fetch_first_s": round(moving[0], 3),
            "soak_fetch_last_s": round(moving[1], 3),
            "soak_fetch_slowdown": round(moving[1] / moving[0] - 1.0, 4),
        }
    turns = _first_last([r["fetch_s"] for r in rows if r["fetch_ok"]])
    if turns:
        out |= {
            "soak_fetch_turn_first_s": round(turns[0], 2),
            "soak_fetch_turn_last_s": round(turns[1], 2),
            "soak_fetch_turn_slowdown": round(turns[1] / turns[0] - 1.0, 4),
        }
    return out | {
        "soak_cycles": len(rows),
        "soak_rss_first_mb": round(first["rss"] / 2**20, 1),
        "soak_rss_last_mb": round(last["rss"] / 2**20, 1),
        "soak_rss_growth": round(last["rss"] / first["rss"] - 1.0, 4),
        "soak_fd_growth": last["fds"] - first["fds"],
        "soak_thread_growth": last["threads"] - first["threads"],
        "soak_teach_ok": round(statistics.mean(r["teach_ok"] for r in rows), 3),
        "soak_fetch_ok": round(statistics.mean(r["fetch_ok"] for r in rows), 3),
        "soak_forget_ok": round(statistics.mean(r["forget_ok"] for r in rows), 3),
        "soak_cycle_seconds_median": round(statistics.median(r["cycle_s"] for r in rows), 1),
    }
