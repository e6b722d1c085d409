"""`pga bench agent`: the dialogue agent end to end, as a person would use it.

* teach-to-ready: from "this is my …" (object on the show spot) to the reply, with A = 10
  views, the N = 400 Reminiscence of the home, propagation and fine-tuning — in REAL TIME
  (the sim node steps physics at wall-clock speed, as a real arm moves);
* fetch latency: from the fetch utterance to the arm moving (the robot's own state stream);
* fetch success over scripted fetches in heterogeneous and homogeneous tables: the named
  object ends on the handover tray (sim truth, for scoring only).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shutil
import statistics
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from benchmarks import results
from benchmarks.cli import command_line
from benchmarks.common import progress, spread

NEW_OBJECT = ("book_10", "recipe book")  # taught during the benchmark (not taught before)
TRAY_RADIUS = 0.09  # [m]


def moving_after(
    robot, t0: float, timeout: float = 30.0, done: threading.Event | None = None
) -> float | None:
    """Seconds from t0 until the robot's state stream says it is moving; None when it did not
    within `timeout`, or before `done` was set (by the caller, when the turn ended)."""
    seen = done if done is not None else threading.Event()
    when: list[float] = []

    def on_state(sample) -> None:
        if not seen.is_set() and b'"moving": true' in sample.payload.to_bytes():
            when.append(time.monotonic())
            seen.set()

    sub = robot.session.declare_subscriber(robot.keys.state, on_state)
    try:
        seen.wait(timeout)
    finally:
        sub.undeclare()
    return when[0] - t0 if when else None


def timed_turn(svc, utterance: str, timeout: float = 30.0) -> tuple[list, float | None]:
    """One turn's replies, and seconds from the utterance to the arm moving (None when it
    never moved during the turn: a fetch that asks back)."""
    t0, turn_over, out = time.monotonic(), threading.Event(), {}
    watcher = threading.Thread(
        target=lambda: out.update(latency=moving_after(svc.robot, t0, timeout, done=turn_over))
    )
    watcher.start()
    try:
        replies = svc.say(utterance)
    finally:
        turn_over.set()
        watcher.join()
    return replies, out.get("latency")


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench agent", description=__doc__)
    parser.add_argument("--household", default="demo")
    parser.add_argument("-n", type=int, default=400, help="Reminiscence tables")
    parser.add_argument("--fetches", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from agent.core import AgentConfig
    from agent.service import AgentService, ServiceConfig
    from benchmarks.home import build_home

    home = build_home(args.household, n=args.n, seed=args.seed)
    work = Path(tempfile.mkdtemp(prefix="pga-bench-agent-"))
    shutil.copytree(home.memory_dir, work / "memory")
    metrics: dict[str, float] = {}
    try:
        # 1. teach-to-ready, real time.
        cfg = ServiceConfig(
            household=args.household,
            memory=work / "memory",
            fast=False,
            reminiscence=0,
            agent=AgentConfig(views=10),
        )
        with AgentService(cfg) as svc:
            svc.agent.warm_up()
            svc.robot.sim_reset("sparse", 60_000)
            svc.robot.sim_place(NEW_OBJECT[0], spot="show")
            t0 = time.monotonic()
            replies = svc.say(f"this is my {NEW_OBJECT[1]}")
            teach_s = time.monotonic() - t0
            metrics["teach_to_ready_seconds"] = round(teach_s, 1)
            metrics["teach_ok"] = float(any("Got it" in r.text for r in replies))
            print(f"teach: {teach_s:.1f} s — {replies[-1].text if replies else ''}")
        # 2. fetch latency and success, fast physics.
        cfg = dataclasses.replace(cfg, fast=True)
        latencies: list[float] = []
        outcomes: list[dict] = []
        objects = list(home.objects.values())
        with AgentService(cfg) as svc:
            svc.agent.warm_up()
            tray = svc.robot.description()["handover_spot"]
            for k in range(args.fetches):
                obj = objects[k % len(objects)]
                kind = ("heterogeneous", "homogeneous")[k % 2]
                svc.robot.sim_reset(kind, 61_000 + k, include=[obj["instance"]])
                svc.dialogue.speaker = obj["owner"]
                replies, latency = timed_turn(svc, f"bring me my {obj['name']}")
                pos = {o["name"]: o["pos"] for o in svc.robot.sim_objects()}[obj["instance"]]
                ok = math.dist(pos[:2], tray[:2]) < TRAY_RADIUS
                if latency is not None:
                    latencies.append(latency)
                outcomes.append(
                    {
                        "kind": kind,
                        "object": obj["instance"],
                        "ok": ok,
                        "reply": replies[-1].text if replies else "",
                    }
                )
                progress(k + 1, args.fetches, "fetches")
        lat = spread(latencies)
        metrics["fetch_to_moving_median_s"] = round(lat["median"], 2)
        metrics["fetch_to_moving_p90_s"] = round(lat["p90"], 2)
        for kind in ("heterogeneous", "homogeneous"):
            sel = [o["ok"] for o in outcomes if o["kind"] == kind]
            metrics[f"fetch_success_{kind}"] = round(statistics.mean(sel), 3) if sel else 0.0
        metrics["fetch_success"] = round(statistics.mean(o["ok"] for o in outcomes), 3)
        metrics["fetches"] = len(outcomes)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    notes = (
        f"Household `{args.household}` with its N = {args.n} Reminiscence and every personal "
        f'object taught; teach-to-ready teaches one more (`{NEW_OBJECT[0]}` as "my '
        f'{NEW_OBJECT[1]}") with A = 10 views on a real-time sim node (arm motions take their '
        "real duration), then propagation and fine-tuning. Fetch latency: utterance to the "
        "first robot state with `moving: true`. Fetch success: the named object ends on the "
        "handover tray, over scripted fetches alternating heterogeneous and homogeneous "
        "tables (fast physics)."
    )
    targets = {
        "teach_to_ready_seconds": results.Target("<=", 60.0),
        "fetch_to_moving_median_s": results.Target("<=", 1.5),
    }
    res = results.BenchResult(
        "agent", args.seed, metrics, targets, notes, details={"outcomes": outcomes}
    )
    path = results.write(res, command_line("agent", argv))
    for k, v in metrics.items():
        print(f"{k:>28}: {v}")
    print(f"wrote {path}")
    return 0
