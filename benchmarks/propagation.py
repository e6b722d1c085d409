"""`pga bench propagation`: label propagation on a taught home, and at scale.

On the `demo` household with N = 400 Reminiscence tables and every personal object taught
once (`benchmarks.home`), propagation runs twice: PGA (taught image + rotate-and-capture
views seed it) and PassivePGA (the taught image only). Sim truth — which object each node's
box really shows — scores it: accuracy of the propagated labels, coverage of each object's
appearances, and the invalid-box rate (labels on boxes that are not one object). Then the
reference-vs-vectorised speed ratio and the vectorised time and memory on synthetic graphs.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from benchmarks import results
from benchmarks.cli import command_line


def score_home(
    home, views: bool, threshold: float | None, head: bool = True, passes: int | None = None
) -> dict[str, Any]:
    from agent.learning import PASSES, run_propagation
    from benchmarks.home import true_labels
    from memory import Memory
    from skills.propagate import PropagationConfig, propagation_metrics

    cfg = PropagationConfig(threshold=threshold) if threshold is not None else None
    with Memory.open(home.memory_dir) as mem:
        t0 = time.monotonic()
        calibrate = threshold is None
        stats = run_propagation(mem, home.encoder_id, cfg, views=views, calibrate=calibrate,
                                head=head, passes=passes or PASSES)  # fmt: skip
        seconds = time.monotonic() - t0
        table = mem.node_table(encoder_id=home.encoder_id)
        truth, is_object = true_labels(home, table)
        pred = np.where(table.labels >= 0, table.labels, -1)
        fixed = table.fixed if views else (table.fixed & (table.sources != "view"))
        propagated = table.sources == "propagated"
        m = propagation_metrics(pred, truth, is_object, propagated, fixed)
        names = {o.id: o.name for o in mem.list_objects()}
        likely = None
        if calibrate:  # the likely labels fine-tuning also takes (small weight; never stored)
            likely = np.array([stats.likely.get(int(i), -1) for i in table.ids])
    out = {k: float(v) for k, v in m.flat().items()}
    out["propagated_nodes"] = int(propagated.sum())
    out["threshold"] = float(stats.threshold)
    out["seconds"] = round(seconds, 2)
    if likely is not None:
        maybe = likely >= 0
        out["likely_n"] = int(maybe.sum())
        out["likely_accuracy"] = float(np.mean(likely[maybe] == truth[maybe])) if maybe.any() else 0
        out["likely_invalid_rate"] = float(np.mean(~is_object[maybe])) if maybe.any() else 0
    # per object (details only): its threshold, what it got, how often it is really there
    out["objects"] = {
        names.get(oid, str(oid)): {
            "threshold": round(bar, 4),
            "propagated": int((propagated & (pred == oid)).sum()),
            "right": int((propagated & (pred == oid) & (truth == oid)).sum()),
            "appearances": int(((truth == oid) & ~table.fixed).sum()),
            **({"likely": int((likely == oid).sum()),
                "likely_right": int(((likely == oid) & (truth == oid)).sum())}
               if likely is not None else {}),
        }
        for oid, bar in stats.thresholds.items()
    }  # fmt: skip
    return out


SWEEP = tuple(round(0.30 + 0.05 * k, 2) for k in range(14))  # 0.30 .. 0.95


def threshold_sweep(home, thresholds: Sequence[float] = SWEEP) -> dict:
    """PGA at fixed thresholds, compared in three spaces — the head and the instance encoder
    together (what the product uses), the head alone, the stored embeddings alone: whether
    *any* threshold separates an object's appearances from its look-alikes (a diagnostic of
    the features, not a tuning step — the product calibrates without truth)."""
    from agent.learning import learning_table, propagate_labels, propagation_embeddings
    from benchmarks.home import true_labels
    from memory import Memory
    from skills.propagate import PropagationConfig, propagation_metrics

    out: dict[str, list] = {}
    with Memory.open(home.memory_dir) as mem:
        full = learning_table(mem, home.encoder_id)
        plain = mem.node_table(encoder_id=home.encoder_id)  # no instance vectors
        truth, is_object = true_labels(home, full)
        spaces = {
            "head_instance": propagation_embeddings(full, True),
            "head": propagation_embeddings(plain, True),
            "no_head": propagation_embeddings(plain, False),
        }
        for name, emb in spaces.items():
            rows = []
            for t in thresholds:
                cfg = PropagationConfig(threshold=float(t))
                res = propagate_labels(full, emb, cfg, True, False)
                prop = res.sources == "propagated"
                m = propagation_metrics(res.labels, truth, is_object, prop, full.fixed).flat()
                rows.append({"threshold": float(t), "propagated": int(prop.sum()),
                             **{k: round(float(m[k]), 4) for k in
                                ("accuracy", "coverage_mean", "invalid_rate")}})  # fmt: skip
            out[name] = rows
    return out


def retrieval_quality(home) -> dict[str, dict[str, float]]:
    """How well each comparison space finds a taught object among the Reminiscence's crops,
    before any threshold: per object, the mean of its taught + view nodes (taught image ×11)
    ranks every Reminiscence node; `map` = mean average precision over the objects,
    `p_at_10` = precision of the 10 best-scoring images' best nodes (one per image)."""
    from agent.learning import learning_table, propagation_embeddings
    from benchmarks.home import true_labels
    from memory import Memory
    from skills.propagate import TAUGHT_WEIGHT

    with Memory.open(home.memory_dir) as mem:
        full = learning_table(mem, home.encoder_id)
        plain = mem.node_table(encoder_id=home.encoder_id)
    truth, _ = true_labels(home, full)
    inst = full.aligned_embeddings()
    spaces = {
        "head_instance": propagation_embeddings(full, True),
        "head": propagation_embeddings(plain, True),
        "no_head": propagation_embeddings(plain, False),
    }
    if inst is not None:
        spaces["instance"] = inst
    remi = full.image_kinds == "reminiscence"
    w = np.where(full.is_initial, TAUGHT_WEIGHT, 1.0)
    out: dict[str, dict[str, float]] = {}
    for name, emb in spaces.items():
        aps, p10 = [], []
        for oid in home.objects:
            seeds = full.fixed & (full.labels == oid)
            proto = (emb[seeds] * w[seeds, None]).sum(0)
            s = emb[remi] @ (proto / np.linalg.norm(proto))
            hit = (truth[remi] == oid)[np.argsort(-s)]
            if not hit.any():
                continue
            precision = np.cumsum(hit) / np.arange(1, len(hit) + 1)
            aps.append(float((precision * hit).sum() / hit.sum()))
            best: dict[int, int] = {}  # image -> index into s of its best node
            rows = np.flatnonzero(remi)
            for k, r in enumerate(rows):
                img = int(full.image_ids[r])
                if img not in best or s[k] > s[best[img]]:
                    best[img] = k
            top = sorted(best.values(), key=lambda k: -s[k])[:10]
            p10.append(float(np.mean(truth[rows[top]] == oid)))
        out[name] = {"map": round(float(np.mean(aps)), 4), "p_at_10": round(float(np.mean(p10)), 4)}
    return out


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench propagation", description=__doc__)
    parser.add_argument("--household", default="demo")
    parser.add_argument("-n", type=int, default=400, help="Reminiscence tables")
    parser.add_argument(
        "--threshold", type=float, default=None,
        help="fixed propagation threshold (default: calibrated per home)",
    )  # fmt: skip
    parser.add_argument("--scale", default="5000,100000,1000000", help="synthetic graph sizes")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from benchmarks.home import build_home
    from benchmarks.propagation_scale import scale_benchmark
    from skills.propagate import MAX_ITERATIONS

    home = build_home(args.household, n=args.n, seed=args.seed)
    sweep = threshold_sweep(home)
    quality = retrieval_quality(home)
    raw = score_home(home, views=True, threshold=args.threshold, head=False)
    paper = score_home(home, views=True, threshold=args.threshold, passes=MAX_ITERATIONS)
    passive = score_home(home, views=False, threshold=args.threshold)
    pga = score_home(home, views=True, threshold=args.threshold)  # last: the memory keeps it
    sizes = tuple(int(s) for s in args.scale.split(",") if s)
    scale = scale_benchmark(sizes=sizes, seed=args.seed) if sizes else {}
    metrics: dict[str, float] = {}
    for name, m in (("pga", pga), ("passive", passive), ("pga_no_head", raw),
                    ("pga_paper_passes", paper)):  # fmt: skip
        for k, v in m.items():
            if not isinstance(v, dict):  # the per-object rows go to the details only
                metrics[f"{name}_{k}"] = round(v, 4) if isinstance(v, float) else v
    ref = scale.get("reference", {})
    if ref:
        metrics["scale_5000_reference_seconds"] = round(ref["reference_time_s"], 2)
        metrics["scale_5000_vectorised_seconds"] = round(ref["vectorised_time_s"]["median"], 4)
        metrics["scale_5000_speedup"] = round(ref["speedup"], 1)
        metrics["scale_5000_labels_agree"] = int(bool(ref["labels_agree"]))
        metrics["scale_5000_inplace_disagreement"] = round(ref["inplace_disagreement"], 4)
    for size, m in scale.get("sizes", {}).items():
        metrics[f"scale_{size}_seconds"] = round(m["time_s"]["median"], 2)
        metrics[f"scale_{size}_peak_mb"] = round(m["peak_rss_mb"], 1)
    for name, q in quality.items():
        metrics[f"retrieval_{name}_map"] = q["map"]
        metrics[f"retrieval_{name}_p_at_10"] = q["p_at_10"]
    for name, rows in sweep.items():
        accs = [r["accuracy"] for r in rows if r["propagated"] >= 20]
        metrics[f"sweep_{name}_best_accuracy"] = round(max(accs), 4) if accs else float("nan")
    targets = {
        "pga_accuracy": results.Target(">=", 0.90),
        "pga_invalid_rate": results.Target("<=", 0.005),
    }
    big = [
        k for k in metrics if k.startswith("scale_") and "1000000" in k and k.endswith("seconds")
    ]
    if big:
        targets[big[0]] = results.Target("<=", 10.0)
    mem_key = [k for k in metrics if k.startswith("scale_") and "1000000" in k and "peak_mb" in k]
    if mem_key:
        targets[mem_key[0]] = results.Target("<=", 4096.0)
    notes = (
        f"Household `{args.household}`, N = {args.n} Reminiscence tables, every personal object "
        "taught once with A = 10 views. PGA seeds propagation with the taught image and the "
        "views, PassivePGA with the taught image only (views out of the graph). Accuracy = "
        "propagated labels that name the object the box really shows; invalid = propagated "
        "labels on boxes that are not one object (background, merged, part), as a fraction of "
        "propagated labels. The paper reports 79.4 % accuracy and 0.07 % invalid for PGA, 64.5 % "
        "and 83.7 % for PassivePGA. pga_no_head: PGA on the stored embeddings without the "
        "instance head (`agent/head.py`) and without the instance encoder; pga_paper_passes: PGA "
        "with the paper's up to 3 passes instead of the product's 1; *_likely_*: the nodes "
        "above an object's 95 % runner-up score but not above its highest (its threshold), "
        "which fine-tuning also takes with a small weight and which are never stored as "
        "labels (`agent.learning.propagate_labels`); pga (and passive) "
        "compare nodes through the head and the instance encoder together "
        "(`skills/encoders/instance.py`). sweep_*_best_accuracy: the best accuracy of PGA at "
        "any fixed threshold 0.30-0.95 with >= 20 propagated labels, in each space (truth "
        "picks it, so it is an upper bound of what a threshold can do with these features; "
        "the rows are in the JSON). retrieval_*: before any threshold, how well each space "
        "ranks an object's Reminiscence crops (mean AP over the objects; p_at_10: precision "
        "of the 10 best images' best nodes). "
        "Scale: synthetic embeddings, "
        "see `benchmarks/propagation_scale.py`: 5,000 nodes for the reference-vs-vectorised "
        "ratio, 100,000 nodes at 1280 dimensions and 1,000,000 at 384 (the instance head's "
        "256 + the instance encoder's 128: what propagation compares); time = median of "
        "repeats, peak = process RSS."
    )
    details = {"pga": pga, "passive": passive, "pga_no_head": raw, "pga_paper_passes": paper,
               "sweep": sweep,
               "retrieval": quality, "scale": scale}  # fmt: skip
    if home.untaught:
        notes += (
            f" Not taught (the teach failed three times: {', '.join(home.untaught)}); "
            "left out of the home's objects."
        )
    # the household is demo; another household's run is kept beside it
    name = "propagation" if args.household == "demo" else f"propagation_{args.household}"
    res = results.BenchResult(name, args.seed, metrics, targets, notes, details=details)
    path = results.write(res, command_line("propagation", argv))
    for k, v in metrics.items():
        print(f"{k:>40}: {v}")
    print(f"wrote {path}")
    return 0
