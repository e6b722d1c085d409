"""An instance head: a linear map on the encoder's embeddings that tells look-alikes apart.

Frozen ImageNet features (+ colour) rank a person's pill bottle close to every other white
pill bottle, so propagation cannot tell "my pills" from the look-alikes beside them
(shared/ref/stack-notes.md §6). The head is trained contrastively (supervised contrastive
loss, SupCon) on crops of the *pre-training* households only: crops of the same object in
different tables are positives, everything else — its look-alikes included — negatives. It
learns which differences mean "another object" (an accent colour, a logo, a cap) and which
do not (pose, place, lighting), and it is applied to the stored embeddings, so nothing is
re-encoded. Evaluation households are never seen (their objects share no instance with the
pre-training homes).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

HEAD_PATH = Path(__file__).resolve().parents[1] / "skills" / "assets" / "instance_head.npz"
HEAD_DIM = 256
TEMPERATURE = 0.1  # SupCon temperature (the stack notes' probe used 0.1)

Progress = Callable[[float, str], None]


def project(emb: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
    """Embeddings (N, D) through the head, unit rows; unchanged when there is no head."""
    if weights is None:
        return np.asarray(emb, dtype=np.float32)
    z = np.asarray(emb, dtype=np.float32) @ weights
    return (z / np.maximum(np.linalg.norm(z, axis=1, keepdims=True), 1e-9)).astype(np.float32)


LOOKALIKE_WEIGHT = 8.0  # log-probability per unit of similarity margin (see below)


def penalise_lookalikes(
    probs: np.ndarray, z: np.ndarray, prototypes: np.ndarray, target: int
) -> np.ndarray:
    """Grounding probabilities (N + 1,) re-weighted by what the memory knows of the person's
    *other* objects: a proposal that looks more like another known object (its head-space
    similarity to that object's taught and view crops is higher than to the target's) loses
    LOOKALIKE_WEIGHT × the margin in log-probability; the others and "not here" keep theirs.

    `z`: (N, H) the proposals through the head; `prototypes`: (K, H) unit means of each known
    object's taught and view nodes; `target`: the row of the object asked for. Telling "my
    vitamins" from "my sleeping pills" this way needs no propagated labels, which look-alikes
    make unreliable; it never boosts a proposal, so it cannot make an absent object present.
    """
    if len(prototypes) < 2 or len(z) == 0:
        return probs
    s = z @ prototypes.T  # (N, K)
    others = np.delete(s, target, axis=1).max(axis=1)
    margin = np.minimum(s[:, target] - others, 0.0)
    return _push_down(probs, LOOKALIKE_WEIGHT * margin)


def _push_down(probs: np.ndarray, penalty: np.ndarray) -> np.ndarray:
    """(N + 1,) probabilities with each proposal's log-probability changed by `penalty`
    (N,), ≤ 0, and "not here" left as it is; renormalised."""
    logits = np.log(np.maximum(np.asarray(probs, dtype=np.float64), 1e-12))
    logits[:-1] += penalty
    e = np.exp(logits - logits.max())
    return (e / e.sum()).astype(np.float32)


def prototypes(z: np.ndarray, labels: np.ndarray) -> tuple[list[int], np.ndarray]:
    """(object ids, (K, H) unit means of each object's rows of `z`) over the rows whose label
    is an object (≥ 0): what `penalise_lookalikes` compares proposals with."""
    ids = sorted({int(v) for v in labels if v >= 0})
    protos = np.zeros((len(ids), z.shape[1] if z.ndim == 2 else 1), dtype=np.float32)
    for k, oid in enumerate(ids):
        p = z[labels == oid].mean(axis=0)
        protos[k] = p / max(float(np.linalg.norm(p)), 1e-9)
    return ids, protos


# How far a proposal may fall below what the person's object itself looked like on the tables
# where it was found (`unlike_own_look`); chosen on the `demo` household (docs/learning.md, §4).
UNLIKE_WEIGHT = 8.0  # log-probability per unit of similarity below the object's own floor
OWN_FLOOR_QUANTILE = 0.05  # the floor: this quantile of its own nodes' similarity to their mean
OWN_USUAL_QUANTILE = 0.10  # "looks like it usually does": at least this quantile (see below)
OWN_MIN_NODES = 5  # fewer table nodes than this: no floor (one crop says nothing of its spread)
OWN_USUAL_MIN_NODES = 20  # and no `usual` (a 10 % quantile of fewer is its lowest one or two)
OWN_SOURCES = ("taught", "propagated", "corrected")  # table pictures; views are close-ups


@dataclass(frozen=True)
class OwnLook:
    """What one object looks like on the table, in the look-alike space: the unit mean of its
    taught, propagated and corrected nodes, and the floor that nearly all of them (1 -
    OWN_FLOOR_QUANTILE) reach in similarity to that mean — None with too few nodes."""

    mean: np.ndarray  # (H,)
    floor: float | None
    nodes: int
    usual: float | None = None  # the OWN_USUAL_QUANTILE of the same similarities


def own_looks(z: np.ndarray, labels: np.ndarray, sources: np.ndarray) -> dict[int, OwnLook]:
    """{object id: OwnLook} from the rows of `z` labelled an object from a table picture
    (`OWN_SOURCES`)."""
    labels = np.asarray(labels)
    sources = np.asarray(sources, dtype=object)
    table = np.isin(sources, OWN_SOURCES) & (labels >= 0)
    out = {}
    for oid in sorted({int(v) for v in labels[table]}):
        mine = table & (labels == oid)
        rows = np.asarray(z, dtype=np.float32)[mine]
        mean = rows.mean(axis=0)
        mean = mean / max(float(np.linalg.norm(mean)), 1e-9)
        sims = rows @ mean
        floor = usual = None
        if len(rows) >= OWN_MIN_NODES:
            floor = float(np.quantile(sims, OWN_FLOOR_QUANTILE))
        if len(rows) >= OWN_USUAL_MIN_NODES:
            usual = float(np.quantile(sims, OWN_USUAL_QUANTILE))
            taught = sims[sources[mine] == "taught"]
            if len(taught) and float(taught.mean()) < usual:
                # the picture the person showed does not look "usual": the labels found on
                # the tables are mostly look-alikes, so this is not the object's own look
                usual = None
        out[oid] = OwnLook(mean.astype(np.float32), floor, len(rows), usual)
    return out


def unlike_own_look(probs: np.ndarray, z: np.ndarray, look: OwnLook) -> np.ndarray:
    """Grounding probabilities (N + 1,) with every proposal that looks less like the object
    than nearly all of its own table appearances did (below `look.floor`) losing
    UNLIKE_WEIGHT × the shortfall in log-probability, so that "not here" gains where nothing
    on the table looks like the person's object; unchanged without a floor. It never boosts
    a proposal. On GraspMine-Sim it raised absent-object rejection by about ten points and
    cost a few right answers on cluttered tables (docs/benchmarks.md, graspmine)."""
    if len(z) == 0 or look.floor is None:
        return probs
    s = np.asarray(z, dtype=np.float64) @ look.mean
    return _push_down(probs, UNLIKE_WEIGHT * np.minimum(s - look.floor, 0.0))


def among_lookalikes(grounding, z: np.ndarray, ids: list[int], protos: np.ndarray, object_id: int,
                     threshold: float, own: OwnLook | None = None):  # fmt: skip
    """A grounding of `object_id` with `penalise_lookalikes` applied (`z`: the frame's
    proposals in the prototypes' space; skipped where the memory knows fewer than two objects
    or not this one), then `unlike_own_look` with `own`, the object's look (where known);
    unchanged where the frame has no proposal. Where only the own-look check turned the answer
    into "not here", `Grounding.doubted` is the proposal it ruled out (the agent asks); where
    the grounder itself said "not here", `Grounding.looks_like` is a proposal that looks like
    the object usually does (`looks_like_own`); where the answer is a proposal less like the
    object than its usual look (`OwnLook.usual`), `Grounding.unusual` is set (the agent asks
    before it fetches it)."""
    from skills.ground import NOT_HERE, grounding_from_probs

    if len(z) == 0:
        return grounding
    probs = grounding.probs
    if object_id in ids and len(ids) >= 2:
        probs = penalise_lookalikes(probs, z, protos, ids.index(object_id))
    before = probs
    if own is not None:
        probs = unlike_own_look(probs, z, own)
    if probs is grounding.probs:
        return grounding
    out = grounding_from_probs(probs, threshold)
    if out.best == NOT_HERE and probs is not before:
        first = grounding_from_probs(before, threshold)
        if first.best != NOT_HERE:  # only the own-look check says "not here": worth asking
            out = replace(out, doubted=first.best, doubted_confidence=first.confidence)
    if out.best == NOT_HERE and out.doubted == NOT_HERE and own is not None:
        out = replace(out, looks_like=looks_like_own(z, own))
    elif out.best != NOT_HERE and own is not None and own.usual is not None:
        out = replace(out, unusual=bool(float(z[out.best] @ own.mean) < own.usual))
    return out


def looks_like_own(z: np.ndarray, look: OwnLook) -> int:
    """The proposal that looks most like the object usually does on the tables where it was
    found — its similarity to `look.mean` at least `look.usual`, reached by 90 % of those
    appearances — or NOT_HERE. Where the grounder says "not here", the agent asks about this
    one instead ("is this your …?"): on the `demo` home (N = 400) that turned 36 of 41 wrong
    "I can't see it" answers into right questions, and asked about a wrong object on 1 of
    126 tables without the object (docs/learning.md, §4)."""
    from skills.ground import NOT_HERE

    if len(z) == 0 or look.usual is None:
        return NOT_HERE
    s = np.asarray(z, dtype=np.float64) @ look.mean
    return int(np.argmax(s)) if float(s.max()) >= look.usual else NOT_HERE


def load_head(encoder_id: str, path: Path = HEAD_PATH) -> np.ndarray | None:
    """The head for this encoder, or None (propagation then uses the raw embeddings)."""
    if not path.exists():
        return None
    data = np.load(path, allow_pickle=False)
    if str(data["encoder_id"]) != encoder_id:
        return None
    return np.asarray(data["weights"], dtype=np.float32)


def head_fingerprint(path: Path = HEAD_PATH) -> str:
    """A short hash of the head file (or another model file at `path`; "none" without one),
    for caches of learned memories."""
    if not path.exists():
        return "none"
    import hashlib

    return hashlib.sha1(path.read_bytes()).hexdigest()[:12]


def collect(scenes_per_household: int, seed: int, encoder, progress: Progress | None = None):
    """(embeddings (N, D), instance labels (N,)) of proposals matched to sim objects of the
    pre-training households."""
    from agent.training import pretrain_frames

    xs, ys = [], []
    for house, lf in pretrain_frames(
        scenes_per_household, seed * 10_000 + 5000, encoder, "head", progress
    ):
        for i, t in enumerate(lf.truth_index):
            if t >= 0:
                xs.append(np.asarray(lf.features.visual[i]))  # type: ignore[attr-defined]
                ys.append(f"{house}/{lf.truth[t]['name']}")
    return np.stack(xs).astype(np.float32), np.array(ys)


def train(x: np.ndarray, y: np.ndarray, steps: int = 400, seed: int = 0, lr: float = 2e-3):
    """A linear SupCon head (D -> HEAD_DIM) on (x, y); returns the weights (D, HEAD_DIM)."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    classes, yi = np.unique(y, return_inverse=True)
    xt = torch.from_numpy(x)
    w = torch.nn.Parameter(torch.randn(x.shape[1], HEAD_DIM) / np.sqrt(x.shape[1]))
    opt = torch.optim.Adam([w], lr=lr)
    batch = min(512, len(x))
    for _ in range(steps):
        # Balanced batches: a few crops of many objects, so every anchor has positives.
        picks = []
        for c in rng.permutation(len(classes))[: max(2, batch // 8)]:
            members = np.flatnonzero(yi == c)
            picks += list(rng.choice(members, size=min(8, len(members)), replace=False))
        idx = torch.tensor(picks)
        z = torch.nn.functional.normalize(xt[idx] @ w, dim=1)
        lab = torch.from_numpy(yi[picks])
        sim = z @ z.T / TEMPERATURE
        eye = torch.eye(len(idx), dtype=torch.bool)
        sim = sim.masked_fill(eye, -1e9)
        pos = (lab[:, None] == lab[None, :]) & ~eye
        logp = torch.log_softmax(sim, dim=1)
        has = pos.any(1)
        loss = -(logp * pos).sum(1)[has] / pos.sum(1)[has]
        loss = loss.mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return w.detach().numpy().astype(np.float32)


def retrieval_accuracy(x: np.ndarray, y: np.ndarray, weights: np.ndarray | None) -> float:
    """Leave-one-out nearest neighbour: how often a crop's closest other crop is the same
    object (higher = look-alikes better separated)."""
    z = project(x, weights)
    s = z @ z.T
    np.fill_diagonal(s, -9.0)
    return float(np.mean(y[s.argmax(1)] == y))


def train_head(
    out: Path = HEAD_PATH, scenes: int = 150, seed: int = 0, progress: Progress | None = None
) -> dict:
    """Collect, train, check on held-out tables, save. Returns the stats."""
    from skills.encoder import load_encoder

    encoder = load_encoder()
    t0 = time.monotonic()
    x, y = collect(scenes, seed, encoder, progress)
    collect_s = time.monotonic() - t0
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(x))
    cut = int(0.8 * len(x))
    tr, va = order[:cut], order[cut:]
    t1 = time.monotonic()
    weights = train(x[tr], y[tr], seed=seed)
    train_s = time.monotonic() - t1
    stats = {
        "crops": len(x),
        "objects": len(np.unique(y)),
        "retrieval_raw": retrieval_accuracy(x[va], y[va], None),
        "retrieval_head": retrieval_accuracy(x[va], y[va], weights),
        "collect_seconds": round(collect_s, 1),
        "train_seconds": round(train_s, 1),
        "encoder_id": encoder.encoder_id,
        "command": f"pga train head --scenes {scenes} --seed {seed}",
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.stem + ".tmp.npz")
    np.savez(tmp, weights=weights, encoder_id=np.array(encoder.encoder_id))
    tmp.replace(out)
    out.with_suffix(".json").write_text(json.dumps(stats, indent=2) + "\n")
    return stats
