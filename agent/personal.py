"""Personal fine-tuning: the grounder learns the person's names for their own things (Sec. III-D).

Training data is O^K after propagation: every node labelled taught, view, propagated or
corrected, with its image's other proposals as the wrong answers (Eq. 3), and the personal
indicator and its paraphrases as the text. Two things keep the generic grounding intact
(the paper's Generic column): the weights are pulled towards the generic model's, and on the
home's own tables the fine-tuned model is distilled towards the generic model's answers to
generic expressions ("learning without forgetting") — no labels needed for that.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from skills.errors import PgaError

log = logging.getLogger(__name__)

Progress = Callable[[float, str], None]

PERSONAL_SOURCES = ("taught", "view", "propagated", "corrected")
VIEW_NEGATIVES = 5  # wrong answers added to a view image (it has only the held object)
ABSENT_WEIGHT = 0.3  # tables with no node of the object: "not here" (propagation may miss some)
ABSENT_PER_OBJECT = 20
# At most this share of an object's weight on real tables (taught, propagated, corrected) is
# "not here": with few appearances found, more would teach the model that it is never there.
ABSENT_SHARE = 0.5
DISTIL_TABLES = 60  # home tables the generic answers are distilled on
DISTIL_PER_TABLE = 3
SOURCE_WEIGHT = {"taught": 3.0, "view": 1.5, "corrected": 3.0, "propagated": 1.0}
# A node propagation found *likely* the object but not sure (`agent.learning.Propagated.likely`:
# about 1 in 4 is right, most others are look-alikes): a right answer worth this much. It
# teaches the kind of thing ("a white pill bottle"); on GraspMine-Sim it lifted PGA on the
# Het, Homog, Para and Cluttered splits and cost a little absent-object rejection and Generic
# (docs/benchmarks.md, graspmine).
LIKELY_WEIGHT = 0.3
GENERIC_NOUNS = (
    "bottle",
    "pill bottle",
    "mug",
    "cup",
    "wallet",
    "phone",
    "remote",
    "glasses case",
    "book",
    "ball",
    "toothbrush",
    "tube",
    "keys",
    "box",
    "can",
    "sponge",
    "jar",
)
GENERIC_COLOURS = ("white", "black", "red", "blue", "green", "yellow", "brown", "grey", "orange")
GENERIC_PLACES = ("on the left", "on the right", "in front", "at the back")


def indicator_texts(owner: str, name: str, paraphrases: Sequence[str] = ()) -> list[str]:
    """What a person may say for their object: "my X", "Anna's X", the paraphrases."""
    out = []
    for n in (name, *paraphrases):
        n = n.strip()
        if not n:
            continue
        bare = n[3:] if n.lower().startswith("my ") else n
        out += [f"my {bare}", f"{owner}'s {bare}", f"the {bare}"]
    return list(dict.fromkeys(out))


def frames_by_image(memory, table, emb: np.ndarray):
    """Per image id: (node row indices in order, FrameInput)."""
    from skills.ground import GEOMETRY_DIM, FrameInput

    rows: dict[int, list[int]] = {}
    for r, img in enumerate(table.image_ids):
        rows.setdefault(int(img), []).append(r)
    frames = {}
    for img, idx in rows.items():
        meta = memory.get_image(img).meta
        geo = np.asarray(meta.get("geometry", []), dtype=np.float32)
        if geo.shape != (len(idx), GEOMETRY_DIM):
            geo = np.zeros((len(idx), GEOMETRY_DIM), dtype=np.float32)
        frames[img] = (idx, FrameInput(emb[idx], geo))
    return frames


@dataclass
class PersonalData:
    examples: list  # skills.ground.TrainExample
    objects: list[int]
    counts: dict[str, int]


def personal_examples(
    memory,
    encoder_id: str,
    text_encoder,
    rng: np.random.Generator,
    generic=None,
    likely: dict[int, int] | None = None,
) -> PersonalData:
    """Eq. 3 examples from O^K as the memory has it (and distillation examples when `generic`
    is given). `likely`: {node id: object id}, the likely labels of the propagation that wrote
    the memory's labels (`PropagationStats.likely`); without it they are worked out again."""
    from agent.learning import learning_table, likely_by_node, propagate_labels

    table = memory.node_table(encoder_id=encoder_id)
    emb = np.asarray(table.embeddings(), dtype=np.float32)
    if likely is None:
        full = learning_table(memory, encoder_id)  # the same nodes, with the instance vectors
        found = propagate_labels(full).likely
        likely = {} if found is None else likely_by_node(full.ids, found)
    return examples_from_labels(
        memory, table, emb, table.labels, table.sources, text_encoder, rng, generic,
        likely=np.array([likely.get(int(i), -1) for i in table.ids], dtype=np.int64),
    )  # fmt: skip


