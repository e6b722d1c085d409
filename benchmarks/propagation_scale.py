"""Scale of label propagation (`skills.propagate`) on synthetic memory graphs.

`scale_benchmark()` returns plain numbers for `pga bench propagation` (the lead wires the CLI and
the result file):

* the reference (Algorithm 1 in Python loops, batch order) against the vectorised `propagate`
  on the same 5,000-node graph in the same run: both times, their ratio, and whether the labels
  agree; the reference runs every pass in full (no subset);
* `propagate` at 100,000 and 1,000,000 nodes: median and spread (min, max) of >= 3 timed runs
  and memory, in a fresh subprocess that only loads the saved graph and propagates: its peak
  RSS (interpreter + input + propagation: what the 4 GB bound is about), the RSS growth after
  loading, and tracemalloc's peak of numpy allocations inside one call;
* batch vs in-place (the released code's visiting order) label disagreement on the 5,000 graph,
  and accuracy / coverage / invalid-box rate of both against the synthetic truth.

Embedding width: EfficientNet-Lite0 gives 1280-d features, used wherever the float32 input fits
in half the memory budget (100k x 1280 = 0.5 GB); at 1,000,000 nodes 1280-d alone would be
5.1 GB, over the 4 GB budget, so that size uses 384-d — what the product's propagation
compares: the instance head's 256 dimensions beside the instance encoder's 128
(`skills.encoders.instance.instance_space`): 1.5 GB. The dict records the width of every run.
The reference runs on 256-d: its cost is Python loops over N x K pairs, nearly independent of
the width.

The synthetic graph (`synthetic_graph`): unit vectors around a shared mean direction (post-ReLU
CNN features are all positive, so unrelated crops are not orthogonal); 50 personal objects, each
with a seed of 1 taught image (weight x11) + 10 rotate-and-capture views (the paper's A = 10)
and appearances in 30 % of the nodes; the rest are other objects (55 %, 400 clutter centres,
a fifth of them look-alikes of a personal object) and invalid boxes (15 %: background, and
merged boxes holding a personal object and a neighbour). Each node deviates from its centre by
a random amount (view, light, occlusion). The threshold is `suggest_threshold`'s, per graph.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from skills.propagate import (
    PropagationConfig,
    propagate,
    propagate_reference,
    propagation_metrics,
    suggest_threshold,
)

FEATURE_DIM = 1280  # EfficientNet-Lite0 avg-pool width
PROJECTED_DIM = 384  # head (256) + instance encoder (128); where 1280-d does not fit the budget
REFERENCE_DIM = 256
MEMORY_BUDGET_GB = 4.0  # the bound for 1,000,000 nodes x 50 objects
SEED_VIEWS = 10  # rotate-and-capture views per object (paper: A = 10), plus 1 taught image
OBJECT_SHARE = 0.30  # nodes that are appearances of a personal object
INVALID_SHARE = 0.15  # background / merged boxes (no whole object)
CLUTTER_CENTRES = 400  # other (non-personal) objects of the home
LOOKALIKE_SHARE = 0.2  # clutter centres made look-alikes of a personal object
MEAN_WEIGHT = 0.6  # weight of the shared mean direction in every centre
NOISE = (0.5, 1.3)  # range of a node's deviation from its centre (view, light, occlusion)
MERGED_SHARE = 0.5  # of the invalid boxes: merged boxes (a personal object + a neighbour)
GEN_CHUNK = 65536  # rows generated at a time (bounds the generator's scratch memory)
REPEATS = 5  # timed runs per size (the issue asks for >= 3)


class Graph(NamedTuple):
    embeddings: np.ndarray  # (N, D) float32 unit rows
    labels: np.ndarray  # (N,) the seed's labels, −1 elsewhere
    fixed: np.ndarray  # (N,) the seed
    initial: np.ndarray  # (N,) the taught image of each object
    truth: np.ndarray  # (N,) the personal object each node shows, −1 none
    is_object_box: np.ndarray  # (N,) False for background / merged boxes


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def synthetic_graph(n: int, objects: int, dim: int, seed: int) -> Graph:
    """A seeded synthetic memory graph of `n` nodes (see the module docstring)."""
    n_seed = objects * (1 + SEED_VIEWS)
    if n < n_seed + objects:
        raise ValueError(f"n must be at least {n_seed + objects} for {objects} objects")
    rng = np.random.default_rng(seed)
    mean = _unit(rng.standard_normal(dim))
    personal = _unit(MEAN_WEIGHT * mean + _unit(rng.standard_normal((objects, dim))))
    clutter = _unit(MEAN_WEIGHT * mean + _unit(rng.standard_normal((CLUTTER_CENTRES, dim))))
    n_look = int(LOOKALIKE_SHARE * CLUTTER_CENTRES)
    twin = rng.integers(0, objects, n_look)
    clutter[:n_look] = _unit(personal[twin] + 0.6 * _unit(rng.standard_normal((n_look, dim))))
    invalid = _unit(MEAN_WEIGHT * mean + _unit(rng.standard_normal((CLUTTER_CENTRES, dim))))
    n_merged = int(MERGED_SHARE * CLUTTER_CENTRES)  # box around an object and its neighbour
    pair = rng.integers(0, objects, n_merged), rng.integers(0, CLUTTER_CENTRES, n_merged)
    invalid[:n_merged] = _unit(personal[pair[0]] + clutter[pair[1]])
    centres = np.concatenate([personal, clutter, invalid]).astype(np.float32)
    # which centre each node comes from: the seed first, then a shuffled Reminiscence
    kind = rng.random(n - n_seed)
    rest = np.where(
        kind < OBJECT_SHARE,
        rng.integers(0, objects, n - n_seed),
        np.where(
            kind < 1 - INVALID_SHARE,
            objects + rng.integers(0, CLUTTER_CENTRES, n - n_seed),
            objects + CLUTTER_CENTRES + rng.integers(0, CLUTTER_CENTRES, n - n_seed),
        ),
    )
    centre_of = np.concatenate([np.repeat(np.arange(objects), 1 + SEED_VIEWS), rest])
    e = np.empty((n, dim), np.float32)
    for s in range(0, n, GEN_CHUNK):
        c = centre_of[s : s + GEN_CHUNK]
        noise = rng.standard_normal((len(c), dim), dtype=np.float32)
        size = rng.uniform(*NOISE, len(c)).astype(np.float32)
        noise *= (size / np.linalg.norm(noise, axis=1))[:, None]
        x = centres[c] + noise
        x /= np.linalg.norm(x, axis=1, keepdims=True)
        e[s : s + GEN_CHUNK] = x
    truth = np.where(centre_of < objects, centre_of, -1)
    fixed = np.zeros(n, bool)
    fixed[:n_seed] = True
    labels = np.where(fixed, truth, -1)
    initial = np.zeros(n, bool)
    initial[: n_seed : 1 + SEED_VIEWS] = True
    return Graph(e, labels, fixed, initial, truth, centre_of < objects + CLUTTER_CENTRES)


def _spread(times: Sequence[float]) -> dict[str, float]:
    return {"median": statistics.median(times), "min": min(times), "max": max(times)}


def _config(g: Graph) -> PropagationConfig:
    return PropagationConfig(
        threshold=suggest_threshold(g.embeddings, g.labels, g.fixed, g.initial)
    )


_ARRAYS = ("embeddings", "labels", "fixed", "initial")


def _rss_mb(field: str) -> float:
    """VmRSS (now) or VmHWM (peak) of this process in MB, from /proc (Linux). Not ru_maxrss:
    Linux carries that across exec from the parent, which holds the graph too."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no {field} in /proc/self/status: the memory probe needs Linux")


