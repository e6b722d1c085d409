"""`pga bench proposals`: how well the RGB-D object proposals box the objects on the table.

For each arrangement kind (sparse, heterogeneous, homogeneous, cluttered) it lays `--scenes`
seeded tables, spread round-robin over the households, renders the table camera (D435-like
depth noise on by default), runs `skills.proposals.propose` and scores the boxes against the
simulation's visible-pixel truth boxes (`Scene.segmentation`, used for scoring only).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from benchmarks import results
from benchmarks.cli import command_line

KINDS = ("sparse", "heterogeneous", "homogeneous", "cluttered")
IOU = 0.5  # a proposal finds an object at IoU > 0.5, the paper's grounding metric (Sec. V-A)
IOU_TIGHT = 0.8  # the paper's stricter threshold, reported for box tightness
# [px] an object on the table is a target when at least this many of its pixels are visible:
# ~12 x 12 px, the size of a key ring at the far edge. Fewer: mostly hidden behind another
# object. Objects in view with fewer pixels are still reported (recall_in_view_*).
VISIBLE_PIXELS = 150
IN_VIEW_PIXELS = 30  # [px] Scene.truth_boxes' default rule for "in view"
INVALID_OBJECT_FRACTION = 0.5  # a proposal with less of its pixels on objects is an invalid box
OTHER_OBJECT_FRACTION = 0.2  # a miss is "merged" when its best proposal has this much of another
FOUND_FRACTION = 0.2  # ... and "undetected" when no proposal covers this much of it
TARGETS = {
    "recall_sparse": results.Target(">=", 0.95),
    "recall_heterogeneous": results.Target(">=", 0.95),
    "recall_homogeneous": results.Target(">=", 0.95),
    "recall_cluttered": results.Target(">=", 0.85),
}
PROGRESS_EVERY = 10  # scenes between progress lines


@dataclass
class _Tally:
    """Counts for one arrangement kind."""

    scenes: int = 0
    skipped: int = 0  # arrangements the sampler could not fit
    targets: int = 0
    found: int = 0
    found_tight: int = 0
    in_view: int = 0
    found_in_view: int = 0
    proposals: int = 0
    matched: int = 0  # proposals that match an object in view (one-to-one, IoU > 0.5)
    invalid: int = 0  # proposals mostly off objects: table, robot arm, noise
    ms: list[float] = field(default_factory=list)
    misses: Counter[str] = field(default_factory=Counter)
    by_category: dict[str, list[int]] = field(default_factory=lambda: defaultdict(lambda: [0, 0]))


def iou(a: Sequence[int], b: Sequence[int]) -> float:
    """Intersection over union of two (x1, y1, x2, y2) boxes [px], x2/y2 exclusive."""
    iw = min(a[2], b[2]) - max(a[0], b[0])
    ih = min(a[3], b[3]) - max(a[1], b[1])
    if iw <= 0 or ih <= 0:
        return 0.0
    inter = iw * ih
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union


def match(
    boxes: Sequence[Sequence[int]], truth: Mapping[str, Sequence[int]], threshold: float
) -> dict[str, int]:
    """Greedy one-to-one matching, best IoU first: object name -> proposal index."""
    pairs = sorted(
        ((iou(b, t), i, n) for i, b in enumerate(boxes) for n, t in truth.items()),
        key=lambda x: (-x[0], x[1], x[2]),
    )
    used: set[int] = set()
    out: dict[str, int] = {}
    for value, i, name in pairs:
        if value <= threshold:
            break
        if i not in used and name not in out:
            used.add(i)
            out[name] = i
    return out


def visible_boxes(
    seg: np.ndarray, names: Sequence[str]
) -> tuple[dict[str, tuple[int, int, int, int]], dict[str, int]]:
    """Box (x1, y1, x2, y2) [px] and visible pixel count of every object seen in `seg`
    (the rule of `Scene.truth_boxes`, without its pixel minimum)."""
    boxes, counts = {}, {}
    flat = seg.ravel()
    ok = flat >= 0
    ids = np.flatnonzero(ok)
    w = seg.shape[1]
    order = np.argsort(flat[ids], kind="stable")
    labels = flat[ids][order]
    cuts = np.flatnonzero(np.diff(labels)) + 1
    for group in np.split(ids[order], cuts) if ids.size else []:
        v, u = np.divmod(group, w)
        name = names[int(flat[group[0]])]
        boxes[name] = (int(u.min()), int(v.min()), int(u.max()) + 1, int(v.max()) + 1)
        counts[name] = int(group.size)
    return boxes, counts


def score_scene(
    tally: _Tally,
    proposals: Sequence,  # Sequence[skills.proposals.Proposal]
    seg: np.ndarray,
    names: Sequence[str],
    on_table: set[str],
) -> None:
    """Add one scene's proposals, scored against the segmentation truth, to `tally`."""
    boxes, counts = visible_boxes(seg, names)
    in_view = {n: b for n, b in boxes.items() if n in on_table and counts[n] >= IN_VIEW_PIXELS}
    targets = {n: b for n, b in in_view.items() if counts[n] >= VISIBLE_PIXELS}
    pboxes = [p.box for p in proposals]
    hit = match(pboxes, targets, IOU)
    hit_all = match(pboxes, in_view, IOU)
    tally.scenes += 1
    tally.targets += len(targets)
    tally.found += len(hit)
    tally.found_tight += len(match(pboxes, targets, IOU_TIGHT))
    tally.in_view += len(in_view)
    tally.found_in_view += len(hit_all)
    tally.proposals += len(pboxes)
    tally.matched += len(hit_all)
    index = {n: i for i, n in enumerate(names)}
    for p in proposals:
        on_objects = float(np.mean(seg[p.mask] >= 0)) if p.mask.any() else 0.0
        if on_objects < INVALID_OBJECT_FRACTION:
            tally.invalid += 1
    for name in targets:
        category = name.rsplit("_", 1)[0]
        tally.by_category[category][1] += 1
        if name in hit:
            tally.by_category[category][0] += 1
            continue
        obj = seg == index[name]
        cover = [int(np.count_nonzero(p.mask & obj)) for p in proposals]
        best = int(np.argmax(cover)) if cover else -1
        if best < 0 or cover[best] < FOUND_FRACTION * counts[name]:
            tally.misses["undetected"] += 1
            continue
        mask = proposals[best].mask
        others = seg[mask]
        others = others[(others >= 0) & (others != index[name])]
        biggest_other = int(np.bincount(others).max()) if others.size else 0
        if biggest_other >= OTHER_OBJECT_FRACTION * int(mask.sum()):
            tally.misses["merged with a touching object"] += 1
        else:
            tally.misses["split or box off (part of the object)"] += 1


