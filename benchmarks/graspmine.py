"""`pga bench graspmine`: the paper's Table I, rebuilt in simulation (GraspMine-Sim).

For each evaluation household (`kim`, `garcia`: no pre-training step saw them):
1. teach — every personal object shown once, with rotate-and-capture (A = 10 views);
2. Reminiscence — N = 400 unlabelled tables; 3. propagation; 4. fine-tuning;
5. evaluation on held-out tables (seeds no training step used) in five splits:
   Heterogeneous, Homogeneous (look-alikes), Cluttered — queried with the personal indicator
   ("my sleeping pills"); Paraphrased — the same tables queried with paraphrases never used in
   training; Generic — generated generic expressions ("the red mug on the left").
Rows: Generic only, Direct (taught images only), PassivePGA (propagation without the views),
PGA, Supervised (every Reminiscence node labelled with the truth). Also: propagation accuracy,
absent-object rejection, a Reminiscence-size curve (0 / 25 / 100 / 400, PNG) and an online part
(ground, then grasp, in the sim; 30 trials per split).

Truth (which object a box shows) is used only to score, and to label the Supervised row.
"""

from __future__ import annotations

import argparse
import math
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import results
from benchmarks.cli import command_line
from benchmarks.common import iou

SPLITS = ("heterogeneous", "homogeneous", "cluttered")
TEST_SEED = 50_000  # test tables: far from the Reminiscence (0..N) and teach (90 000) seeds
ABSENT_SEED = 70_000
ROWS = ("generic", "direct", "passive", "pga", "supervised")
PAPER = {  # Table I of the paper (IoU > 0.5 unless noted), for the docs
    "direct": {"heterogeneous": 60.2, "homogeneous": 37.3, "paraphrased": 48.3},
    "passive": {"heterogeneous": 89.0, "homogeneous": 68.6, "paraphrased": 73.6},
    "pga": {"heterogeneous": 91.5, "homogeneous": 70.3, "paraphrased": 74.7, "generic": 79.1},
    "supervised": {"heterogeneous": 97.5, "homogeneous": 92.4, "paraphrased": 84.8},
}


@dataclass
class Case:
    """One test table and what to ask about it."""

    split: str
    scene: str
    features: object  # FrameInput
    boxes: np.ndarray  # proposals (N, 4)
    truth: dict[str, list[int]]  # instance -> true box
    target: str = ""  # instance asked for ("" for generic-only cases)
    object_id: int = -1
    query: str = ""
    paraphrase: str = ""
    cue: str = ""
    generic: list[tuple[str, int]] = field(default_factory=list)  # (expression, truth index)
    instance: np.ndarray | None = None  # (N, D) the proposals' instance-encoder vectors


class WithLookalikes:
    """A row's grounder as the agent uses it for a person's object (`Agent.ground_object`): its
    answer with proposals that look more like another of the memory's objects pushed down
    (`agent.head.among_lookalikes`, the objects' prototypes made from the row's own taught
    and view nodes), and those far below the object's own look on the tables pushed down too
    (its taught and propagated nodes; the agent's corrected ones count as well,
    `agent.head.unlike_own_look`). Generic expressions get the grounder's answer as it is."""

    def __init__(self, grounder, table, labels, sources, encoder_id: str) -> None:
        from agent.head import load_head, own_looks, prototypes
        from agent.learning import propagation_embeddings

        self.grounder = grounder
        self.weights = load_head(encoder_id)  # for the test frames' proposals
        z = propagation_embeddings(table)  # the space the agent's check compares in
        mine = np.isin(sources, ("taught", "view")) & (labels >= 0)
        self.ids, self.protos = prototypes(z[mine], np.asarray(labels)[mine])
        self.looks = own_looks(z, labels, sources)

    def ground(self, features, text_vec, object_id: int = -1, instance=None):
        from agent.head import among_lookalikes, project
        from skills.encoders.instance import instance_space

        g = self.grounder.ground(features, text_vec)
        if object_id < 0 or len(features) == 0:
            return g
        z = instance_space(project(np.asarray(features.visual, np.float32), self.weights), instance)
        return among_lookalikes(g, z, self.ids, self.protos, object_id, self.grounder.threshold,
                                self.looks.get(object_id))  # fmt: skip


