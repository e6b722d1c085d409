"""Dispatch `pga bench NAME [options]` to the benchmark modules (imported only when run)."""

from __future__ import annotations

import importlib
import shlex
from collections.abc import Sequence

# name -> module with `main(argv) -> int`
BENCHMARKS = {
    "render": "benchmarks.render",
    "proposals": "benchmarks.proposals",
    "grasp": "benchmarks.grasp",
    "capture": "benchmarks.capture",
    "propagation": "benchmarks.propagation",
    "graspmine": "benchmarks.graspmine",
    "agent": "benchmarks.agent",
    "remote": "benchmarks.remote",
    "reliability": "benchmarks.reliability",
    "voice": "benchmarks.voice",
}


def run(name: str, argv: Sequence[str]) -> int:
    if name not in BENCHMARKS:
        print(f"unknown benchmark {name!r}; available: {', '.join(sorted(BENCHMARKS))}")
        return 2
    module = importlib.import_module(BENCHMARKS[name])
    return int(module.main(list(argv)))


def command_line(name: str, argv: Sequence[str]) -> str:
    """The exact, re-runnable command recorded in the result file."""
    return shlex.join(["pga", "bench", name, *argv])