def surely_not(table, labels: np.ndarray, sources: np.ndarray, oid: int) -> np.ndarray:
    """(N,) bool: the nodes that are surely not object `oid` — another object's, a person's
    "that is none of mine", and the other proposals of the pictures where `oid` is labelled
    (it is in one place at a time). An unlabelled node elsewhere may well be `oid`: propagation
    labels only the appearances it is sure of, so as a wrong answer for `oid` it would teach
    the grounder that its own object is not it."""
    mine = labels == oid
    seen = np.isin(table.image_ids, table.image_ids[mine])
    none_of_mine = (labels < 0) & (sources == "corrected")
    return ~mine & ((labels >= 0) | none_of_mine | seen)


def examples_from_labels(
    memory,
    table,
    emb: np.ndarray,
    labels: np.ndarray,
    sources: np.ndarray,
    text_encoder,
    rng: np.random.Generator,
    generic=None,
    frames: dict | None = None,
    likely: np.ndarray | None = None,
) -> PersonalData:
    """Eq. 3 examples from any labelling of the memory's nodes (`labels`: object id or -1 per
    node, `sources`: its label source) — the benchmark's rows (Direct, PassivePGA, PGA,
    Supervised) differ only in these two arrays — plus, with `likely` (object id or -1 per
    node), the nodes propagation found likely an object, at LIKELY_WEIGHT."""
    from skills.ground import NOT_HERE, FrameInput, TrainExample

    frames = frames if frames is not None else frames_by_image(memory, table, emb)
    users = {u.id: u.name for u in memory.list_users()}
    objects = {o.id: o for o in memory.list_objects()}
    texts = {
        oid: indicator_texts(users.get(o.owner, "my"), o.name, o.paraphrases)
        for oid, o in objects.items()
    }
    pending: list[tuple[FrameInput, str, int, float]] = []
    counts = dict.fromkeys(PERSONAL_SOURCES, 0)
    labelled = [
        r for r in range(len(table)) if labels[r] in objects and sources[r] in PERSONAL_SOURCES
    ]
    not_it = {
        oid: surely_not(table, labels, sources, oid) for oid in {int(labels[r]) for r in labelled}
    }
    for r in labelled:
        oid = int(labels[r])
        src = str(sources[r])
        idx, frame = frames[int(table.image_ids[r])]
        options = texts[oid]
        text = options[int(rng.integers(len(options)))]
        if len(idx) == 1:  # a view: the held object alone; add look-alike wrong answers
            others = np.flatnonzero(not_it[oid])
            if len(others) == 0:
                continue
            sims = emb[others] @ emb[r]
            hard = others[np.argsort(-sims)[: VIEW_NEGATIVES * 3]]
            neg = rng.choice(hard, size=min(VIEW_NEGATIVES, len(hard)), replace=False)
            pick = np.concatenate([[r], neg])
            order = rng.permutation(len(pick))
            vis = emb[pick[order]]
            geo = np.zeros((len(pick), frame.geometry.shape[1]), dtype=np.float32)
            target = int(np.flatnonzero(order == 0)[0])
            pending.append((FrameInput(vis, geo), text, target, SOURCE_WEIGHT[src]))
        else:
            pending.append((frame, text, idx.index(r), SOURCE_WEIGHT[src]))
        counts[src] += 1
    maybe = np.full(len(table), -1) if likely is None else np.asarray(likely)
    labelled_in = {(int(table.image_ids[r]), int(labels[r])) for r in labelled}
    counts["likely"] = 0
    for r in np.flatnonzero(maybe >= 0):
        oid = int(maybe[r])
        idx, frame = frames[int(table.image_ids[r])]
        # a table picture only; never a second right answer where the object is labelled
        if oid not in objects or labels[r] >= 0 or len(idx) < 2:
            continue
        if (int(table.image_ids[r]), oid) in labelled_in:
            continue
        options = texts[oid]
        pending.append((frame, options[int(rng.integers(len(options)))], idx.index(r),
                        LIKELY_WEIGHT))  # fmt: skip
        counts["likely"] += 1
    # "Not here": home tables that surely do not show the object — none of its nodes, and
    # even their most similar node is less like it than on half the tables (propagation
    # misses appearances, so "no label" alone is not "not there").
    tables = [img for img in frames if len(frames[img][0]) > 1]
    for oid in objects:
        has = {int(table.image_ids[r]) for r in np.flatnonzero(labels == oid)}
        # a table it is likely on is no "not here" either
        has |= {int(table.image_ids[r]) for r in np.flatnonzero(maybe == oid)}
        mine = np.flatnonzero(labels == oid)
        if len(mine) == 0:
            continue
        proto = emb[mine].mean(axis=0)
        best = {img: float((frames[img][1].visual @ proto).max()) for img in tables}
        cut = float(np.median(list(best.values()))) if best else 0.0
        without = [img for img in tables if img not in has and best[img] < cut]
        on_tables = sum(
            SOURCE_WEIGHT[str(sources[r])]
            for r in mine
            if len(frames[int(table.image_ids[r])][0]) > 1 and str(sources[r]) in SOURCE_WEIGHT
        )
        n_absent = min(ABSENT_PER_OBJECT, int(ABSENT_SHARE * on_tables / ABSENT_WEIGHT))
        for img in rng.permutation(len(without))[:n_absent]:
            frame = frames[without[int(img)]][1]
            options = texts[oid]
            pending.append(
                (frame, options[int(rng.integers(len(options)))], NOT_HERE, ABSENT_WEIGHT)
            )
    vectors = text_encoder.embed([p[1] for p in pending]) if pending else np.zeros((0, 384))
    examples = [
        TrainExample(f, vectors[k], target, weight=w, group="personal")
        for k, (f, _, target, w) in enumerate(pending)
    ]
    if generic is not None and tables:
        examples += distillation_examples(
            generic, [frames[i][1] for i in tables], text_encoder, rng
        )
    return PersonalData(examples, sorted(objects), counts)


