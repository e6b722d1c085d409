"""`pga bench reliability`: crashes, robot faults, bad input and a soak (docs/reliability.md).

    pga bench reliability                      # everything: 50 kills, faults x3, 10,000+
                                               # inputs, 200 soak cycles
    pga bench reliability --parts fuzz,db      # some parts; the others' figures are kept

Parts: `crash` (benchmarks.crash), `faults` (benchmarks.faults), `fuzz` (benchmarks.fuzz),
`db` (a corrupt and a newer-version database), `soak` (benchmarks.soak). Each part's metrics
replace its own in benchmarks/results/reliability.json; the others' stay.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from benchmarks import results
from benchmarks.cli import command_line

PARTS = ("crash", "faults", "fuzz", "db", "soak")
PREFIX = {"crash": "crash_", "faults": "fault", "fuzz": "fuzz_", "db": "db_", "soak": "soak_"}


def run_faults(repeats: int) -> tuple[dict, list]:
    from benchmarks.faults import SCENARIOS, FaultRig

    rows = []
    with FaultRig() as rig:
        for k in range(repeats):
            for name, fn in SCENARIOS.items():
                r = fn(rig, k)
                rows.append(r.__dict__ | {"ok": r.ok})
                print(f"  {name:<14} noticed={r.noticed} recovered={r.recovered} "
                      f"({r.seconds:.0f} s): {r.reply[:90]!r}")  # fmt: skip
    m: dict[str, float] = {
        "faults_tried": len(rows),
        "faults_recovered": sum(r["ok"] for r in rows),
    }
    for name in SCENARIOS:
        sel = [r for r in rows if r["fault"] == name]
        m[f"fault_{name}_recovered"] = sum(r["ok"] for r in sel) / max(len(sel), 1)
    return m, rows


def run_fuzz(utterances: int, payloads: int) -> tuple[dict, dict]:
    import zenoh

    from agent.remote.server import RemoteServer, ServeConfig
    from agent.simproc import free_port, start_sim
    from benchmarks.crash import base_memory
    from benchmarks.fuzz import (
        DialogueAgent,
        agent_targets,
        fingerprint,
        fuzz_dialogue,
        fuzz_keys,
        node_targets,
        not_heard,
    )
    from memory import Memory
    from skills import protocol as P

    work = Path(tempfile.mkdtemp(prefix="pga-fuzz-"))
    details: dict = {}
    try:
        with Memory.open(base_memory(work / "memory")) as mem:
            before = fingerprint(mem)
            t0 = time.monotonic()
            d = fuzz_dialogue(mem, utterances, seed=11)
            details["dialogue"] = d.__dict__ | {"seconds": round(time.monotonic() - t0, 1)}
            print(f"  utterances: {d.inputs}, answered {d.answered}, crashed {d.crashed}, "
                  f"hung {d.hung}, slowest {d.slowest:.2f} s")  # fmt: skip
            endpoint = f"tcp/127.0.0.1:{free_port()}"
            agent = DialogueAgent(mem)
            conf = P.zenoh_config(connect=[endpoint])
            with (
                RemoteServer(agent, ServeConfig(listen=(endpoint,)), transcribe=not_heard),
                zenoh.open(zenoh.Config.from_json5(json.dumps(conf))) as session,
            ):
                a = fuzz_keys(session, agent_targets(), payloads, seed=12)
            details["agent_keys"] = a.__dict__
            print(f"  agent keys: {a.inputs}, answered {a.answered}, crashed {a.crashed}, "
                  f"hung {a.hung}")  # fmt: skip
            unchanged = fingerprint(mem) == before
        with start_sim("--fast", log_dir=work) as node:
            conf = P.zenoh_config(connect=[node.endpoint])
            with zenoh.open(zenoh.Config.from_json5(json.dumps(conf))) as session:
                n = fuzz_keys(session, node_targets(), payloads, seed=13)
                alive = bool(list(session.get("pga/sim/robot/state", timeout=5.0)))
            alive = alive and node.running
        details["node_keys"] = n.__dict__
        print(f"  node keys: {n.inputs}, answered {n.answered}, crashed {n.crashed}, "
              f"hung {n.hung}, node alive after: {alive}")  # fmt: skip
    finally:
        shutil.rmtree(work, ignore_errors=True)
    stats = (d, a, n)
    m = {
        "fuzz_utterances": d.inputs,
        "fuzz_payloads": a.inputs + n.inputs,
        "fuzz_inputs": sum(s.inputs for s in stats),
        "fuzz_unanswered": sum(s.inputs - s.answered for s in stats),
        "fuzz_crashes": sum(s.crashed for s in stats),
        "fuzz_hangs": sum(s.hung for s in stats),
        "fuzz_slowest_reply_s": round(max(s.slowest for s in stats), 2),
        "fuzz_memory_unchanged": float(unchanged),
        "fuzz_node_alive_after": float(alive),
    }
    return m, details


def run_db() -> tuple[dict, dict]:
    """A corrupt and a newer-version database: a clear error, the file byte for byte kept,
    `pga memory check` exits non-zero with the reason."""
    import numpy as np

    from memory import Memory, MemoryCorruptError, MemoryVersionError

    work = Path(tempfile.mkdtemp(prefix="pga-db-"))
    out: dict = {}
    try:
        for case in ("corrupt", "newer"):
            root = work / case
            with Memory.open(root) as mem:
                mem.ensure_user("Alex")
            db = root / "memory.sqlite3"
            if case == "corrupt":
                data = bytearray(db.read_bytes())  # garbage after the first two pages
                data[4096 * 2 :] = np.random.default_rng(0).bytes(len(data) - 4096 * 2)
                db.write_bytes(bytes(data))
            else:
                with sqlite3.connect(db) as conn:
                    conn.execute("PRAGMA user_version = 999")
                conn.close()
            digest = hashlib.sha256(db.read_bytes()).hexdigest()
            try:
                Memory.open(root).close()
                error = ""
            except (MemoryCorruptError, MemoryVersionError) as exc:
                error = f"{exc.__class__.__name__}: {exc}"
            cli = subprocess.run(
                [sys.executable, "-m", "agent.cli", "memory", "--memory", str(root), "check"],
                capture_output=True,
                text=True,
            )
            kept = hashlib.sha256(db.read_bytes()).hexdigest() == digest
            out[case] = {"error": error, "kept": kept, "check_rc": cli.returncode,
                         "check_says": (cli.stdout + cli.stderr).strip()[-300:]}  # fmt: skip
            print(f"  {case}: {error[:100]!r}, file kept: {kept}, check rc {cli.returncode}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    m = {
        "db_refused_clearly": float(all(v["error"] and v["check_rc"] != 0 for v in out.values())),
        "db_never_overwritten": float(all(v["kept"] for v in out.values())),
    }
    return m, out


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench reliability", description=__doc__)
    parser.add_argument("--parts", default=",".join(PARTS), help=f"comma list of {PARTS}")
    parser.add_argument("--kills", type=int, default=50)
    parser.add_argument("--fault-repeats", type=int, default=3)
    parser.add_argument("--utterances", type=int, default=10_000)
    parser.add_argument("--payloads", type=int, default=1_000, help="per key family")
    parser.add_argument("--cycles", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    parts = [p.strip() for p in args.parts.split(",") if p.strip()]
    unknown = set(parts) - set(PARTS)
    if unknown:
        parser.error(f"unknown parts {sorted(unknown)}; use {', '.join(PARTS)}")

    new_metrics: dict[str, float] = {}
    details: dict = {"part_seconds": {}}
    for part in parts:
        t0 = time.monotonic()
        print(f"reliability: {part}")
        if part == "crash":
            from benchmarks.crash import crash_trials

            r = crash_trials(args.kills, seed=args.seed)
            m, details["crash"] = r["metrics"], r["trials"]
        elif part == "faults":
            m, details["faults"] = run_faults(args.fault_repeats)
        elif part == "fuzz":
            m, details["fuzz"] = run_fuzz(args.utterances, args.payloads)
        elif part == "db":
            m, details["db"] = run_db()
        else:
            from benchmarks.soak import soak

            r = soak(args.cycles)
            m, details["soak"] = r["metrics"], r["cycles"]
        new_metrics |= m
        details["part_seconds"][part] = round(time.monotonic() - t0, 1)
    metrics, details = _merge(results.RESULTS_DIR / "reliability.json", parts, new_metrics, details)
    res = results.BenchResult("reliability", args.seed, metrics, _targets(metrics), NOTES,
                              details=details)  # fmt: skip
    out = results.write(res, command_line("reliability", argv))
    for k, v in metrics.items():
        print(f"{k:>34}: {v}")
    print(f"wrote {out}")
    return 0 if all(res.met().values()) else 1


def _merge(
    path: Path, parts: list[str], metrics: dict[str, float], details: dict
) -> tuple[dict[str, float], dict]:
    """This run's parts over the other parts' figures in `path`, read now, at the end: another
    `pga bench reliability --parts …` may have written it while this one ran."""
    old = json.loads(path.read_text()) if path.exists() else {}
    merged = {k: v for k, v in old.get("metrics", {}).items()
              if not any(k.startswith(PREFIX[p]) for p in parts)}  # fmt: skip
    kept = dict(old.get("details", {}))
    seconds = dict(kept.get("part_seconds", {})) | details.pop("part_seconds", {})
    return merged | metrics, kept | details | {"part_seconds": seconds}


def _targets(metrics: dict) -> dict[str, results.Target]:
    T = results.Target
    want = {
        "crash_kills": T(">=", 50),
        "crash_kills_survived": T(">=", metrics.get("crash_kills", 0)),
        "faults_recovered": T(">=", metrics.get("faults_tried", 0)),
        "fuzz_inputs": T(">=", 10_000),
        "fuzz_crashes": T("<=", 0),
        "fuzz_hangs": T("<=", 0),
        "fuzz_unanswered": T("<=", 0),
        "fuzz_memory_unchanged": T(">=", 1),
        "db_never_overwritten": T(">=", 1),
        "db_refused_clearly": T(">=", 1),
        "soak_cycles": T(">=", 200),
        "soak_rss_growth": T("<=", 0.10),
        "soak_fd_growth": T("<=", 0),
        "soak_thread_growth": T("<=", 0),
        "soak_fetch_slowdown": T("<=", 0.10),
    }
    return {k: t for k, t in want.items() if k in metrics}


NOTES = """\
What each part does (docs/reliability.md has every fault and what happens):
**crash** — the agent (its own process, on its own robot node) is SIGKILLed at a random
moment of a teach's capture, propagation or fine-tuning, or of a fetch, in turn; each restart
must open the memory (`check()` clean), keep every object taught before the kill (ids, names,
owners, person-labelled nodes), roll back the cut-off teach and say "I was interrupted while
learning your …" first, and bring the arm home holding nothing.
**faults** — during a fetch: the robot node killed and restarted, SIGSTOPped and continued,
the object pulled from the gripper on the way to the tray, the object moved between
grounding and grasp; "recovered" = the agent said what happened and its next robot turn
worked with the arm at home (or, when moved, it found the object again and fetched it).
**fuzz** — random/malformed utterances (empty, control characters, NUL, lone surrogates,
random code points, 1 MB) through the dialogue with a switched-off robot, and malformed
payloads (bytes, bad/deep JSON, wrong types, unknown fields, NaN, 1.5–5 MB blobs) to the
agent's `agent/say`, `agent/memory` keys and the sim node's keys: every one answered within
5 s, no crash, memory fingerprint unchanged.
**db** — a corrupt and a newer-version database are refused with a clear error, byte for byte
untouched, and `pga memory check` exits non-zero.
**soak** — teach (1 view, 1 fine-tuning epoch of at most 1 s) / fetch / forget cycles on the
40-table base memory with `--fast`; growth is the last cycle against the first (after one
warm-up cycle); fetch latency = utterance to the arm moving (as in `pga bench agent`), slowdown
= median of the last 20 fetches that moved the arm against the first 20; the fetch turn's
duration (`soak_fetch_turn_*`) only over fetches that ended on the tray.
"""