def _texts(obj: dict) -> tuple[str, str]:
    para = obj["heldout"][0] if obj["heldout"] else obj["name"]
    para = para if para.lower().startswith(("the ", "my ")) else f"my {para}"
    return f"my {obj['name']}", para


def collect_cases(robot, home, per_split: int, encoder, rng: np.random.Generator) -> list[Case]:
    """Test tables of every split (+ absent-object tables), with features and truth."""
    from agent.learning import instance_vectors
    from agent.training import match_truth
    from skills.expressions import SceneObject, generate
    from skills.ground import frame_input
    from skills.proposals import propose
    from world.catalog import instance

    objects = list(home.objects.items())
    cases: list[Case] = []
    for s_i, split in enumerate(SPLITS + ("absent",)):
        for k in range(per_split):
            oid, obj = objects[k % len(objects)]
            kind = split if split != "absent" else SPLITS[k % 3]
            seed = (ABSENT_SEED if split == "absent" else TEST_SEED) + s_i * 1000 + k
            include = [obj["instance"]] if split != "absent" else []
            robot.sim_reset(kind, seed, include=include, household=home.household)
            if split == "absent" and obj["instance"] in {
                o["name"] for o in robot.sim_objects() if o["on_table"]
            }:
                continue
            frame = robot.camera()
            props = list(propose(frame))
            truth_objs = [o for o in robot.sim_objects(boxes=True) if o["on_table"] and "box" in o]
            boxes = np.array([p.box for p in props], dtype=np.float64).reshape(-1, 4)
            inst = instance_vectors(frame.rgb, boxes)
            case = Case(
                split,
                f"{home.household}/{kind}/{seed}",
                frame_input(frame, props, encoder),
                boxes,
                {o["name"]: o["box"] for o in truth_objs},
                obj["instance"],
                oid,
            )
            case.instance = next(iter(inst.values())) if inst else None
            case.query, case.paraphrase = _texts(obj)
            case.cue = instance(obj["instance"]).cue or "reference"
            idx = match_truth(boxes.tolist(), truth_objs)
            matched = [i for i, t in enumerate(idx) if t >= 0]
            scene_objs = [
                SceneObject(
                    truth_objs[idx[i]]["noun"],
                    truth_objs[idx[i]]["colour"],
                    float(props[i].centroid[0]),
                    float(props[i].centroid[1]),
                )
                for i in matched
            ]
            for e in generate(scene_objs, rng, per_object=1):
                name = truth_objs[idx[matched[e.target]]]["name"]
                case.generic.append((e.text, name))  # type: ignore[arg-type]
            cases.append(case)
    return cases


def predict(model, text_vec, case: Case, personal: bool = True) -> np.ndarray | None:
    """The box `model` grounds; a person's object (`personal`) through the look-alike check
    where the model has one (`WithLookalikes`)."""
    if isinstance(model, WithLookalikes):
        oid = case.object_id if personal else -1
        g = model.ground(case.features, text_vec, oid, case.instance)
    else:
        g = model.ground(case.features, text_vec)
    return None if g.best < 0 else case.boxes[g.best]