def distillation_examples(generic, frames: Sequence, text_encoder, rng: np.random.Generator):
    """Generic expressions on the home's own tables, with the generic model's answers as soft
    targets: fine-tuning then keeps answering them as the generic model did."""
    from skills.ground import NOT_HERE, TrainExample

    chosen = [frames[int(i)] for i in rng.permutation(len(frames))[:DISTIL_TABLES]]
    texts, pairs = [], []
    for frame in chosen:
        for _ in range(DISTIL_PER_TABLE):
            noun = GENERIC_NOUNS[int(rng.integers(len(GENERIC_NOUNS)))]
            r = rng.random()
            if r < 0.4:
                t = f"the {GENERIC_COLOURS[int(rng.integers(len(GENERIC_COLOURS)))]} {noun}"
            elif r < 0.7:
                t = f"the {noun} {GENERIC_PLACES[int(rng.integers(len(GENERIC_PLACES)))]}"
            else:
                t = f"the {noun}"
            texts.append(t)
            pairs.append(frame)
    if not texts:
        return []
    vectors = text_encoder.embed(texts)
    out = []
    for frame, v in zip(pairs, vectors, strict=True):
        soft = generic.probabilities(frame, v)
        out.append(TrainExample(frame, v, NOT_HERE, weight=1.0, group="distil", soft=soft))
    return out


class NothingToLearn(PgaError, ValueError):
    """The memory has no personal example for this encoder: nothing taught yet, or only
    nodes of another image encoder (a memory made with a different one)."""


@dataclass
class PersonalTraining:
    epochs: int = 12
    lr: float = 1e-3
    anchor: float = 1e-4  # L2 pull towards the generic weights
    batch_size: int = 64
    max_seconds: float = 45.0  # the budget is 60 s after a teach with N = 400
    seed: int = 0


def train_personal(
    memory,
    generic,
    encoder_id: str,
    text_encoder,
    cfg: PersonalTraining | None = None,
    progress: Progress | None = None,
    save: bool = True,
    data: PersonalData | None = None,
    likely: dict[int, int] | None = None,
):
    """Fine-tune a copy of the generic grounder on O^K; store it in memory; return it.
    `likely`: as for `personal_examples` (pass the propagation's, not to propagate twice)."""
    from skills.ground import TrainConfig

    cfg = cfg or PersonalTraining()
    say = progress or (lambda _f, _m: None)
    t0 = time.monotonic()
    rng = np.random.default_rng(cfg.seed)
    if data is None:
        data = personal_examples(memory, encoder_id, text_encoder, rng, generic, likely)
    tuned = generic.copy()
    if not [e for e in data.examples if e.group == "personal"]:
        raise NothingToLearn(
            f"nothing personal to learn yet for the image encoder {encoder_id}: teach an "
            "object first (a memory made with another encoder needs its objects shown again)"
        )
    losses = tuned.fit(
        data.examples,
        TrainConfig(
            epochs=cfg.epochs,
            lr=cfg.lr,
            anchor=cfg.anchor,
            batch_size=cfg.batch_size,
            seed=cfg.seed,
            max_seconds=cfg.max_seconds,
        ),
        progress=lambda f, m: say(f, f"learning: {m}"),
    )
    seconds = time.monotonic() - t0
    tuned.meta = dict(generic.meta) | {
        "kind": "personal",
        "objects": data.objects,
        "examples": len(data.examples),
        "counts": data.counts,
        "seconds": round(seconds, 1),
    }
    if save:
        memory.add_model(
            "personal",
            tuned.to_bytes(),
            encoder_id,
            trained_on={"objects": data.objects, "counts": data.counts},
            metrics={"final_loss": losses[-1], "seconds": seconds},
        )
    log.info("personal grounder trained in %.1f s on %d examples", seconds, len(data.examples))
    return tuned
