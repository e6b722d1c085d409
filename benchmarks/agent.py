"""`pga bench agent`: the dialogue agent end to end, as a person would use it.

* teach-to-ready: from "this is my …" (object on the show spot) to the reply, with A = 10
  views, the N = 400 Reminiscence of the home, propagation and fine-tuning — in REAL TIME
  (the sim node steps physics at wall-clock speed, as a real arm moves);
* fetch latency: from the fetch utterance to the arm moving (the robot's own state stream);
* fetch success over scripted fetches in heterogeneous and homogeneous tables: the named
  object ends on the handover tray (sim truth, for scoring only); and again where the agent
  asked "is it this one?" about a boxed candidate, after the person answers it truthfully
  (yes when the box is on the named object — sim truth standing in for the person's eyes).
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


def asked_about(svc, replies: list, shown: list):
    """The pixel box of the one candidate the agent's last reply asks a yes/no question about
    ("is it this one?"), or None: no question, or another kind ("which one?")."""
    from agent.dialogue import ASK_LABEL, State

    if not replies or not replies[-1].asks or svc.dialogue.state != State.CONFIRMING:
        return None
    boxed = [e.boxes for e in shown if len(e.boxes) == 1 and e.boxes[0][1] == ASK_LABEL]
    return boxed[-1][0][0] if boxed else None


def box_shows(robot, box, name: str) -> bool:
    """Whether `box` (pixels) is on the sim object `name` (IoU > 0.5 with its true box)."""
    from skills.boxes import iou

    truth = [o for o in robot.sim_objects(boxes=True) if o["name"] == name and "box" in o]
    return bool(truth) and iou(box, truth[0]["box"]) > 0.5


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench agent", description=__doc__)
    parser.add_argument("--household", default="demo")
    parser.add_argument("-n", type=int, default=400, help="Reminiscence tables")
    parser.add_argument("--fetches", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from agent.core import AgentConfig
    from agent.events import ImageShown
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
            shown: list = []
            svc.bus.subscribe(lambda e: shown.append(e) if isinstance(e, ImageShown) else None)

            def on_tray(name: str) -> bool:
                pos = {o["name"]: o["pos"] for o in svc.robot.sim_objects()}[name]
                return math.dist(pos[:2], tray[:2]) < TRAY_RADIUS

            for k in range(args.fetches):
                obj = objects[k % len(objects)]
                kind = ("heterogeneous", "homogeneous")[k % 2]
                svc.robot.sim_reset(kind, 61_000 + k, include=[obj["instance"]])
                svc.dialogue.speaker = obj["owner"]
                shown.clear()
                replies, latency = timed_turn(svc, f"bring me my {obj['name']}")
                ok = on_tray(obj["instance"])
                if latency is not None:
                    latencies.append(latency)
                row = {
                    "kind": kind,
                    "object": obj["instance"],
                    "ok": ok,
                    "reply": replies[-1].text if replies else "",
                }
                box = asked_about(svc, replies, shown)
                if box is not None:  # "is it this one?": the person looks and answers
                    right = box_shows(svc.robot, box, obj["instance"])
                    answer = svc.say("yes" if right else "no")
                    row.update(asked=True, asked_right=right, answer=answer[-1].text)
                row["ok_answered"] = on_tray(obj["instance"])
                outcomes.append(row)
                progress(k + 1, args.fetches, "fetches")
        lat = spread(latencies)
        metrics["fetch_to_moving_median_s"] = round(lat["median"], 2)
        metrics["fetch_to_moving_p90_s"] = round(lat["p90"], 2)
        for kind in ("heterogeneous", "homogeneous"):
            sel = [o["ok"] for o in outcomes if o["kind"] == kind]
            metrics[f"fetch_success_{kind}"] = round(statistics.mean(sel), 3) if sel else 0.0
        metrics["fetch_success"] = round(statistics.mean(o["ok"] for o in outcomes), 3)
        metrics["fetch_success_answered"] = round(
            statistics.mean(o["ok_answered"] for o in outcomes), 3
        )
        asked = [o for o in outcomes if o.get("asked")]
        metrics["asked_is_it_this_one"] = round(len(asked) / len(outcomes), 3)
        metrics["asked_about_the_right_one"] = (
            round(statistics.mean(o["asked_right"] for o in asked), 3) if asked else 0.0
        )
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
        "tables (fast physics). fetch_success_answered: the same after the person answers "
        'the agent\'s "is it this one?" truthfully (the box on the named object: sim truth '
        "standing in for their eyes); asked_is_it_this_one: share of fetches with that "
        "question, asked_about_the_right_one: share of those whose box was the object. "
        '"Which one?" questions stay unanswered (failures in both).'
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
