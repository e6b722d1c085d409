"""The agent process of the crash harness (`benchmarks.crash`): start, report, act, get killed.

    python -m benchmarks.crash_child --memory DIR --connect ENDPOINT --events FILE \\
        --action teach|fetch|none [--seed N]

It starts an `AgentService` on the robot node at ENDPOINT (the node outlives this process,
as a real robot outlives its agent), so the start does everything a restart after a crash
does: the memory opens, an interrupted teach is rolled back, the arm is brought home. It then
writes one JSON line `{"ev": "ready", ...}` to FILE — what the restart found and what the
person was told — performs the action, writing each progress event, and `{"ev": "done"}`.
The harness SIGKILLs it at a moment of its choosing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path

TEACH = ("book_10", "recipe book")  # instance shown, name given (taught and killed)
FETCH = ("mug_03", "coffee mug")  # an object the base memory knows (fetched and killed)
SPEAKER = "Alex"


def fixed_counts(memory) -> list[dict]:
    """Every object with the nodes a person labelled for it (taught / view / corrected)."""
    table = memory.node_table()
    users = {u.id: u.name for u in memory.list_users()}
    out = []
    for o in memory.list_objects():
        mine = (table.labels == o.id) & table.fixed
        out.append(
            {
                "id": o.id,
                "name": o.name,
                "owner": users.get(o.owner, "?"),
                "fixed_nodes": int(mine.sum()),
            }
        )
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.crash_child")
    parser.add_argument("--memory", required=True)
    parser.add_argument("--connect", required=True)
    parser.add_argument("--events", required=True)
    parser.add_argument("--action", choices=("teach", "fetch", "none"), default="none")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--views", type=int, default=2)
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--finetune-seconds", type=float, default=3.0)
    args = parser.parse_args(argv)
    with Path(args.events).open("a", buffering=1) as out:

        def emit(ev: str, **fields: object) -> None:
            row = {"ev": ev, "t": time.time(), "pid": os.getpid(), **fields}
            out.write(json.dumps(row) + "\n")
            out.flush()

        _run(args, emit)
    return 0


def _run(args: argparse.Namespace, emit) -> None:
    from agent.core import AgentConfig
    from agent.events import Progress
    from agent.service import AgentService, ServiceConfig

    t0 = time.monotonic()
    cfg = ServiceConfig(
        household="demo",
        memory=Path(args.memory),
        connect=args.connect,
        speaker=SPEAKER,
        reminiscence=0,
        agent=AgentConfig(
            views=args.views,
            finetune_epochs=args.epochs,
            finetune_seconds=args.finetune_seconds,
            seed=args.seed,
        ),
    )
    with AgentService(cfg) as svc:
        assert svc.memory is not None and svc.robot is not None and svc.dialogue is not None
        problems = svc.memory.check()
        unfinished = len(svc.memory.unfinished_teaches())
        notices = list(svc.dialogue.notices)
        first = [r.text for r in svc.say("what do you know?")]  # notices are said first
        state = svc.robot.state()
        home = svc.robot.description().get("home") or []
        home_err = max((abs(a - b) for a, b in zip(state.q, home, strict=False)), default=math.inf)
        emit("ready", seconds=round(time.monotonic() - t0, 2), problems=problems,
             unfinished=unfinished, interrupted=svc.interrupted, notices=notices,
             first_replies=first, objects=fixed_counts(svc.memory), home_error=home_err,
             moving=state.moving, holding=state.holding)  # fmt: skip
        svc.bus.subscribe(
            lambda e: (
                emit("progress", task=e.task, message=e.message)
                if isinstance(e, Progress)
                else None
            )
        )
        robot = svc.robot
        if args.action == "teach":
            if svc.memory.find_object(svc.memory.ensure_user(SPEAKER).id, TEACH[1]) is not None:
                svc.say(f"forget my {TEACH[1]}")
                svc.say("yes")
                emit("forgot", name=TEACH[1])
            robot.sim_reset("sparse", 70_000 + args.seed)
            robot.sim_place(TEACH[0], spot="show")
            emit("action", what="teach")
            replies = svc.say(f"this is my {TEACH[1]}")
        elif args.action == "fetch":
            robot.sim_reset("heterogeneous", 71_000 + args.seed, include=[FETCH[0]])
            emit("action", what="fetch")
            replies = svc.say(f"bring me my {FETCH[1]}")
            if svc.dialogue.pending is not None:  # "… the one on the left or …?": the fetch
                emit("asked", replies=[r.text for r in replies])  # is what is killed
                replies = svc.say("the first one")
        else:
            replies = []
        emit("done", replies=[r.text for r in replies], objects=fixed_counts(svc.memory))
        if args.action != "none":
            time.sleep(3600)  # wait to be killed (the harness always kills)


if __name__ == "__main__":
    raise SystemExit(main())
