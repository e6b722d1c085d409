"""`pga bench capture`: rotate-and-capture crops and putting the object back.

Each trial puts one household object on the show spot of a sparse table, takes a camera
frame, finds the proposal on the show spot (as the agent does before grounding), and runs
`rotate_and_capture` with it. Sim truth scores each view's crop (IoU with the object's true
visible box, read right after the view) and where the object ended up; the method never sees
truth.
"""

from __future__ import annotations

import argparse
import collections
import math
import time
from collections.abc import Sequence

import numpy as np

from benchmarks import results
from benchmarks.cli import command_line
from benchmarks.common import iou, progress, spread

CROP_IOU = 0.5  # a view's crop "covers the object" at IoU >= 0.5 with its true box
RETURN_TOLERANCE = 0.03  # [m] "returned to within 3 cm of where it was"
SHOW_SPOT = (0.33, 0.0)  # [m] where the person puts the object (the robot description has it)


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench capture", description=__doc__)
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--views", type=int, default=10, help="A, views per object")
    parser.add_argument("--households", default="demo,kim,garcia")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from agent.simproc import start_sim
    from skills.capture import rotate_and_capture
    from skills.grasp import Grasper, GraspError
    from skills.proposals import propose
    from skills.robot import RobotClient, RobotError
    from world.household import load_household

    houses = args.households.split(",")
    trials: list[dict] = []
    view_ious: list[float] = []
    wall, simt = [], []
    done = 0
    for h_i, house in enumerate(houses):
        names = load_household(house).instance_names
        n_here = args.trials // len(houses) + (h_i < args.trials % len(houses))
        rng = np.random.default_rng(args.seed + h_i)
        chosen = [names[int(i)] for i in rng.permutation(len(names))[:n_here]]
        with (
            start_sim("--fast", "--household", house, robot="bench") as node,
            RobotClient("bench", [node.endpoint]) as robot,
        ):
            robot.wait_until_ready()
            grasper = Grasper(robot)
            for t, name in enumerate(chosen):
                robot.sim_reset("sparse", args.seed * 1000 + t)
                robot.sim_place(name, spot="show")
                before = {o["name"]: o for o in robot.sim_objects()}[name]["pos"]
                frame = robot.camera()
                props = propose(frame)
                record: dict = {"household": house, "object": name}
                near = [p for p in props if math.dist(p.centroid[:2], SHOW_SPOT) < 0.06]
                if not near:
                    record |= {"ok": False, "reason": "not_detected"}
                    trials.append(record)
                    done += 1
                    progress(done, args.trials, "captures")
                    continue
                prop = min(near, key=lambda p: math.dist(p.centroid[:2], SHOW_SPOT))
                ious: list[float] = []

                def score(view, name=name, ious=ious) -> None:
                    truth = {o["name"]: o for o in robot.sim_objects(boxes=True)}[name]
                    ious.append(iou(view.box, truth["box"]) if "box" in truth else 0.0)

                t_wall, t_sim = time.perf_counter(), robot.state().time
                try:
                    res = rotate_and_capture(
                        grasper, prop.points, args.views, on_view=score, scene=frame
                    )
                except (GraspError, RobotError) as exc:
                    record |= {"ok": False, "reason": getattr(exc, "reason", "robot"),
                               "message": str(exc)}  # fmt: skip
                    trials.append(record)
                    done += 1
                    progress(done, args.trials, "captures")
                    robot.sim_reset("sparse", 0)
                    continue
                wall.append(time.perf_counter() - t_wall)
                simt.append(robot.state().time - t_sim)
                after = {o["name"]: o for o in robot.sim_objects()}[name]["pos"]
                moved = math.dist(before[:2], after[:2])
                view_ious += ious + [0.0] * res.failed_views
                record |= {
                    "ok": True,
                    "views": len(res.views),
                    "failed_views": res.failed_views,
                    "ious": [round(v, 3) for v in ious],
                    "returned_error": round(moved, 4),
                }
                trials.append(record)
                done += 1
                progress(done, args.trials, "captures")

    ok = [t for t in trials if t["ok"]]
    n_views_expected = len(trials) * args.views
    covered = sum(v >= CROP_IOU for v in view_ious)
    returned = sum(t["returned_error"] <= RETURN_TOLERANCE for t in ok)
    reasons = collections.Counter(t["reason"] for t in trials if not t["ok"])
    w, s = spread(wall), spread(simt)
    metrics: dict[str, float] = {
        "trials": len(trials),
        "captures_completed": len(ok),
        # Views of failed captures count as not covered: the rate is over all planned views.
        "views_crop_covers_object": round(covered / max(n_views_expected, 1), 4),
        "views_crop_covers_object_of_completed": round(covered / max(len(view_ious), 1), 4),
        "object_returned_within_3cm": round(returned / max(len(trials), 1), 4),
        "median_view_iou": round(float(np.median(view_ious)) if view_ious else 0.0, 3),
        "seconds_per_capture_sim_median": round(s["median"], 1),
        "seconds_per_capture_wall_median": round(w["median"], 1),
    }
    for reason, count in sorted(reasons.items()):
        metrics[f"failures_{reason}"] = count
    notes = (
        f"A = {args.views} views per object, {len(trials)} objects from households "
        f"{', '.join(houses)} put on the show spot of a sparse table. A view's crop covers the "
        f"object when its IoU with the object's true visible box is >= {CROP_IOU}; both rates "
        "count failed captures as misses. Wall time in `--fast` mode."
    )
    res = results.BenchResult(
        "capture", args.seed, metrics,
        targets={
            "views_crop_covers_object": results.Target(">=", 0.95),
            "object_returned_within_3cm": results.Target(">=", 0.95),
        },
        notes=notes, details={"trials": trials},
    )  # fmt: skip
    path = results.write(res, command_line("capture", argv))
    for k, v in metrics.items():
        print(f"{k:>40}: {v}")
    print(f"wrote {path}")
    return 0