def evaluate(model, cases: Sequence[Case], text) -> dict[str, float]:
    """IoU > 0.5 / > 0.8 accuracy per split, paraphrased, generic, absent rejection, per cue."""
    hits: dict[str, list[float]] = defaultdict(list)
    queries = sorted(
        {c.query for c in cases}
        | {c.paraphrase for c in cases}
        | {e for c in cases for e, _ in c.generic}
    )
    vec = dict(zip(queries, text.embed(queries), strict=True)) if queries else {}
    for c in cases:
        if c.split == "absent":
            hits["absent_rejection"].append(float(predict(model, vec[c.query], c) is None))
            continue
        truth = c.truth.get(c.target)
        for name, q in ((c.split, c.query), ("paraphrased", c.paraphrase)):
            box = predict(model, vec[q], c)
            score = iou(box, truth) if box is not None and truth is not None else 0.0
            hits[f"{name}_iou50"].append(float(score > 0.5))
            hits[f"{name}_iou80"].append(float(score > 0.8))
            if name == "homogeneous":
                hits[f"homogeneous_cue_{c.cue}_iou50"].append(float(score > 0.5))
        for expr, inst in c.generic:
            box = predict(model, vec[expr], c, personal=False)
            score = iou(box, c.truth[inst]) if box is not None else 0.0
            hits["generic_iou50"].append(float(score > 0.5))
            hits["generic_iou80"].append(float(score > 0.8))
    return {k: round(100.0 * float(np.mean(v)), 1) for k, v in sorted(hits.items())}


def row_labels(home, mem, table, row: str, propagate_cfg) -> tuple[np.ndarray, np.ndarray, Any]:
    """The labelling each row trains on (object id per node, source, and for the propagation
    rows the likely labels — `agent.learning.Propagated.likely` — or None)."""
    from benchmarks.home import true_labels

    labels = np.where(np.isin(table.sources, ("taught", "view")), table.labels, -1)
    sources = np.where(labels >= 0, table.sources, "").astype(object)
    if row == "direct":
        keep = table.sources == "taught"
        keep &= table.is_initial
        return np.where(keep, labels, -1), np.where(keep, "taught", "").astype(object), None
    if row == "supervised":
        truth, _ = true_labels(home, table)
        remi = table.image_kinds == "reminiscence"
        labels = np.where(remi & (truth >= 0), truth, labels)
        sources = np.where(remi & (truth >= 0), "propagated", sources)
        return labels, sources, None
    from agent.learning import propagate_labels

    res = propagate_labels(table, None, propagate_cfg, views=row == "pga")
    return res.labels, res.sources, res.likely


def propagation_accuracy(home, table, labels, sources) -> dict[str, float]:
    from benchmarks.home import true_labels

    truth, is_object = true_labels(home, table)
    prop = sources == "propagated"
    n = int(prop.sum())
    if n == 0:
        return {"propagated": 0, "accuracy": 0.0, "invalid_rate": 0.0}
    return {
        "propagated": n,
        "accuracy": round(100.0 * float(np.mean(labels[prop] == truth[prop])), 1),
        "invalid_rate": round(100.0 * float(np.mean(~is_object[prop])), 2),
    }


def train_row(
    mem, home, table, emb, frames, generic, text, labels, sources, cfg, seed: int, likely=None
):
    from agent.personal import examples_from_labels, train_personal

    rng = np.random.default_rng(seed)
    data = examples_from_labels(
        mem, table, emb, labels, sources, text, rng, generic, frames, likely=likely
    )
    t0 = time.monotonic()
    model = train_personal(mem, generic, home.encoder_id, text, cfg, save=False, data=data)
    return model, time.monotonic() - t0


