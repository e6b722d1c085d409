"""What the robot learns, step by step: the Reminiscence, teaching an object, propagation,
and personal fine-tuning (the paper's Sec. III, Algorithm 1).

These functions compose the skills (camera, proposals, encoder, rotate-and-capture,
propagation, grounder) with the memory graph; the CLI (`pga remember`, `pga teach`,
`pga train personal`) and the dialogue manager call them. Every step writes to memory in its
own transactions, so an interrupted step loses at most the table it was on.
"""

from __future__ import annotations

import io
import logging
import math
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from skills.errors import PgaError

log = logging.getLogger(__name__)

Progress = Callable[[float, str], None]
ShouldStop = Callable[[], bool]

KINDS = ("sparse", "heterogeneous", "homogeneous", "cluttered")
DEFAULT_REMINISCENCE = 400  # N, the paper's Reminiscence size
SHOW_RADIUS = 0.07  # [m] a proposal this close to the show spot is "the object in front"


def _noop(_f: float, _m: str) -> None:
    pass


def encode_png(rgb: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def decode_png(data: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


@dataclass(eq=False)
class Observation:
    """One camera frame with its proposals and what the grounder sees of them."""

    frame: object  # skills.protocol.RGBDFrame
    proposals: list  # skills.proposals.Proposal
    features: object  # skills.ground.FrameInput

    @property
    def boxes(self) -> np.ndarray:
        return np.array([p.box for p in self.proposals], dtype=np.float64).reshape(-1, 4)


def observe(robot, encoder) -> Observation:
    """Camera -> proposals -> embeddings and geometry."""
    from skills.ground import frame_input
    from skills.proposals import propose

    frame = robot.camera()
    props = list(propose(frame))
    return Observation(frame, props, frame_input(frame, props, encoder))


def store_observation(
    memory,
    obs: Observation,
    kind: str,
    encoder_id: str,
    scene: str | None = None,
    labels: Sequence[int | None] | None = None,
    source: str | None = None,
    is_initial: Sequence[bool] | None = None,
    object_id: int | None = None,
    teach_id: int | None = None,
) -> tuple[int, list[int]]:
    """Save the frame as an image of `kind` and its proposals as nodes; returns the ids."""
    frame = obs.frame
    geometry = np.asarray(obs.features.geometry, dtype=np.float32)  # type: ignore[attr-defined]
    image = memory.add_image(
        kind,
        encode_png(frame.rgb),  # type: ignore[attr-defined]
        frame.intrinsics.width,  # type: ignore[attr-defined]
        frame.intrinsics.height,  # type: ignore[attr-defined]
        scene=scene,
        meta={"geometry": np.round(geometry, 5).tolist()},
        object_id=object_id,
        teach_id=teach_id,
    )
    if not obs.proposals:
        return image.id, []
    aligned = instance_vectors(frame.rgb, obs.boxes)  # type: ignore[attr-defined]
    nodes = memory.add_nodes(
        image.id,
        obs.boxes,
        np.asarray(obs.features.visual, dtype=np.float32),  # type: ignore[attr-defined]
        encoder_id,
        labels=labels,
        source=source,
        is_initial=is_initial,
        aligned=aligned,
    )
    return image.id, nodes


def instance_vectors(rgb: np.ndarray, boxes: np.ndarray) -> dict[str, np.ndarray] | None:
    """{instance encoder id: (N, D) vectors} of these boxes, for `Memory.add_nodes(aligned=)`;
    None when no instance encoder is installed."""
    from skills.encoders.instance import shared_instance_encoder

    enc = shared_instance_encoder()
    if enc is None or len(boxes) == 0:
        return None
    return {enc.encoder_id: enc.embed(rgb, boxes)}


def ensure_instance_vectors(memory, progress: Progress | None = None) -> int:
    """Compute the instance vectors a memory made before the instance encoder (or with an
    older one) lacks, from its stored images; returns how many embedding files gained them.
    About 2 s per 100 images on 2 cores, once."""
    from skills.encoders.instance import shared_instance_encoder

    enc = shared_instance_encoder()
    if enc is None:
        return 0
    todo = memory.missing_aligned(enc.encoder_id)
    say = progress or _noop
    for k, (emb_id, image_id, boxes) in enumerate(todo):
        out = np.zeros((len(boxes), enc.dim), dtype=np.float32)
        have = np.isfinite(boxes).all(axis=1)
        if have.any():
            rgb = decode_png(memory.image_bytes(image_id))
            out[have] = enc.embed(rgb, boxes[have])
        memory.add_aligned(emb_id, out, enc.encoder_id)
        if k % 20 == 0 or k + 1 == len(todo):
            say((k + 1) / len(todo), f"updating my memory: picture {k + 1} of {len(todo)}")
    if todo:
        log.info("instance vectors added for %d embedding files", len(todo))
    return len(todo)


def learning_table(memory, encoder_id: str, progress: Progress | None = None, kind=None):
    """The memory's node table for propagation and the look-alike check: the nodes of
    `encoder_id` (of images of `kind`, default all) with their instance vectors (added first
    where missing; a quick query when none are)."""
    from skills.encoders.instance import shared_instance_encoder

    enc = shared_instance_encoder()
    if enc is not None:
        ensure_instance_vectors(memory, progress)
    aligned = enc.encoder_id if enc else None
    return memory.node_table(kind=kind, encoder_id=encoder_id, aligned=aligned)


# -- the Reminiscence ------------------------------------------------------------------------
@dataclass
class RememberStats:
    tables: int = 0  # captured in this run
    skipped: int = 0  # already in memory (resumed)
    nodes: int = 0
    seconds: float = 0.0


def remember(
    robot,
    memory,
    encoder,
    household: str,
    n: int = DEFAULT_REMINISCENCE,
    seed: int = 0,
    kinds: Sequence[str] = KINDS,
    progress: Progress | None = None,
    should_stop: ShouldStop | None = None,
) -> RememberStats:
    """Build the Reminiscence: N seeded tables of the household, captured and stored.

    Resumable and idempotent: a table already in memory (by its scene name) is skipped.
    """
    say = progress or _noop
    stop = should_stop or (lambda: False)
    stats = RememberStats()
    t0 = time.monotonic()
    for i in range(n):
        if stop():
            break
        kind = kinds[i % len(kinds)]
        scene = f"{household}/{kind}/{seed + i}"
        if memory.has_scene(scene, kind="reminiscence"):
            stats.skipped += 1
            continue
        robot.sim_reset(kind, seed + i, household=household)
        obs = observe(robot, encoder)
        _, nodes = store_observation(memory, obs, "reminiscence", encoder.encoder_id, scene=scene)
        stats.tables += 1
        stats.nodes += len(nodes)
        say((i + 1) / n, f"I've looked at {i + 1} of {n} tables")
    stats.seconds = time.monotonic() - t0
    return stats


# -- teaching --------------------------------------------------------------------------------
@dataclass
class TeachResult:
    object_id: int
    teach_id: int
    views: int
    initial_node: int
    view_nodes: list[int] = field(default_factory=list)


def show_spot_proposal(obs: Observation, show_spot: Sequence[float]):
    """The proposal standing on the show spot (the object the person is showing), or None."""
    near = [p for p in obs.proposals if math.dist(p.centroid[:2], show_spot[:2]) < SHOW_RADIUS]
    return min(near, key=lambda p: math.dist(p.centroid[:2], show_spot[:2])) if near else None


def teach(
    robot,
    memory,
    encoder,
    owner: str,
    name: str,
    paraphrases: Sequence[str] = (),
    target_box: Sequence[float] | None = None,
    n_views: int = 10,
    progress: Progress | None = None,
    should_stop: ShouldStop | None = None,
) -> TeachResult:
    """Learn one personal object from the person showing it (Sec. III-B).

    The shown object is the proposal on the show spot, or the one whose box is `target_box`
    (when the person described it: "the blue mug on the left is my coffee mug"). The initial
    image becomes the object's taught node (its other proposals stay unlabelled nodes), the
    rotate-and-capture views its view nodes. The teach is journalled in memory: when it does
    not finish, `rollback_teach` undoes it (`rollback_on_error` around the call does that as
    soon as it fails).
    """
    from skills.boxes import iou
    from skills.capture import rotate_and_capture
    from skills.grasp import Grasper

    say = progress or _noop
    obs = observe(robot, encoder)
    if target_box is not None:
        scored = [(iou(p.box, target_box), i) for i, p in enumerate(obs.proposals)]
        best = max(scored, default=(0.0, -1))
        target = obs.proposals[best[1]] if best[0] > 0.5 else None
    else:
        show = robot.description().get("show_spot", (0.33, 0.0))
        target = show_spot_proposal(obs, show)
    if target is None:
        raise TeachError("I can't see an object on the show spot — put it there and tell me again")
    with memory.transaction():  # the object and its teach journal exist together or not at all
        owner_rec = memory.ensure_user(owner)
        existing = memory.find_object(owner_rec.id, name)
        obj = existing or memory.add_object(owner_rec.id, name, paraphrases)
        if existing is not None and paraphrases:
            memory.set_paraphrases(obj.id, sorted(set(obj.paraphrases) | set(paraphrases)))
        session = memory.begin_teach(obj.id, new_object=existing is None)
    idx = obs.proposals.index(target)
    labels = [obj.id if i == idx else None for i in range(len(obs.proposals))]
    initial = [i == idx for i in range(len(obs.proposals))]
    _, nodes = store_observation(
        memory,
        obs,
        "taught",
        encoder.encoder_id,
        labels=labels,
        source="taught",
        is_initial=initial,
        object_id=obj.id,
        teach_id=session.id,
    )
    say(0.05, "looking at it from every side")
    grasper = Grasper(robot)
    view_nodes: list[int] = []

    def store_view(view) -> None:
        from skills.ground import FrameInput

        vis = encoder.embed(view.frame.rgb, np.array([view.box], dtype=np.float64))
        geo = np.zeros((1, obs.features.geometry.shape[1]), dtype=np.float32)  # type: ignore[attr-defined]
        vobs = Observation(view.frame, [_ViewProposal(view.box)], FrameInput(vis, geo))
        _, ids = store_observation(
            memory,
            vobs,
            "view",
            encoder.encoder_id,
            labels=[obj.id],
            source="view",
            object_id=obj.id,
            teach_id=session.id,
        )
        view_nodes.extend(ids)

    rotate_and_capture(
        grasper,
        target.points,
        n_views=n_views,
        on_view=store_view,
        should_stop=should_stop,
        progress=lambda f, m: say(0.05 + 0.9 * f, m),
        scene=obs.frame,
    )
    memory.advance_teach(session.id, "captured")
    return TeachResult(obj.id, session.id, len(view_nodes), nodes[idx], view_nodes)


@contextmanager
def rollback_on_error(memory, on_rollback: Callable[[], None] | None = None) -> Iterator[None]:
    """Roll back the teaches begun in the block when it raises — any error, Ctrl+C too — as
    the agent does (`Agent.teach`), so a failed teach leaves no half-learned object behind
    until the agent's next start; `on_rollback()` is called once something was undone."""
    before = {t.id for t in memory.unfinished_teaches()}
    try:
        yield
    except BaseException:
        undone = [t for t in memory.unfinished_teaches() if t.id not in before]
        for t in undone:
            memory.rollback_teach(t.id)
        if undone and on_rollback is not None:
            on_rollback()
        raise


@dataclass(frozen=True)
class _ViewProposal:
    """A view's crop, shaped like a proposal for `store_observation`."""

    box: tuple[int, int, int, int]


class TeachError(PgaError):
    """Teaching could not start; the message is for the person."""


# -- propagation -----------------------------------------------------------------------------
PASSES = 1  # propagation passes in the product; the paper repeats up to 3 (docs/learning.md)
# Likely labels: above this quantile of an object's runner-up scores (a score something else
# reaches in 5 % of the pictures), below the highest: on `demo` and `kim` about 1 in 4 is
# right, most of the others are look-alikes (`pga bench propagation`: *_likely_*).
LIKELY_QUANTILE = 0.95


def calibrated_thresholds(
    emb, labels, fixed, initial, image_ids, config, quantile: float = 1.0
) -> np.ndarray:
    """Each taught object's propagation threshold from this memory's own scores (no truth):
    (K,) similarities, one per object index (`bars_at` of `runner_up_scores`).

    An object appears at most once in an image, so in every image with two or more
    proposals the *runner-up* — the second most similar node to a taught object — is surely
    not that object. The highest runner-up score over the Reminiscence is the best that
    something else ever reached (a look-alike standing beside the object, on the homogeneous
    tables); a node is taken for the object only if it beats that. Objects with look-alikes
    in the home get a high bar, the others a low one, so each keeps the coverage its
    look-alikes allow. An object seen in fewer than 4 such images gets `config.threshold`.
    (`quantile` < 1: that quantile of the runner-ups instead of the highest, for the *likely*
    labels of `propagate_labels`.)

    Before (all measured with `pga bench propagation`, docs/benchmarks.md): one threshold for
    every object, the (upper) median over the objects of each one's 95 % runner-up quantile —
    the `demo` home 62 % accurate, `kim` 39 %: the objects with look-alikes took them in above
    the shared cut. Per object, the 95 % quantile let in the 5 % of pictures where a look-alike
    scores like the object (59 %); the highest runner-up, 90 % (coverage 61 %, as before). And
    the first version cut the per-image *best* scores with Otsu's method, which split "same kind
    of thing" from "nothing like it" and let every look-alike in.
    """
    return bars_at(runner_up_scores(emb, labels, fixed, initial, image_ids, config), config,
                   quantile)  # fmt: skip


def runner_up_scores(emb, labels, fixed, initial, image_ids, config) -> list[np.ndarray | None]:
    """Per object index: its runner-up score in each image with two or more proposals (see
    `calibrated_thresholds`), or None where it has too few (< 4) such images or no seed."""
    seeds = fixed & (labels >= 0)
    k = int(labels[seeds].max()) + 1 if seeds.any() else 0
    if k == 0:
        return []
    w = np.where(initial, config.taught_weight, 1.0)
    proto = np.zeros((k, emb.shape[1]))
    for u in range(k):
        m = seeds & (labels == u)
        if m.any():
            proto[u] = (emb[m] * w[m, None]).sum(0) / max(w[m].sum(), 1e-9)
    free = np.flatnonzero(~fixed)
    scores = emb[free] @ proto.T  # (F, K): S(o, u) against the seeds
    order = np.argsort(image_ids[free], kind="stable")
    imgs = image_ids[free][order]
    starts = np.flatnonzero(np.r_[True, imgs[1:] != imgs[:-1]])
    ends = np.r_[starts[1:], len(imgs)]
    pairs = [(a, b) for a, b in zip(starts, ends, strict=True) if b - a >= 2]
    out: list[np.ndarray | None] = []
    for u in range(k):
        col = scores[order, u]
        second = np.array([np.partition(col[a:b], -2)[-2] for a, b in pairs])
        out.append(second if len(second) >= 4 and (seeds & (labels == u)).any() else None)
    return out


def bars_at(runner_ups: list[np.ndarray | None], config, quantile: float = 1.0) -> np.ndarray:
    """(K,) thresholds: the `quantile` of each object's runner-up scores; `config.threshold`
    for an object without enough of them."""
    return np.array(
        [float(config.threshold) if r is None else float(np.quantile(r, quantile))
         for r in runner_ups],
        dtype=np.float64,
    )  # fmt: skip


OVERSIZE = 1.4  # a box this many times the object's median box diagonal is two objects
OVERSIZE_MIN_NODES = 8  # ... judged once the object has this many propagated nodes


def drop_oversized(labels, boxes, fixed) -> np.ndarray:
    """Unlabel propagated nodes whose box is far bigger than the object's other propagated
    boxes: a proposal that merged the object with its neighbours (two pill bottles side by
    side, one box) looks like the object, and the threshold lets it in.

    The Reminiscence boxes of one object differ in size by perspective and pose: their
    diagonals stay within ~1.3 of the median (the table spans ~0.9-1.6 m from the camera); a
    second object beside the first makes the diagonal ~1.5-1.7 times as long. Judged on the
    object's propagated nodes only (the views are close-ups, far bigger). On the `demo` home
    this removed the 2 merged boxes among its 369 propagated labels, on `kim` 1 of 204, and no
    right label on either (`pga bench propagation`; the factor was checked on those homes).
    """
    out = np.array(labels, copy=True)
    diag = np.hypot(boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1])
    for u in np.unique(out[(out >= 0) & ~fixed]):
        rows = np.flatnonzero((out == u) & ~fixed)
        if len(rows) >= OVERSIZE_MIN_NODES:
            out[rows[diag[rows] > OVERSIZE * np.median(diag[rows])]] = -1
    return out


def one_per_image(labels, confidence, image_ids, fixed) -> np.ndarray:
    """Keep, per image and object, only the most confident propagated node (an object is in
    one place at a time); the others go back to unlabelled."""
    out = np.array(labels, copy=True)
    taken = {(int(image_ids[r]), int(out[r])) for r in np.flatnonzero((out >= 0) & fixed)}
    best: dict[tuple[int, int], int] = {}
    for r in np.flatnonzero((out >= 0) & ~fixed):
        if (int(image_ids[r]), int(out[r])) in taken:  # the image already shows it, taught
            out[r] = -1
            continue
        key = (int(image_ids[r]), int(out[r]))
        if key not in best or confidence[r] > confidence[best[key]]:
            if key in best:
                out[best[key]] = -1
            best[key] = int(r)
        else:
            out[r] = -1
    return out


@dataclass
class PropagationStats:
    objects: int
    nodes: int
    propagated: dict[int, int]  # object id -> nodes labelled by propagation
    iterations: int
    seconds: float
    threshold: float = float("nan")  # the lowest of the objects' thresholds
    thresholds: dict[int, float] = field(default_factory=dict)  # object id -> its threshold
    likely: dict[int, int] = field(default_factory=dict)  # node id -> object (`Propagated`)


@dataclass
class Propagated:
    """Propagation's answer for a node table: an object id (or -1) and a source per node."""

    labels: np.ndarray  # (N,) object id, -1 = none
    sources: np.ndarray  # (N,) "taught" / "view" / "corrected" / "propagated" / ""
    confidence: np.ndarray  # (N,) NaN where not propagated
    threshold: float  # the lowest threshold a node had to beat
    iterations: int
    thresholds: dict[int, float] = field(default_factory=dict)  # object id -> its threshold
    # (N,) object id where a node is *likely* that object but not sure (-1 elsewhere, and on
    # every labelled node): above the object's LIKELY_QUANTILE runner-up score, not above the
    # highest; fine-tuning takes these with a small weight (`agent.personal`). Never stored.
    likely: np.ndarray | None = None


def propagation_embeddings(table, head: bool = True) -> np.ndarray:
    """The node table's embeddings as propagation compares them: through the instance head
    (`agent.head`) when one is trained for their encoder, beside the instance encoder's
    vectors when the table carries them (`learning_table`; `instance_space`); `head=False`:
    the stored embeddings alone."""
    from agent.head import load_head, project
    from skills.encoders.instance import instance_space

    emb = np.asarray(table.embeddings(), dtype=np.float32)
    if not head or len(table) == 0:
        return emb
    encoders = set(np.unique(table.encoder_ids).tolist())
    weights = load_head(encoders.pop()) if len(encoders) == 1 else None
    inst = table.aligned_embeddings() if hasattr(table, "aligned_embeddings") else None
    return instance_space(project(emb, weights), inst)


def propagate_labels(
    table,
    emb=None,
    config=None,
    views: bool = True,
    calibrate: bool = True,
    head: bool = True,
    passes: int = PASSES,
):
    """Propagate a node table's taught / view / corrected labels (Sec. III-C), in memory.

    `views=False` is PassivePGA: only the taught images seed it, the views stay out of the
    graph. Without a `config` each object's threshold is calibrated on the table itself
    (`calibrated_thresholds`) and propagation makes `passes` pass(es); an object gets at most one
    node per image. Without `emb` the nodes are compared through the instance head and the
    instance encoder (`propagation_embeddings`).
    """
    from dataclasses import replace

    from skills.propagate import PropagationConfig, label_limits, propagate

    n = len(table)
    keep_fixed = table.fixed & (views | (table.sources != "view"))
    out_l = np.where(keep_fixed, table.labels, -1)
    out_s = np.where(keep_fixed, table.sources, "").astype(object)  # fixed-width str truncates
    conf = np.full(n, np.nan)
    object_ids = sorted({int(v) for v in table.labels[keep_fixed] if v >= 0})
    if n == 0 or not object_ids:
        return Propagated(out_l, out_s, conf, float("nan"), 0)
    index = {oid: k for k, oid in enumerate(object_ids)}
    # Nodes out of play (views in PassivePGA) neither vote nor move.
    active = views | (table.sources != "view")
    fixed = keep_fixed[active]
    labels = np.array([index[int(v)] if v >= 0 else -1 for v in out_l[active]])
    if emb is None:
        emb = propagation_embeddings(table, head)
    emb = np.asarray(emb, dtype=np.float32)[active]
    args = (emb, labels, fixed, table.is_initial[active] & fixed)
    image_ids = table.image_ids[active]
    boxes = np.asarray(table.boxes, np.float64)[active]

    def run(cfg):
        result = propagate(*args, cfg)
        one = one_per_image(result.labels, result.confidence, image_ids, fixed)
        new = drop_oversized(one, boxes, fixed)
        return result, new, (one >= 0) & (new < 0)  # the last: dropped as merged boxes

    likely_config = None
    if config is None:
        config = PropagationConfig()
        if calibrate:
            ups = runner_up_scores(*args, image_ids, config)  # once, for both cuts
            cut = {q: bars_at(ups, config, q) for q in (1.0, LIKELY_QUANTILE)}
            likely_config, config = (
                replace(config, threshold=float(cut[q].min()),
                        label_thresholds=tuple(float(b) for b in cut[q]), max_iterations=passes)
                for q in (LIKELY_QUANTILE, 1.0)
            )  # fmt: skip
    result, new, oversized = run(config)
    rows = np.flatnonzero(active)
    for k, r in enumerate(rows):
        if not fixed[k] and new[k] >= 0:
            out_l[r] = object_ids[int(new[k])]
            out_s[r] = "propagated"
            conf[r] = result.confidence[k]
    likely = np.full(n, -1)
    if likely_config is not None:
        _, maybe, _ = run(likely_config)
        sure = {(int(i), int(u)) for i, u in zip(image_ids[new >= 0], new[new >= 0], strict=True)}
        for k, r in enumerate(rows):
            if not fixed[k] and new[k] < 0 and not oversized[k] and maybe[k] >= 0 and (
                int(image_ids[k]), int(maybe[k])) not in sure:  # fmt: skip
                likely[r] = object_ids[int(maybe[k])]
    bars = label_limits(config, len(object_ids))
    thresholds = {oid: float(bars[k]) for k, oid in enumerate(object_ids)}
    return Propagated(out_l, out_s, conf, float(config.threshold), int(result.iterations),
                      thresholds, likely)  # fmt: skip


def run_propagation(
    memory,
    encoder_id: str,
    config=None,
    views: bool = True,
    calibrate: bool = True,
    head: bool = True,
    passes: int = PASSES,
) -> PropagationStats:
    """`propagate_labels` over the memory's nodes, written back as "propagated" labels."""
    t0 = time.monotonic()
    table = learning_table(memory, encoder_id)
    res = propagate_labels(table, None, config, views, calibrate, head, passes)
    prop = res.sources == "propagated"
    # one transaction: this encoder's nodes get the new labels and lose the stale ones; the
    # nodes of another encoder (a memory made with a different one) keep theirs
    stale = (table.sources == "propagated") & ~prop
    write = prop | stale
    if write.any():
        labels = np.where(prop, res.labels, -1)[write]
        conf = np.where(prop, res.confidence, np.nan)[write]  # NaN: no confidence
        memory.set_labels(table.ids[write], labels, "propagated", conf)
    objects = sorted({int(v) for v in table.labels[table.fixed] if v >= 0})
    counts = {oid: int(((res.labels == oid) & prop).sum()) for oid in objects}
    likely = {} if res.likely is None else likely_by_node(table.ids, res.likely)
    seconds = time.monotonic() - t0
    return PropagationStats(
        len(objects), len(table), counts, res.iterations, seconds, res.threshold, res.thresholds,
        likely,
    )  # fmt: skip


def likely_by_node(node_ids: np.ndarray, likely: np.ndarray) -> dict[int, int]:
    """{node id: object id} of a `Propagated.likely` array over a table with these node ids."""
    rows = np.flatnonzero(likely >= 0)
    return dict(zip(node_ids[rows].tolist(), likely[rows].tolist(), strict=True))
