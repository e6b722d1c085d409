"""`pga bench grasp`: pick success over every category, sparse and cluttered tables.

Each trial lays a seeded table in the sim node, takes one camera frame, runs the object
proposals, and picks one object through `Grasper.pick` with the proposal's points — the same
path the agent uses. Sim truth chooses which object to try (round-robin over categories) and
scores the result: success = the object's true position rose >= 10 cm and it is still held
after 2 s more. The method never sees truth.
"""

from __future__ import annotations

import argparse
import collections
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from benchmarks import results
from benchmarks.cli import command_line
from benchmarks.common import iou, progress, spread

LIFT_SUCCESS = 0.10  # [m] the criterion
HOLD_TIME = 2.0  # [s] held this long after the lift
# The target's proposal: among the proposals that overlap the target more than any other
# object's true box, the one with the highest IoU, if it reaches this. (Before 2026-12-14 any
# proposal at IoU >= 0.3 could be taken, even another object's exact box that the target
# overlapped: a toothbrush lying against a glasses case was "picked" as the glasses case.)
MATCH_IOU = 0.3


def own_proposal(props, truth: list[dict], name: str) -> tuple[float, Any]:
    """(IoU, proposal) of the target `name`'s proposal (see MATCH_IOU; the caller checks the
    IoU against it); (0.0, None) when no proposal overlaps it more than another object."""
    boxed = [o for o in truth if "box" in o]
    target = next(o for o in boxed if o["name"] == name)
    scored = [
        (iou(p.box, target["box"]), p)
        for p in props
        if max(boxed, key=lambda o, b=p.box: iou(b, o["box"]))["name"] == name
    ]
    return max(scored, key=lambda t: t[0], default=(0.0, None))


def _hold(robot, seconds: float) -> None:
    from skills import protocol as P

    q = np.asarray(robot.state().q)
    robot.execute(P.JointTrajectory(np.array([0.0, seconds]), np.stack([q, q]), np.zeros((2, 6))))


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench grasp", description=__doc__)
    parser.add_argument("--picks", type=int, default=200)
    parser.add_argument("--households", default="demo,kim,garcia")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from agent.simproc import start_sim
    from skills.grasp import Grasper, GraspError
    from skills.proposals import propose
    from skills.robot import RobotClient

    households = args.households.split(",")
    per_house = [args.picks // len(households) + (i < args.picks % len(households))
                 for i in range(len(households))]  # fmt: skip
    outcomes: list[dict] = []
    wall_times, sim_times = [], []
    done = 0
    for house, n in zip(households, per_house, strict=True):
        with (
            start_sim("--fast", "--household", house, robot="bench") as node,
            RobotClient("bench", [node.endpoint]) as robot,
        ):
            robot.wait_until_ready()
            grasper = Grasper(robot)
            rr = 0
            seed = args.seed * 1000
            while sum(o["household"] == house for o in outcomes) < n:
                kind = ("sparse", "cluttered")[seed % 2]
                robot.sim_reset(kind, seed)
                seed += 1
                frame = robot.camera()
                props = propose(frame)
                truth = {o["name"]: o for o in robot.sim_objects(boxes=True) if o["on_table"]}
                # Round-robin over categories present; within one, the object seen best.
                cats = sorted({o["category"] for o in truth.values()})
                cat = cats[rr % len(cats)]
                rr += 1
                candidates = [o for o in truth.values() if o["category"] == cat and "box" in o]
                if not candidates:
                    continue
                target = max(
                    candidates,
                    key=lambda o: (o["box"][2] - o["box"][0]) * (o["box"][3] - o["box"][1]),
                )
                record = {"household": house, "kind": kind, "seed": seed - 1,
                          "object": target["name"], "category": cat}  # fmt: skip
                best_iou, prop = own_proposal(props, list(truth.values()), target["name"])
                if prop is None or best_iou < MATCH_IOU:
                    record |= {"success": False, "reason": "not_detected"}
                    outcomes.append(record)
                    done += 1
                    progress(done, args.picks, "picks")
                    continue
                z0 = truth[target["name"]]["pos"][2]
                t_sim, t_wall = robot.state().time, time.perf_counter()
                try:
                    pick = grasper.pick(prop.points, scene=frame)
                    record["attempts"] = pick.attempts
                    _hold(robot, HOLD_TIME)
                    now = {o["name"]: o for o in robot.sim_objects()}[target["name"]]
                    lifted = now["pos"][2] - z0
                    ok = bool(now["held"]) and lifted >= LIFT_SUCCESS
                    reason = "" if ok else ("dropped" if not now["held"] else "low")
                    record |= {"success": ok, "lifted": round(lifted, 4), "reason": reason}
                    if ok:
                        wall_times.append(time.perf_counter() - t_wall)
                        sim_times.append(robot.state().time - t_sim - HOLD_TIME)
                except GraspError as exc:
                    record |= {"success": False, "reason": exc.reason, "message": str(exc)}
                outcomes.append(record)
                done += 1
                progress(done, args.picks, "picks")

    n = len(outcomes)
    success = sum(o["success"] for o in outcomes)
    reasons = collections.Counter(o["reason"] for o in outcomes if not o["success"])
    by_cat: dict[str, list[bool]] = collections.defaultdict(list)
    for o in outcomes:
        by_cat[o["category"]].append(o["success"])
    by_kind: dict[str, list[bool]] = collections.defaultdict(list)
    for o in outcomes:
        by_kind[o["kind"]].append(o["success"])
    wall, sim = spread(wall_times), spread(sim_times)
    metrics: dict[str, float] = {
        "picks": n,
        "pick_success_rate": round(success / n, 4),
        "seconds_per_pick_sim_median": round(sim["median"], 2),
        "seconds_per_pick_sim_p10": round(sim["p10"], 2),
        "seconds_per_pick_sim_p90": round(sim["p90"], 2),
        "seconds_per_pick_wall_median": round(wall["median"], 2),
        "seconds_per_pick_wall_p10": round(wall["p10"], 2),
        "seconds_per_pick_wall_p90": round(wall["p90"], 2),
        "categories": len(by_cat),
    }
    for kind, v in sorted(by_kind.items()):
        metrics[f"success_{kind}"] = round(sum(v) / len(v), 4)
    for reason, count in sorted(reasons.items()):
        metrics[f"failures_{reason}"] = count
    table = "\n".join(
        f"| {c} | {len(v)} | {sum(v) / len(v):.0%} |" for c, v in sorted(by_cat.items())
    )
    notes = (
        "Success = the object rose >= 10 cm and is still held 2 s later (sim truth, scoring "
        "only); the pick itself sees only the camera frame's proposal. `not_detected`: no "
        f"proposal overlapped the target's true box (IoU >= {MATCH_IOU}) more than any other "
        "object's. Wall time is in `--fast` "
        "mode (physics as fast as the CPU allows); sim time is what the arm takes.\n\n"
        "| category | picks | success |\n|---|---|---|\n" + table
    )
    res = results.BenchResult(
        "grasp", args.seed, metrics,
        targets={"pick_success_rate": results.Target(">=", 0.95)},
        notes=notes, details={"outcomes": outcomes},
    )  # fmt: skip
    path = results.write(res, command_line("grasp", argv))
    for k, v in metrics.items():
        print(f"{k:>32}: {v}")
    print(f"wrote {path}")
    return 0