def run_household(home, args, generic, text, encoder) -> dict:
    from agent.learning import learning_table
    from agent.personal import PersonalTraining, frames_by_image
    from agent.simproc import start_sim
    from memory import Memory
    from skills.robot import RobotClient

    rng = np.random.default_rng(args.seed)
    t0 = time.monotonic()
    with (
        start_sim("--fast", "--household", home.household, robot="gm") as node,
        RobotClient("gm", [node.endpoint]) as robot,
    ):
        robot.wait_until_ready()
        cases = collect_cases(robot, home, args.per_split, encoder, rng)
    collect_s = time.monotonic() - t0
    cfg = PersonalTraining(epochs=args.epochs, max_seconds=args.max_seconds, seed=args.seed)
    out: dict = {"cases": len(cases), "collect_seconds": round(collect_s, 1), "rows": {}}
    with Memory.open(home.memory_dir) as mem:
        table = learning_table(mem, home.encoder_id)
        emb = np.asarray(table.embeddings(), dtype=np.float32)
        frames = frames_by_image(mem, table, emb)
        out["rows"]["generic"] = {"eval": evaluate(generic, cases, text)}
        for row in ROWS[1:]:
            labels, sources, likely = row_labels(home, mem, table, row, None)
            model, secs = train_row(
                mem, home, table, emb, frames, generic, text, labels, sources, cfg, args.seed,
                likely,
            )  # fmt: skip
            model = WithLookalikes(model, table, labels, sources, home.encoder_id)
            out["rows"][row] = {
                "eval": evaluate(model, cases, text),
                "propagation": propagation_accuracy(home, table, labels, sources),
                "train_seconds": round(secs, 1),
            }
            print(f"  {home.household} {row}: {out['rows'][row]['eval']}", flush=True)
        out["curve"] = curve(home, mem, table, emb, frames, generic, text, cases, cfg, args)
    return out


def curve(home, mem, table, emb, frames, generic, text, cases, cfg, args) -> dict[int, dict]:
    """PGA with only the first n Reminiscence tables (0 = Direct-like: no Reminiscence)."""
    remi_images = sorted(
        {
            int(i)
            for i, k in zip(table.image_ids, table.image_kinds, strict=True)
            if k == "reminiscence"
        }
    )
    out = {}
    for n in args.curve:
        keep_imgs = set(remi_images[:n])
        keep = np.array(
            [
                k != "reminiscence" or int(i) in keep_imgs
                for i, k in zip(table.image_ids, table.image_kinds, strict=True)
            ]
        )
        sub = _Sub(table, keep)
        sub_frames = _reindex_frames(sub, frames)
        labels, sources, likely = row_labels(home, mem, sub, "pga", None)
        model, _ = train_row(
            mem, home, sub, emb[keep], sub_frames, generic, text, labels, sources, cfg, args.seed,
            likely,
        )  # fmt: skip
        model = WithLookalikes(model, sub, labels, sources, home.encoder_id)
        ev = evaluate(model, [c for c in cases if c.split != "absent"], text)
        out[n] = {k: v for k, v in ev.items() if "cue" not in k}
    return out


class _Sub:
    """A NodeTable restricted to some rows (duck-typed: the fields the rows use)."""

    def __init__(self, table, keep: np.ndarray) -> None:
        self._table = table
        self._keep = keep
        for name in (
            "ids",
            "image_ids",
            "image_kinds",
            "boxes",
            "labels",
            "sources",
            "encoder_ids",
            "confidences",
            "is_initial",
        ):
            setattr(self, name, getattr(table, name)[keep])
        self.fixed = table.fixed[keep]

    def __len__(self) -> int:
        return int(self._keep.sum())

    def embeddings(self) -> np.ndarray:
        return np.asarray(self._table.embeddings(), dtype=np.float32)[self._keep]

    def aligned_embeddings(self) -> np.ndarray | None:
        inst = self._table.aligned_embeddings()
        return None if inst is None else inst[self._keep]


def _reindex_frames(sub, frames: dict) -> dict:
    """Frames (node rows, FrameInput) for the images left in `sub`, rows renumbered."""
    rows: dict[int, list[int]] = {}
    for r, img in enumerate(sub.image_ids):
        rows.setdefault(int(img), []).append(r)
    return {img: (idx, frames[img][1]) for img, idx in rows.items()}


