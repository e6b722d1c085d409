"""Building training data for the grounder and training it (`pga train generic|personal`).

Generic pre-training (GVCCI-style) drives a sim node of the *pre-training* households
(`pretrain_a`, `pretrain_b`; they share no object with the evaluation homes): it lays seeded
tables, takes camera frames, runs the proposals and the encoder exactly as at run time, and
writes generic expressions from the sim's labels of those objects (category and colour;
matched to proposals by box overlap). Those labels are the only simulation truth used, and
only of pre-training homes. Personal fine-tuning (`personal_examples`) reads the memory graph.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from skills.boxes import iou

log = logging.getLogger(__name__)

Progress = Callable[[float, str], None]

PRETRAIN_HOUSEHOLDS = ("pretrain_a", "pretrain_b")
KINDS = ("sparse", "heterogeneous", "homogeneous", "cluttered")
MATCH_IOU = 0.5  # a proposal takes a sim object's labels when their boxes overlap this much
ABSENT_PER_SCENE = 2  # expressions about objects not on the table, per scene


def match_truth(boxes: Sequence[Sequence[float]], truth: Sequence[dict]) -> list[int]:
    """For each proposal box, the index of the sim object it shows (IoU >= 0.5), or -1.

    Greedy one-to-one assignment by IoU."""
    pairs = sorted(
        ((iou(b, t["box"]), i, j) for i, b in enumerate(boxes) for j, t in enumerate(truth)),
        reverse=True,
    )
    out = [-1] * len(boxes)
    used: set[int] = set()
    for score, i, j in pairs:
        if score < MATCH_IOU:
            break
        if out[i] == -1 and j not in used:
            out[i] = j
            used.add(j)
    return out


@dataclass
class LabelledFrame:
    """A frame ready for training or evaluation: proposals' features and the sim's labels."""

    scene: str
    features: object  # skills.ground.FrameInput
    boxes: np.ndarray  # (N, 4)
    centroids: np.ndarray  # (N, 3)
    truth_index: list[int]  # per proposal: index into `truth`, or -1
    truth: list[dict]  # the sim's objects on the table (name, noun, colour, box, pos)


def sim_frames(
    robot,
    household: str,
    scenes: int,
    seed: int,
    encoder,
    kinds: Sequence[str] = KINDS,
    include: Sequence[str] = (),
    progress: Progress | None = None,
) -> Iterator[LabelledFrame]:
    """Lay `scenes` seeded tables in the sim node (`robot`), yield their labelled frames."""
    from skills.ground import frame_input
    from skills.proposals import propose

    for s in range(scenes):
        kind = kinds[s % len(kinds)]
        scene_seed = seed + s
        robot.sim_reset(kind, scene_seed, include=include, household=household)
        frame = robot.camera()
        props = propose(frame)
        truth = [o for o in robot.sim_objects(boxes=True) if o["on_table"] and "box" in o]
        boxes = np.array([p.box for p in props], dtype=np.float64).reshape(-1, 4)
        yield LabelledFrame(
            scene=f"{household}/{kind}/{scene_seed}",
            features=frame_input(frame, props, encoder),
            boxes=boxes,
            centroids=np.array([p.centroid for p in props]).reshape(-1, 3),
            truth_index=match_truth(boxes.tolist(), truth),
            truth=truth,
        )
        if progress is not None:
            progress((s + 1) / scenes, f"{household}: table {s + 1}/{scenes}")


def generic_examples(
    frames: Sequence[LabelledFrame],
    text_encoder,
    rng: np.random.Generator,
    absent_pool: Sequence[tuple[str, str]] = (),
) -> list:
    """GVCCI-style expressions for every frame, as grounder training examples."""
    from skills.expressions import SceneObject, generate
    from skills.ground import NOT_HERE, TrainExample

    pending: list[tuple[LabelledFrame, str, int]] = []
    for lf in frames:
        idx = [i for i, t in enumerate(lf.truth_index) if t >= 0]
        objs = [
            SceneObject(
                lf.truth[lf.truth_index[i]]["noun"],
                lf.truth[lf.truth_index[i]]["colour"],
                float(lf.centroids[i][0]),
                float(lf.centroids[i][1]),
            )
            for i in idx
        ]
        absent = []
        if absent_pool:
            for k in rng.permutation(len(absent_pool))[:ABSENT_PER_SCENE]:
                absent.append(absent_pool[int(k)])
        for e in generate(objs, rng, absent=absent):
            pending.append((lf, e.text, NOT_HERE if e.target < 0 else idx[e.target]))
    texts = text_encoder.embed([t for _, t, _ in pending]) if pending else np.zeros((0, 384))
    return [
        TrainExample(lf.features, texts[k], target, group="generic")  # type: ignore[arg-type]
        for k, (lf, _, target) in enumerate(pending)
    ]


def grounder_config(encoder):
    from skills.ground import GrounderConfig

    return GrounderConfig(visual_dim=int(encoder.dim))


def pretrain_frames(
    scenes_per_household: int,
    first_seed: int,
    encoder,
    robot_name: str,
    progress: Progress | None = None,
):
    """(household, LabelledFrame) for `scenes_per_household` seeded tables of each
    pre-training household, each household on its own fast sim node (seeds `first_seed` +
    1000 × its index + table). `progress` gets the fraction over all households."""
    from agent.simproc import start_sim
    from skills.robot import RobotClient

    say = progress or (lambda _f, _m: None)
    n = len(PRETRAIN_HOUSEHOLDS)
    for h, house in enumerate(PRETRAIN_HOUSEHOLDS):
        with (
            start_sim("--fast", "--household", house, robot=robot_name) as node,
            RobotClient(robot_name, [node.endpoint]) as robot,
        ):
            robot.wait_until_ready()
            for lf in sim_frames(
                robot, house, scenes_per_household, first_seed + h * 1000, encoder,
                progress=lambda f, m, h=h: say((h + f) / n, m),
            ):  # fmt: skip
                yield house, lf


def train_generic(
    out_path,
    scenes_per_household: int = 150,
    epochs: int = 20,
    seed: int = 0,
    encoder_spec: str = "default",
    progress: Progress | None = None,
) -> dict:
    """Collect generic data from the pre-training homes, train, calibrate, save. Returns stats."""
    from skills.encoder import load_encoder
    from skills.ground import Grounder, TrainConfig
    from skills.text import shared_text_encoder

    say = progress or (lambda _f, _m: None)
    rng = np.random.default_rng(seed)
    encoder = load_encoder(encoder_spec)
    text = shared_text_encoder()
    t0 = time.monotonic()
    frames = [
        lf
        for _house, lf in pretrain_frames(
            scenes_per_household, seed * 10_000, encoder, "train",
            progress=lambda f, m: say(0.6 * f, m),
        )
    ]  # fmt: skip
    collect_s = time.monotonic() - t0
    pool = sorted({(t["colour"], t["noun"]) for lf in frames for t in lf.truth})
    order = rng.permutation(len(frames))
    n_val = max(1, len(frames) // 10)
    val_frames = [frames[int(i)] for i in order[:n_val]]
    train_frames = [frames[int(i)] for i in order[n_val:]]
    train = generic_examples(train_frames, text, rng, pool)
    val = generic_examples(val_frames, text, rng, pool)
    grounder = Grounder(grounder_config(encoder))
    t1 = time.monotonic()
    losses = grounder.fit(
        train,
        TrainConfig(epochs=epochs, seed=seed),
        progress=lambda f, m: say(0.6 + 0.35 * f, f"training: {m}"),
    )
    train_s = time.monotonic() - t1
    threshold = grounder.calibrate(val)
    acc = accuracy(grounder, val)
    grounder.meta = {
        "kind": "generic",
        "encoder_id": encoder.encoder_id,
        "households": list(PRETRAIN_HOUSEHOLDS),
        "scenes": len(frames),
        "examples": len(train),
        "seed": seed,
        "val_accuracy": acc,
    }
    from pathlib import Path

    path = Path(out_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(grounder.to_bytes())
    tmp.replace(path)
    say(1.0, f"generic grounder saved ({acc:.0%} on held-out tables)")
    stats = {
        "scenes": len(frames),
        "train_examples": len(train),
        "val_examples": len(val),
        "val_accuracy": acc,
        "threshold": threshold,
        "final_loss": losses[-1],
        "collect_seconds": collect_s,
        "train_seconds": train_s,
        "encoder_id": encoder.encoder_id,
        "command": f"pga train generic --scenes {scenes_per_household} --epochs {epochs} "
        f"--seed {seed}",
    }
    import json

    path.with_suffix(".json").write_text(json.dumps(stats, indent=2) + "\n")
    return stats


def accuracy(grounder, examples: Sequence) -> float:
    """Fraction of examples whose answer (a proposal or "not here") is right."""
    if not examples:
        return float("nan")
    return float(np.mean([grounder.ground(e.frame, e.text).best == e.target for e in examples]))