def _ratio(a: int, b: int) -> float:
    return round(a / b, 4) if b else 0.0


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench proposals", description=__doc__)
    parser.add_argument("--scenes", type=int, default=200, help="scenes per kind")
    parser.add_argument("--households", default="kim,garcia,demo")
    parser.add_argument("--kinds", default=",".join(KINDS))
    parser.add_argument(
        "--noise",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="D435-like depth noise and edge dropout (default: on)",
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    kinds = [k for k in args.kinds.split(",") if k]
    unknown = sorted(set(kinds) - set(KINDS))
    if unknown:
        parser.error(f"unknown kinds {unknown}; choose from {', '.join(KINDS)}")
    names = [h for h in args.households.split(",") if h]
    if args.scenes < 1 or not names:
        parser.error("need --scenes >= 1 and at least one household")

    from skills.proposals import propose
    from world.household import load_household
    from world.sampler import ArrangementError, lay, sample
    from world.scene import CameraConfig, Scene, SceneConfig

    tallies = {k: _Tally() for k in kinds}
    total = args.scenes * len(kinds)
    done = 0
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0]
    checked_truth = False
    for h_index, household_name in enumerate(names):
        household = load_household(household_name)
        cfg = SceneConfig(camera=CameraConfig(depth_noise=args.noise))
        with Scene(household.instances, cfg) as scene:
            for k_index, kind in enumerate(kinds):
                tally = tallies[kind]
                for i in range(h_index, args.scenes, len(names)):
                    done += 1
                    seed = args.seed * 100_000 + i
                    try:
                        arrangement = sample(household.instances, kind, seed)
                    except ArrangementError as exc:
                        tally.skipped += 1
                        print(f"  skipped {household_name} {kind} seed {seed}: {exc}")
                        continue
                    lay(scene, arrangement)
                    frame = scene.render(np.random.default_rng([args.seed, k_index, i]))
                    t0 = time.perf_counter()
                    props = propose(frame)
                    tally.ms.append((time.perf_counter() - t0) * 1000)
                    seg = scene.segmentation()
                    if not checked_truth:  # our box rule is Scene.truth_boxes' rule
                        boxes, counts = visible_boxes(seg, scene.object_names)
                        ours = {n: b for n, b in boxes.items() if counts[n] >= IN_VIEW_PIXELS}
                        if ours != scene.truth_boxes(IN_VIEW_PIXELS):
                            raise RuntimeError("visible_boxes disagrees with Scene.truth_boxes")
                        checked_truth = True
                    on = set(scene.on_table()) & set(arrangement.names)
                    score_scene(tally, props.items, seg, scene.object_names, on)
                    if done % PROGRESS_EVERY == 0 or done == total:
                        elapsed = time.perf_counter() - t_start
                        print(
                            f"[{done}/{total}] {household_name} {kind}: recall so far "
                            f"{_ratio(tally.found, tally.targets):.3f}, {elapsed:.0f} s",
                            flush=True,
                        )

    load = (round(load_start, 2), round(os.getloadavg()[0], 2))
    metrics: dict[str, float] = {}
    details: dict[str, dict] = {"misses": {}, "recall_by_category": {}, "ms_spread": {}}
    details["load_average_1min"] = {"start": load[0], "end": load[1]}
    all_ms: list[float] = []
    for kind, t in tallies.items():
        metrics[f"recall_{kind}"] = _ratio(t.found, t.targets)
        metrics[f"recall_iou80_{kind}"] = _ratio(t.found_tight, t.targets)
        metrics[f"recall_in_view_{kind}"] = _ratio(t.found_in_view, t.in_view)
        metrics[f"precision_{kind}"] = _ratio(t.matched, t.proposals)
        metrics[f"invalid_rate_{kind}"] = _ratio(t.invalid, t.proposals)
        metrics[f"proposals_per_scene_{kind}"] = round(t.proposals / max(t.scenes, 1), 2)
        metrics[f"targets_per_scene_{kind}"] = round(t.targets / max(t.scenes, 1), 2)
        metrics[f"scenes_{kind}"] = t.scenes
        if t.ms:
            metrics[f"ms_per_frame_{kind}"] = round(statistics.median(t.ms), 1)
            details["ms_spread"][kind] = _spread(t.ms)
        details["misses"][kind] = dict(t.misses)
        details["recall_by_category"][kind] = {
            c: {"found": f, "targets": n, "recall": _ratio(f, n)}
            for c, (f, n) in sorted(t.by_category.items())
        }
        if t.skipped:
            details.setdefault("skipped_arrangements", {})[kind] = t.skipped
        all_ms += t.ms
    if all_ms:
        spread = _spread(all_ms)
        metrics["ms_per_frame_median"] = spread["median"]
        metrics["ms_per_frame_p10"] = spread["p10"]
        metrics["ms_per_frame_p90"] = spread["p90"]
    targets = {k: v for k, v in TARGETS.items() if k in metrics}
    res = results.BenchResult(
        "proposals", args.seed, metrics, targets, notes=_notes(args, tallies, load), details=details
    )
    path = results.write(res, command_line("proposals", argv))
    met = res.met()
    for k, v in metrics.items():
        mark = ("  met" if met[k] else "  MISSED") if k in met else ""
        print(f"{k:>34}: {v}{mark}")
    print(f"wrote {path}")
    return 0