def online(home, args, models: dict, encoder, text) -> dict:
    """Ground, then grasp, in the sim: per split and row, 30 trials (the paper's online part)."""
    from agent.learning import instance_vectors
    from agent.simproc import start_sim
    from skills.grasp import Grasper, GraspError
    from skills.ground import frame_input
    from skills.proposals import propose
    from skills.robot import RobotClient, RobotError

    objects = list(home.objects.items())
    out: dict = {}
    with (
        start_sim("--fast", "--household", home.household, robot="on") as node,
        RobotClient("on", [node.endpoint]) as robot,
    ):
        robot.wait_until_ready()
        grasper = Grasper(robot)
        for row, model in models.items():
            for split in ("heterogeneous", "homogeneous"):
                grounded = grasped = 0
                n = args.online
                for k in range(n):
                    oid, obj = objects[k % len(objects)]
                    robot.sim_reset(
                        split,
                        TEST_SEED + 5000 + k,
                        include=[obj["instance"]],
                        household=home.household,
                    )
                    frame = robot.camera()
                    props = list(propose(frame))
                    feats = frame_input(frame, props, encoder)
                    boxes = np.array([p.box for p in props], dtype=np.float64).reshape(-1, 4)
                    inst = instance_vectors(frame.rgb, boxes)
                    truth = {o["name"]: o for o in robot.sim_objects(boxes=True) if o["on_table"]}
                    g = model.ground(
                        feats,
                        text.embed_one(f"my {obj['name']}"),
                        oid,
                        next(iter(inst.values())) if inst else None,
                    )
                    t_box = truth.get(obj["instance"], {}).get("box")
                    ok = g.best >= 0 and t_box is not None and iou(props[g.best].box, t_box) > 0.5
                    grounded += ok
                    if not ok:
                        continue
                    z0 = truth[obj["instance"]]["pos"][2]
                    try:
                        grasper.pick(props[g.best].points, scene=frame)
                        now = {o["name"]: o for o in robot.sim_objects()}[obj["instance"]]
                        grasped += bool(now["held"]) and now["pos"][2] - z0 > 0.1
                    except (GraspError, RobotError):
                        pass
                out[f"{row}_{split}"] = {
                    "trials": n,
                    "grounding": round(100.0 * grounded / n, 1),
                    "grasping": round(100.0 * grasped / n, 1),
                    "grasp_given_grounded": round(100.0 * grasped / max(grounded, 1), 1),
                }
                print(
                    f"  online {home.household} {row} {split}: {out[f'{row}_{split}']}", flush=True
                )
    return out


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench graspmine", description=__doc__)
    parser.add_argument("--households", default="kim,garcia")
    parser.add_argument("-n", type=int, default=400, help="Reminiscence tables per household")
    parser.add_argument("--per-split", type=int, default=30, help="test tables per split")
    parser.add_argument("--epochs", type=int, default=12)
    parser.add_argument("--max-seconds", type=float, default=45.0)
    parser.add_argument("--curve", default="0,25,100,400")
    parser.add_argument("--online", type=int, default=30, help="online trials per split")
    parser.add_argument("--quick", action="store_true", help="a small run for the test suite")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="write the result here (default: committed)")
    args = parser.parse_args(argv)
    if args.quick:
        args.households, args.n, args.per_split = "kim", 12, 3
        args.epochs, args.max_seconds, args.curve, args.online = 1, 5.0, "0,12", 1
    args.curve = [int(v) for v in str(args.curve).split(",") if v != ""]
    args.curve = [min(v, args.n) for v in args.curve]

    from agent.runtime import load_generic
    from benchmarks.home import build_home
    from skills.encoder import load_encoder
    from skills.text import shared_text_encoder

    t0 = time.monotonic()
    encoder, text, generic = load_encoder(), shared_text_encoder(), load_generic()
    per_house = {}
    for house in args.households.split(","):
        home = build_home(house, n=args.n, seed=args.seed, views=3 if args.quick else 10)
        per_house[house] = run_household(home, args, generic, text, encoder)
        if args.online:
            from agent.learning import learning_table
            from agent.personal import PersonalTraining, frames_by_image
            from memory import Memory

            with Memory.open(home.memory_dir) as mem:
                table = learning_table(mem, home.encoder_id)
                emb = np.asarray(table.embeddings(), dtype=np.float32)
                frames = frames_by_image(mem, table, emb)
                cfg = PersonalTraining(epochs=args.epochs, max_seconds=args.max_seconds)
                models = {}
                for row in ("direct", "pga"):
                    labels, sources, likely = row_labels(home, mem, table, row, None)
                    model, _ = train_row(
                        mem, home, table, emb, frames, generic, text, labels, sources, cfg,
                        args.seed, likely,
                    )  # fmt: skip
                    models[row] = WithLookalikes(model, table, labels, sources, home.encoder_id)
            per_house[house]["online"] = online(home, args, models, encoder, text)
    return report(per_house, args, argv, time.monotonic() - t0)


