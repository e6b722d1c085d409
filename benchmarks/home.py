"""A taught home for the benchmarks: a memory with the Reminiscence and the owners' objects.

`build_home` drives a sim node exactly as the product does (`agent.learning.remember` and
`teach`), then records — for scoring only — which sim object each node's box shows, by
re-laying each Reminiscence table (the sampler is deterministic) and matching boxes to the
sim's true boxes. Homes are cached on disk by their parameters, so re-running a benchmark
does not redo an hour of robot work; an interrupted build keeps the tables it has captured
(the Reminiscence resumes) and teaches every object again, and a teach that fails (the object
slipped out of the gripper) is rolled back and shown again on another table.
"""

from __future__ import annotations

import hashlib
import json
import logging
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from skills.boxes import iou
from skills.errors import PgaError

log = logging.getLogger(__name__)

CACHE = Path(tempfile.gettempdir()) / "pga-bench-homes"
TEACH_SEED = 90_000  # tables used while teaching, far from Reminiscence / test seeds
MATCH_IOU = 0.5  # a node shows a sim object when its box overlaps the true box this much
TEACH_ATTEMPTS = 3  # a teach that fails (the object slipped) is rolled back and shown again
# Part of the cache key: bump it when what a home holds changes with the code (v2: the
# proposals merge the halves of one plateau, and the sim node clears the show spot, 2026-12-14;
# v3: a small fragment that rises above its neighbour is not a part of it, 2026-12-14).
HOME_VERSION = "v3"


@dataclass
class Home:
    household: str
    memory_dir: Path
    objects: dict[int, dict]  # memory object id -> {"owner", "name", "instance", ...}
    truth: dict[int, str]  # node id -> sim instance it shows ("" = not an object)
    encoder_id: str
    untaught: list[str] = field(default_factory=list)  # personal objects no teach managed


def _progress(fraction: float, message: str) -> None:
    print(f"\r  {fraction:4.0%} {message[:70]:<70}", end="\n" if fraction >= 1 else "",
          file=sys.stderr, flush=True)  # fmt: skip


def node_truth(
    robot, memory, encoder_id: str, teaches: dict[int, tuple[str, dict]]
) -> dict[int, str]:
    """For every node: the sim instance its box shows, or "" (background / merged / part).

    `teaches`: teach session id -> (instance taught, the teach table's true boxes)."""
    from agent.learning import KINDS

    table = memory.node_table(encoder_id=encoder_id)
    truth: dict[int, str] = {}
    images = {img.id: img for img in memory.images()}
    by_image: dict[int, list[int]] = {}
    for r, img in enumerate(table.image_ids):
        by_image.setdefault(int(img), []).append(r)
    for img_id, rows in by_image.items():
        img = images[img_id]
        if img.kind == "view":  # the held object itself (its box was cut by depth)
            for r in rows:
                truth[int(table.ids[r])] = teaches[img.teach_id][0]
            continue
        boxes_truth = teaches[img.teach_id][1] if img.teach_id in teaches else None
        if boxes_truth is None and img.scene:
            house, kind, seed = img.scene.split("/")
            assert kind in KINDS
            robot.sim_reset(kind, int(seed), household=house)
            boxes_truth = {o["name"]: o["box"] for o in robot.sim_objects(boxes=True) if "box" in o}
        for r in rows:
            box = table.boxes[r]
            best = max(((iou(box, b), n) for n, b in (boxes_truth or {}).items()), default=(0, ""))
            truth[int(table.ids[r])] = best[1] if best[0] >= MATCH_IOU else ""
    return truth


def build_home(
    household: str,
    n: int = 400,
    seed: int = 0,
    views: int = 10,
    owners: list[str] | None = None,
    refresh: bool = False,
) -> Home:
    """Reminiscence + every personal object of the household taught once (cached)."""
    from agent.learning import remember, teach
    from agent.simproc import start_sim
    from memory import Memory
    from skills.encoder import load_encoder
    from skills.robot import RobotClient
    from world.household import load_household

    encoder = load_encoder()
    home = load_household(household)
    personal = [p for p in home.personal_objects if owners is None or p.owner in owners]
    key = json.dumps([household, n, seed, views, owners, encoder.encoder_id, HOME_VERSION])
    folder = CACHE / hashlib.sha1(key.encode()).hexdigest()[:12]
    done = folder / "home.json"
    if done.exists() and not refresh:
        info = json.loads(done.read_text())
        return Home(household, folder / "memory", {int(k): v for k, v in info["objects"].items()},
                    {int(k): v for k, v in info["truth"].items()}, encoder.encoder_id,
                    info.get("untaught", []))  # fmt: skip
    if refresh and folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if (folder / "memory").exists():  # an interrupted build: keep its Reminiscence, re-teach
        with Memory.open(folder / "memory") as mem:
            for session in mem.unfinished_teaches():
                mem.rollback_teach(session.id)
            for obj in mem.list_objects():
                mem.forget_object(obj.id)
    objects: dict[int, dict] = {}
    teaches: dict[int, tuple[str, dict]] = {}
    untaught: list[str] = []
    with (
        start_sim("--fast", "--household", household, robot="home") as node,
        RobotClient("home", [node.endpoint]) as robot,
        Memory.open(folder / "memory") as mem,
    ):
        robot.wait_until_ready()
        print(f"{household}: Reminiscence of {n} tables", file=sys.stderr)
        remember(robot, mem, encoder, household, n=n, seed=seed, progress=_progress)
        for k, p in enumerate(personal):
            print(f"{household}: teaching {p.owner}'s {p.name}", file=sys.stderr)
            for attempt in range(TEACH_ATTEMPTS):  # as a person would show it again
                seed = TEACH_SEED + k + 1000 * attempt
                robot.sim_reset("sparse", seed, household=household)
                robot.sim_place(p.instance, spot="show")
                truth_boxes = {
                    o["name"]: o["box"] for o in robot.sim_objects(boxes=True) if "box" in o
                }
                try:
                    result = teach(robot, mem, encoder, p.owner, p.name, p.paraphrases,
                                   n_views=views)  # fmt: skip
                    break
                except PgaError as exc:
                    print(f"  teaching failed ({exc}); showing it again", file=sys.stderr)
                    for session in mem.unfinished_teaches():
                        mem.rollback_teach(session.id)
            else:  # recorded, and said by the benchmarks that use the home
                print(f"  {p.instance} could not be taught; left out", file=sys.stderr)
                untaught.append(p.instance)
                continue
            teaches[result.teach_id] = (p.instance, truth_boxes)
            mem.advance_teach(result.teach_id, "done")
            objects[result.object_id] = {
                "owner": p.owner, "name": p.name, "instance": p.instance,
                "paraphrases": list(p.paraphrases), "heldout": list(p.heldout_paraphrases),
                "views": result.views,
            }  # fmt: skip
        truth = node_truth(robot, mem, encoder.encoder_id, teaches)
    done.write_text(json.dumps({"objects": objects, "truth": truth, "untaught": untaught}))
    return Home(household, folder / "memory", objects, truth, encoder.encoder_id, untaught)


def true_labels(home: Home, table) -> tuple[np.ndarray, np.ndarray]:
    """Per node: the memory object id it truly shows (-1 = another object or nothing), and
    whether its box is an object at all (for the invalid-box rate)."""
    by_instance = {v["instance"]: oid for oid, v in home.objects.items()}
    inst = [home.truth.get(int(i), "") for i in table.ids]
    labels = np.array([by_instance.get(s, -1) for s in inst], dtype=np.int64)
    is_object = np.array([s != "" for s in inst], dtype=bool)
    return labels, is_object
