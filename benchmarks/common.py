"""Helpers shared by the benchmarks: box IoU, medians with spread, progress counters.

The sim node subprocess comes from `agent.simproc.start_sim`, as the agent starts it.
"""

from __future__ import annotations

import statistics
import sys
from collections.abc import Sequence

from skills.boxes import iou

__all__ = ["Box", "iou", "progress", "spread"]

Box = tuple[int, int, int, int]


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