def _mean(values: list[float]) -> float:
    return round(float(np.mean(values)), 1) if values else float("nan")


def report(per_house: dict, args, argv, seconds: float) -> int:
    metrics: dict[str, float] = {}
    keys = [f"{s}_iou50" for s in (*SPLITS, "paraphrased", "generic")]
    keys += [f"{s}_iou80" for s in (*SPLITS, "paraphrased")] + ["absent_rejection"]
    for row in ROWS:
        for k in keys:
            vals = [
                h["rows"][row]["eval"][k] for h in per_house.values() if k in h["rows"][row]["eval"]
            ]
            metrics[f"{row}_{k}"] = _mean(vals)
        for cue in ("reference", "colour", "pattern", "shape", "text"):
            k = f"homogeneous_cue_{cue}_iou50"
            vals = [
                h["rows"][row]["eval"][k] for h in per_house.values() if k in h["rows"][row]["eval"]
            ]
            if vals:
                metrics[f"{row}_{k}"] = _mean(vals)
        if row != "generic":
            for k in ("accuracy", "invalid_rate", "propagated"):
                metrics[f"{row}_propagation_{k}"] = _mean(
                    [h["rows"][row]["propagation"][k] for h in per_house.values()]
                )
            metrics[f"{row}_train_seconds"] = _mean(
                [h["rows"][row]["train_seconds"] for h in per_house.values()]
            )
    for n in args.curve:
        metrics[f"curve_{n}_heterogeneous_iou50"] = _mean(
            [h["curve"][n]["heterogeneous_iou50"] for h in per_house.values()]
        )
        metrics[f"curve_{n}_homogeneous_iou50"] = _mean(
            [h["curve"][n]["homogeneous_iou50"] for h in per_house.values()]
        )
    online_keys = sorted({k for h in per_house.values() for k in h.get("online", {})})
    for k in online_keys:
        for field_name in ("grounding", "grasping", "grasp_given_grounded"):
            metrics[f"online_{k}_{field_name}"] = _mean(
                [h["online"][k][field_name] for h in per_house.values() if k in h.get("online", {})]
            )
    metrics["seconds"] = round(seconds, 1)
    targets = {
        "pga_homogeneous_iou50": results.Target(">=", 85.0),
        "pga_absent_rejection": results.Target(">=", 90.0),
    }
    for s in (*SPLITS, "paraphrased"):
        gap = round(metrics[f"supervised_{s}_iou50"] - 5.0, 1)
        bar = targets.get(f"pga_{s}_iou50")  # Homogeneous also has its own bar (85)
        targets[f"pga_{s}_iou50"] = results.Target(">=", max(gap, bar.value if bar else gap))
    targets["pga_generic_iou50"] = results.Target(
        ">=", round(metrics["generic_generic_iou50"] - 2, 1)
    )
    for k in online_keys:
        if k.startswith("pga_"):
            targets[f"online_{k}_grasp_given_grounded"] = results.Target(">=", 95.0)
    plot = _plot_curve(metrics, args.curve, args.out)
    notes = _table(metrics) + f"\n\nReminiscence-size curve: `{plot}`."
    res = results.BenchResult(
        "graspmine" if not args.quick else "graspmine_quick",
        args.seed,
        metrics,
        targets,
        notes,
        details=per_house,
    )
    out_dir = Path(args.out) if args.out else results.RESULTS_DIR
    docs = None if args.quick or args.out else results.DOCS
    path = results.write(res, command_line("graspmine", argv), out_dir=out_dir, docs=docs)
    (out_dir / f"{res.name}.md").write_text(notes + "\n")
    print(notes)
    print(f"wrote {path}")
    return 0


