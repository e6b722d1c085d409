"""Benchmark result files: `benchmarks/results/NAME.json` and its table in docs/benchmarks.md.

Format (shared/DESIGN.md, "Benchmark results"): name, command, git_commit, date, machine,
seed, metrics (flat name -> number), targets (name -> {op, value}), met (name -> bool).
"""

from __future__ import annotations

import datetime as dt
import json
import operator
import os
import platform
import re
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS_DIR = ROOT / "benchmarks" / "results"
DOCS = ROOT / "docs" / "benchmarks.md"

_OPS = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt}


@dataclass(frozen=True)
class Target:
    op: str
    value: float

    def __post_init__(self) -> None:
        if self.op not in _OPS:
            raise ValueError(f"unknown target operator {self.op!r}; use one of {sorted(_OPS)}")

    def met(self, x: float) -> bool:
        return bool(_OPS[self.op](x, self.value))


@dataclass
class BenchResult:
    name: str
    seed: int | None
    metrics: dict[str, float]
    targets: dict[str, Target] = field(default_factory=dict)
    notes: str = ""  # Markdown shown under the table in docs/benchmarks.md
    details: dict = field(default_factory=dict)  # extra structured data (per-category tables, ...)

    def met(self) -> dict[str, bool]:
        missing = set(self.targets) - set(self.metrics)
        if missing:
            raise ValueError(f"targets without a metric: {sorted(missing)}")
        return {k: t.met(self.metrics[k]) for k, t in self.targets.items()}


def machine() -> dict[str, object]:
    info: dict[str, object] = {
        "cores": os.cpu_count(),
        "cpu": _cpu_model(),
        "python": platform.python_version(),
        "platform": platform.platform(),
    }
    from importlib import metadata

    dists = {"torch": "torch", "mujoco": "mujoco", "open3d": "open3d-cpu", "zenoh": "eclipse-zenoh"}
    for mod, dist in dists.items():
        if mod in sys.modules:
            try:
                info[mod] = metadata.version(dist)
            except metadata.PackageNotFoundError:
                info[mod] = getattr(sys.modules[mod], "__version__", "?")
    return info


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return out + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def write(
    result: BenchResult, command: str, out_dir: Path = RESULTS_DIR, docs: Path | None = DOCS
) -> Path:
    """Write the JSON record and refresh this benchmark's section of docs/benchmarks.md."""
    met = result.met()
    record = {
        "name": result.name,
        "command": command,
        "git_commit": git_commit(),
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "machine": machine(),
        "seed": result.seed,
        "metrics": result.metrics,
        "targets": {k: {"op": t.op, "value": t.value} for k, t in result.targets.items()},
        "met": met,
    }
    if result.details:
        record["details"] = result.details
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{result.name}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n")
    tmp.replace(path)
    if docs is not None:
        update_docs(docs, result.name, markdown_section(record, result.notes))
    return path


def _fmt(x: float) -> str:
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int) or (float(x).is_integer() and abs(x) >= 1):
        return f"{int(x)}" if float(x).is_integer() else f"{x}"
    return f"{x:.4g}"


def markdown_section(record: Mapping, notes: str = "") -> str:
    lines = [
        f"## {record['name']}",
        "",
        f"`{record['command']}` — {record['date']}, commit `{str(record['git_commit'])[:12]}`, "
        f"{record['machine']['cores']} cores ({record['machine']['cpu']}).",
        "",
        "| metric | value | target | met |",
        "|---|---|---|---|",
    ]
    for k, v in record["metrics"].items():
        t = record["targets"].get(k)
        target = f"{t['op']} {_fmt(t['value'])}" if t else ""
        met = ("yes" if record["met"][k] else "**MISSED**") if t else ""
        lines.append(f"| {k} | {_fmt(v)} | {target} | {met} |")
    if notes:
        lines += ["", notes.strip()]
    return "\n".join(lines) + "\n"


def update_docs(docs: Path, name: str, section: str) -> None:
    """Replace (or append) the block between this benchmark's markers."""
    begin, end = f"<!-- bench:{name} -->", f"<!-- /bench:{name} -->"
    text = docs.read_text() if docs.exists() else "# Benchmarks\n\n"
    block = f"{begin}\n{section}{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    text = (
        pattern.sub(lambda _: block, text)
        if pattern.search(text)
        else text.rstrip() + "\n\n" + block + "\n"
    )
    docs.write_text(text)