def _reset_peak_rss() -> None:
    """Start VmHWM afresh from the current RSS (Linux >= 4.0: `5` to clear_refs)."""
    Path("/proc/self/clear_refs").write_text("5")


def measure_saved(folder: str, threshold: float, repeats: int = REPEATS) -> dict:
    """In a fresh process: load a saved graph, run `propagate` once under tracemalloc (its
    labels are saved back), then `repeats` timed runs. Memory in MB: the process's peak RSS
    during the runs (interpreter + input + propagation), its growth over the RSS after
    loading, and tracemalloc's peak of one call."""
    path = Path(folder)
    e, labels, fixed, initial = (np.load(path / f"{name}.npy") for name in _ARRAYS)
    loaded = _rss_mb("VmRSS")
    _reset_peak_rss()
    cfg = PropagationConfig(threshold=threshold)
    tracemalloc.start()
    result = propagate(e, labels, fixed, initial, cfg)
    traced_peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    np.save(path / "result.npy", result.labels)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        propagate(e, labels, fixed, initial, cfg)
        times.append(time.perf_counter() - t0)
    peak = _rss_mb("VmHWM")
    return {
        "time_s": _spread(times),
        "peak_rss_mb": peak,
        "rss_growth_mb": peak - loaded,
        "traced_peak_mb": traced_peak,
        "iterations": result.iterations,
        "changed": list(result.changed),
    }