def _table(m: dict) -> str:
    head = (
        "| method | Het 0.5 | Het 0.8 | Homog 0.5 | Homog 0.8 | Para 0.5 | Para 0.8 | "
        "Clutt 0.8 | Generic 0.5 | absent rejected | propagation acc. |"
    )
    lines = [head, "|" + "---|" * 11]
    names = {
        "generic": "Generic only",
        "direct": "Direct",
        "passive": "PassivePGA",
        "pga": "PGA",
        "supervised": "Supervised",
    }
    for row in ROWS:

        def g(k: str, row: str = row) -> str:
            v = m.get(f"{row}_{k}")
            return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.1f}"

        lines.append(
            f"| {names[row]} | {g('heterogeneous_iou50')} | {g('heterogeneous_iou80')} | "
            f"{g('homogeneous_iou50')} | {g('homogeneous_iou80')} | {g('paraphrased_iou50')} | "
            f"{g('paraphrased_iou80')} | {g('cluttered_iou80')} | {g('generic_iou50')} | "
            f"{g('absent_rejection')} | {g('propagation_accuracy')} |"
        )
    paper = [
        "",
        "The paper's Table I (real robot, IoU > 0.5): "
        + "; ".join(
            f"{names[r]} " + ", ".join(f"{k} {v}" for k, v in d.items()) for r, d in PAPER.items()
        )
        + ".",
    ]
    return "\n".join(lines + paper)


def _plot_curve(m: dict, sizes: list[int], out: str | None) -> str:
    """The Reminiscence-size curve as a small PNG line plot (PIL: no plotting dependency)."""
    from PIL import Image, ImageDraw

    w, h, pad = 560, 340, 56
    img = Image.new("RGB", (w, h), "white")
    d = ImageDraw.Draw(img)
    d.rectangle([pad, 20, w - 20, h - pad], outline=(80, 80, 80))
    xs = {n: pad + (w - 20 - pad) * k / max(len(sizes) - 1, 1) for k, n in enumerate(sizes)}

    def y(v: float) -> float:
        return h - pad - (h - pad - 20) * max(0.0, min(100.0, v)) / 100.0

    for tick in (0, 25, 50, 75, 100):
        d.line([pad - 4, y(tick), pad, y(tick)], fill=(80, 80, 80))
        d.text((pad - 30, y(tick) - 6), f"{tick}", fill=(0, 0, 0))
    for n, x in xs.items():
        d.text((x - 8, h - pad + 6), str(n), fill=(0, 0, 0))
    d.text((w // 2 - 80, h - 22), "Reminiscence size (tables)", fill=(0, 0, 0))
    d.text((6, 4), "PGA accuracy, IoU > 0.5 [%]", fill=(0, 0, 0))
    for split, colour in (("heterogeneous", (30, 100, 200)), ("homogeneous", (220, 90, 30))):
        pts = [
            (xs[n], y(m[f"curve_{n}_{split}_iou50"]))
            for n in sizes
            if not math.isnan(m[f"curve_{n}_{split}_iou50"])
        ]
        if len(pts) > 1:
            d.line(pts, fill=colour, width=2)
        for px, py in pts:
            d.ellipse([px - 3, py - 3, px + 3, py + 3], fill=colour)
        d.text((w - 150, 26 + 14 * (split == "homogeneous")), split, fill=colour)
    folder = Path(out) if out else results.RESULTS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / ("graspmine_curve.png" if out is None else "curve.png")
    img.save(path)
    try:
        return str(path.relative_to(results.ROOT))
    except ValueError:
        return str(path)