def _spread(ms: list[float]) -> dict[str, float]:
    q = np.percentile(ms, [10, 50, 90])
    return {
        "median": round(float(q[1]), 1),
        "p10": round(float(q[0]), 1),
        "p90": round(float(q[2]), 1),
        "max": round(max(ms), 1),
        "frames": len(ms),
    }


def _notes(args: argparse.Namespace, tallies: dict[str, _Tally], load: tuple[float, float]) -> str:
    misses = "; ".join(
        f"{kind}: " + (", ".join(f"{n} {why}" for why, n in t.misses.most_common()) or "none")
        for kind, t in tallies.items()
    )
    noise = (
        "on (D435-like: noise growing with z^2, 1 mm steps, dropout at depth edges)"
        if args.noise
        else "off"
    )
    return f"""
{args.scenes} seeded tables per kind (households {args.households}, round-robin; arrangement
seed `100000 * seed + i`), 640 x 480 table camera, depth noise {noise}. One `propose(frame)`
call per frame, timed alone (median ms per frame; p10/p90 and per-kind spread in the JSON) on
this machine's CPU with whatever else was running: the 1-minute load average was {load[0]} at
the start and {load[1]} at the end (the machine has {os.cpu_count()} cores), so the timings
are upper bounds.

* **Targets** are the objects laid on the table with at least {VISIBLE_PIXELS} visible pixels
  in the segmentation (truth, used only for scoring); objects hidden behind others below that
  count are not targets, but `recall_in_view_*` scores every object with >= {IN_VIEW_PIXELS}
  visible pixels (`Scene.truth_boxes`' rule), hard cases included.
* **recall**: targets matched one-to-one (greedy, best IoU first) by a proposal box at
  IoU > {IOU} against the visible-pixel box; `recall_iou80_*` at IoU > {IOU_TIGHT}.
* **precision**: proposals matching an object in view (IoU > {IOU}); the rest are parts of
  objects, boxes around several objects, or invalid boxes.
* **invalid_rate**: proposals with less than {INVALID_OBJECT_FRACTION:.0%} of their pixels on
  any object (table, robot arm, noise: the paper's "invalid boxes").
* Misses by cause ({misses}). "Merged": the best proposal also holds another object that
  touches it, typically two flat objects of the same height side by side, which a top-down
  height map cannot part. "Split": an object seen in pieces (around an occluder) or a part
  cut off. Per-category recall is in the JSON `details`.
"""


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
