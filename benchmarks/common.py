"""Helpers shared by the benchmarks: box IoU, medians with spread, progress counters.

The sim node subprocess comes from `agent.simproc.start_sim`, as the agent starts it.
"""

from __future__ import annotations

import statistics
import sys
from collections.abc import Sequence

Box = tuple[int, int, int, int]


def iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two (x1, y1, x2, y2) boxes."""
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def spread(values: Sequence[float]) -> dict[str, float]:
    """Median with the 10th and 90th percentiles beside it."""
    if not values:
        return {"median": float("nan"), "p10": float("nan"), "p90": float("nan")}
    vs = sorted(values)
    q = statistics.quantiles(vs, n=10) if len(vs) > 1 else [vs[0]] * 9
    return {"median": statistics.median(vs), "p10": q[0], "p90": q[-1]}


def progress(done: int, total: int, label: str = "") -> None:
    """A one-line progress counter on stderr."""
    end = "\n" if done >= total else ""
    print(f"\r  {label} {done}/{total}", end=end, file=sys.stderr, flush=True)
