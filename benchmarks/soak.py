"""Soak: teach / fetch / forget cycles in the fast sim, watching for slow leaks.

One cycle, on the taught base memory (40 tables, 4 objects) and one agent service:
1. a sparse table with `book_10` on the show spot; "this is my recipe book" — capture with
   `views` views, propagation over the memory, fine-tuning (`epochs`, at most
   `finetune_seconds`);
2. "bring me my recipe book" — grounding, pick, hand-over onto the tray (timed);
3. "forget my recipe book", "yes" — forgotten, the grounder re-trained on what remains.

Measured per cycle: resident memory (RSS, /proc/self/status), open file descriptors
(/proc/self/fd), live threads (`threading.enumerate()`), the fetch turn's duration. Growth is
the last measurement against the first (after a warm-up cycle, so the models' one-off loads
are not counted); slowdown is the median of the last 20 fetch turns against the first 20.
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

from benchmarks.crash import base_memory

INSTANCE, NAME = "book_10", "recipe book"
WINDOW = 20  # fetches compared, first against last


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
                fetched = " ".join(r.text for r in svc.say(f"bring me my {NAME}"))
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
                        "cycle_s": round(time.monotonic() - t0, 2),
                        "rss": rss_bytes(),
                        "fds": open_fds(),
                        "threads": threading.active_count(),
                        "objects": len(svc.memory.list_objects()),
                    }
                )
                r = rows[-1]
                echo(f"  cycle {k:>3}: teach {r['teach_s']:5.1f} s, fetch {r['fetch_s']:5.1f} s"
                     f" ({'ok' if r['fetch_ok'] else 'missed'}), rss {r['rss'] / 2**20:6.0f} MB,"
                     f" fds {r['fds']}, threads {r['threads']}")  # fmt: skip
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {"metrics": soak_metrics(rows[1:]), "cycles": rows}


def soak_metrics(rows: list[dict]) -> dict[str, float]:
    if not rows:
        return {}
    first, last = rows[0], rows[-1]
    w = min(WINDOW, max(1, len(rows) // 2))
    f_first = statistics.median(r["fetch_s"] for r in rows[:w])
    f_last = statistics.median(r["fetch_s"] for r in rows[-w:])
    return {
        "soak_cycles": len(rows),
        "soak_rss_first_mb": round(first["rss"] / 2**20, 1),
        "soak_rss_last_mb": round(last["rss"] / 2**20, 1),
        "soak_rss_growth": round(last["rss"] / first["rss"] - 1.0, 4),
        "soak_fd_growth": last["fds"] - first["fds"],
        "soak_thread_growth": last["threads"] - first["threads"],
        "soak_fetch_first_s": round(f_first, 2),
        "soak_fetch_last_s": round(f_last, 2),
        "soak_fetch_slowdown": round(f_last / f_first - 1.0, 4),
        "soak_teach_ok": round(statistics.mean(r["teach_ok"] for r in rows), 3),
        "soak_fetch_ok": round(statistics.mean(r["fetch_ok"] for r in rows), 3),
        "soak_forget_ok": round(statistics.mean(r["forget_ok"] for r in rows), 3),
        "soak_cycle_seconds_median": round(statistics.median(r["cycle_s"] for r in rows), 1),
    }