def measure_size(n: int, objects: int, dim: int, seed: int, repeats: int = REPEATS) -> dict:
    """`propagate` on one synthetic graph, timed and measured in a fresh subprocess (so that
    neither generating the graph nor calibrating its threshold counts), scored here."""
    g = synthetic_graph(n, objects, dim, seed)
    threshold = _config(g).threshold
    with tempfile.TemporaryDirectory(prefix="pga-propagation-") as tmp:
        for name, array in zip(_ARRAYS, g[:4], strict=True):
            np.save(Path(tmp) / f"{name}.npy", array)
        code = (
            "import json\n"
            "from benchmarks.propagation_scale import measure_saved\n"
            f"print(json.dumps(measure_saved({tmp!r}, {threshold!r}, {repeats})))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=False
        )
        if out.returncode != 0:
            raise RuntimeError(f"propagation at {n} nodes failed:\n{out.stderr[-2000:]}")
        run = json.loads(out.stdout.strip().splitlines()[-1])
        labels = np.load(Path(tmp) / "result.npy")
    propagated = ~g.fixed & (labels >= 0)
    m = propagation_metrics(labels, g.truth, g.is_object_box, propagated, g.fixed)
    return {
        "nodes": n,
        "objects": objects,
        "dim": dim,
        "input_mb": g.embeddings.nbytes / 2**20,
        "threshold": threshold,
        **run,
        **m.flat(),
    }


def _dim_for(n: int, dim: int | None, budget_gb: float) -> int:
    if dim is not None:
        return dim
    return FEATURE_DIM if n * FEATURE_DIM * 4 <= budget_gb * 2**30 / 2 else PROJECTED_DIM


def reference_comparison(n: int, objects: int, dim: int, seed: int) -> dict:
    """Reference (batch) vs vectorised on one graph, and batch vs in-place order."""
    g = synthetic_graph(n, objects, dim, seed)
    cfg = _config(g)
    args = (g.embeddings, g.labels, g.fixed, g.initial, cfg)
    t0 = time.perf_counter()
    ref = propagate_reference(*args, order="batch")
    t_ref = time.perf_counter() - t0
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        vec = propagate(*args)
        times.append(time.perf_counter() - t0)
    inplace = propagate_reference(*args, order="inplace")
    free = ~g.fixed
    out = {
        "nodes": n,
        "dim": dim,
        "threshold": cfg.threshold,
        "reference_time_s": t_ref,
        "reference_iterations": ref.iterations,
        "vectorised_time_s": _spread(times),
        "speedup": t_ref / statistics.median(times),
        "labels_agree": bool(np.array_equal(ref.labels, vec.labels)),
        "inplace_disagreement": float(np.mean(ref.labels[free] != inplace.labels[free])),
        "inplace_iterations": inplace.iterations,
    }
    for name, r in (("batch", ref), ("inplace", inplace)):
        m = propagation_metrics(r.labels, g.truth, g.is_object_box, r.propagated, g.fixed)
        for key, value in m.flat().items():
            out[f"{name}_{key}"] = value
    return out


def scale_benchmark(
    sizes: Sequence[int] = (5000, 100_000, 1_000_000),
    objects: int = 50,
    dim: int | None = None,
    seed: int = 0,
    *,
    reference_dim: int = REFERENCE_DIM,
    memory_budget_gb: float = MEMORY_BUDGET_GB,
) -> dict:
    """The reference comparison on the smallest size, `propagate` timed at the others.

    dim None: 1280-d where the float32 input fits in half of `memory_budget_gb`, else 256-d.
    Returns {"reference": {...}, "sizes": {N: {...}}} with times in seconds, memory in MB.
    """
    sizes = sorted(sizes)
    load_before = os.getloadavg()[0]
    out: dict = {"reference": reference_comparison(sizes[0], objects, reference_dim, seed)}
    out["sizes"] = {
        n: measure_size(n, objects, _dim_for(n, dim, memory_budget_gb), seed) for n in sizes[1:]
    }
    # other work on the machine slows every timing: the 1-minute load average around the run
    load = {"before": load_before, "after": os.getloadavg()[0], "cores": os.cpu_count() or 0}
    out["load_average"] = load
    return out


if __name__ == "__main__":  # a manual run: python -m benchmarks.propagation_scale
    print(json.dumps(scale_benchmark(), indent=2))
