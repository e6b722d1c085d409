"""Crash safety: SIGKILL the agent during teach (capture, propagation, fine-tuning) and fetch.

The robot node runs on its own (as a real robot outlives its agent) and keeps doing whatever
it was told; the agent runs in a child process (`benchmarks.crash_child`) on a copy of a taught
memory. Each trial starts the agent, which reports what its start found, makes it teach or
fetch, and kills it at a random moment of the chosen phase. The next start is checked:

* the memory opens and `check()` finds nothing wrong; no teach is left unfinished;
* every object taught before the kill is there with the same id, name, owner and
  person-labelled nodes;
* the teach the kill cut off is either complete (the object is there) or rolled back (it is
  gone) and then the first thing the person hears is "I was interrupted while learning your …";
* the arm is at home, not moving, and holds nothing (what it held went onto the tray).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from benchmarks.crash_child import TEACH

# The memory the dialogue scripts start from (tests/dialogues/stop_during_motion.yaml): the
# same cache key, so it is built once for both.
BASE_TAUGHT = [
    {"owner": "Alex", "name": "sleeping pills", "instance": "pill_bottle_03",
     "paraphrases": ["pills I take at night", "sleep medication"]},
    {"owner": "Alex", "name": "coffee mug", "instance": "mug_03", "paraphrases": ["morning mug"]},
    {"owner": "Sam", "name": "vitamins", "instance": "pill_bottle_02",
     "paraphrases": ["daily vitamins"]},
    {"owner": "Sam", "name": "phone", "instance": "phone_02", "paraphrases": ["mobile"]},
]  # fmt: skip
BASE_TABLES, BASE_SEED = 40, 1
PHASES = ("capture", "propagation", "finetune", "fetch")
# [s] the kill comes this long (uniformly drawn) after the phase began; propagation over a
# small memory lasts milliseconds, so its window is short. Fine-tuning begins when
# propagation reports what it found: gathering the examples takes most of it (15-25 s on 2
# busy cores) and its first "learning: epoch …" comes only milliseconds before the end.
KILL_WINDOW = {"capture": 6.0, "propagation": 0.05, "finetune": 8.0, "fetch": 6.0}
READY_TIMEOUT = 180.0  # [s] a start on a busy 2-core machine
PHASE_TIMEOUT = 120.0  # [s]
HOME_TOLERANCE = 0.05  # [rad] the arm counts as home within this of the home pose


def base_memory(dest: Path) -> Path:
    """A copy of the taught demo memory (40 tables, 4 objects) at `dest` (cached)."""
    from agent.core import AgentConfig
    from agent.script import cached_memory

    return cached_memory(
        "demo", BASE_TABLES, BASE_SEED, dest, BASE_TAUGHT, AgentConfig(views=4, finetune_epochs=4)
    )


@dataclass
class Trial:
    index: int
    phase: str  # the phase the kill was aimed at
    killed_in: str = ""  # the last phase the agent reported before the kill
    completed_before_kill: bool = False  # the turn ended before the kill (see `reply`)
    taught_before_kill: bool = False  # a teach ended with the object in memory ("Got it")
    reply: str = ""  # what the person was told, when the turn ended before the kill
    # for a teach: "rolled back" / "completed" (cut off by the kill), "failed before the kill"
    outcome: str = ""
    failures: list[str] = field(default_factory=list)


def _phase_of(ev: dict) -> str | None:
    if ev.get("ev") != "progress":
        return None
    task, msg = ev.get("task", ""), str(ev.get("message", ""))
    if task == "capture":
        return "capture"
    if task == "finetune":  # relearn: "finding it in my pictures", then "learning: …"
        return "finetune" if msg.startswith("learning") else "propagation"
    if task == "propagation":  # "… found": propagation is over, fine-tuning begins
        return "finetune"
    if task == "fetch":
        return "fetch"
    return None


class _Child:
    """One agent process and the JSON lines it writes."""

    def __init__(self, memory: Path, endpoint: str, action: str, seed: int, work: Path) -> None:
        self.events = work / f"events-{seed}.jsonl"
        self.log = work / f"child-{seed}.log"
        env = dict(os.environ)
        env.setdefault("MUJOCO_GL", "egl")
        cmd = [sys.executable, "-m", "benchmarks.crash_child", "--memory", str(memory),
               "--connect", endpoint, "--events", str(self.events), "--action", action,
               "--seed", str(seed)]  # fmt: skip
        with self.log.open("w") as out:
            self.proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env)
        self._seen = 0
        self.lines: list[dict] = []

    def poll(self) -> list[dict]:
        if not self.events.exists():
            return []
        text = self.events.read_text()
        rows = [json.loads(line) for line in text.splitlines()[self._seen :] if line.endswith("}")]
        self._seen += len(rows)
        self.lines += rows
        return rows

    def wait_for(self, pred: Callable[[dict], bool], timeout: float) -> dict | None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for ev in self.poll():
                if pred(ev):
                    return ev
            if self.proc.poll() is not None:
                for ev in self.poll():
                    if pred(ev):
                        return ev
                return None
            time.sleep(0.01)
        return None

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGKILL)
        self.proc.wait(timeout=30)

    def tail(self) -> str:
        return self.log.read_text()[-3000:] if self.log.exists() else ""


def check_ready(
    ready: dict, expected: list[dict], pending: str | None, taught: bool | None
) -> tuple[list[str], str]:
    """Failures of a restart report against the objects expected; and the outcome of the
    teach `pending` (the name being taught when killed, None if no teach was cut off).
    `taught` (when no teach was cut off): True, the taught object must be there (a teach
    ended with it in memory); False, it must not (never taught, rolled back, forgotten, or
    the teach failed); None, either (the kill came during the forget before a teach)."""
    fails: list[str] = []
    if ready.get("problems"):
        fails.append(f"memory check: {ready['problems']}")
    if ready.get("unfinished"):
        fails.append(f"{ready['unfinished']} teach(es) still unfinished after the start")
    got = {o["name"]: o for o in ready["objects"]}
    for o in expected:
        g = got.get(o["name"])
        if g is None:
            fails.append(f"object {o['name']!r} (taught before the kill) is missing")
        elif g != o:
            fails.append(f"object {o['name']!r} changed: {o} -> {g}")
    extra = set(got) - {o["name"] for o in expected} - {TEACH[1]}
    if extra:
        fails.append(f"unexpected objects {sorted(extra)}")
    outcome = ""
    if pending is not None:
        if TEACH[1] in got:
            outcome = "completed"
        else:
            outcome = "rolled back"
            said = " ".join(ready.get("first_replies", []))
            if f"interrupted while learning your {TEACH[1]}" not in said:
                fails.append(f"the rolled-back teach was not reported (said: {said[:200]!r})")
    elif taught is True and TEACH[1] not in got:
        fails.append(f"{TEACH[1]!r}, taught before the kill, is missing")
    elif taught is False and TEACH[1] in got:
        fails.append(f"{TEACH[1]!r} is there, but was never learned or was forgotten")
    if not ready.get("home_error", 1e9) <= HOME_TOLERANCE:
        fails.append(f"arm not home after the start ({ready.get('home_error'):.3f} rad off)")
    if ready.get("moving"):
        fails.append("the arm is still moving after the start")
    if ready.get("holding"):
        fails.append("the gripper still holds something after the start")
    return fails, outcome


def after_kill(
    trial: Trial, action: str, lines: list[dict], taught: bool | None
) -> tuple[str | None, bool | None]:
    """Fill in `trial` from the lines the killed agent wrote. Returns the teach the kill cut
    off (None if none) and whether the taught object is there now (see `check_ready`)."""
    evs = [e["ev"] for e in lines]
    after = lines[evs.index("action") + 1 :] if "action" in evs else []
    seen = [p for p in map(_phase_of, after) if p]
    trial.killed_in = seen[-1] if seen else ""
    done = next((e for e in after if e["ev"] == "done"), None)
    trial.completed_before_kill = done is not None
    if done is not None:
        trial.reply = " ".join(done.get("replies", []))[:300]
        names = {o["name"] for o in done.get("objects", [])}
        trial.taught_before_kill = action == "teach" and TEACH[1] in names
    if action != "teach":
        return None, taught
    if "action" not in evs:
        # Killed before the teach began: the forget of the object taught before may have
        # reached the memory before its "forgot" line was written.
        return None, (False if "forgot" in evs else None) if taught else taught
    if done is None:
        return TEACH[1], taught
    # "done" only says the turn ended: a teach can end in "I couldn't look at it closely …",
    # and then nothing was learned and nothing is owed.
    if not trial.taught_before_kill:
        trial.outcome = "failed before the kill"
    return None, trial.taught_before_kill


def crash_trials(
    kills: int,
    seed: int = 0,
    echo: Callable[[str], None] = print,
    phases: tuple[str, ...] = PHASES,
) -> dict:
    """`kills` SIGKILLs of the agent, cycling through `phases`. Returns metrics and trials."""
    from agent.simproc import start_sim

    rng = np.random.default_rng(seed)
    work = Path(tempfile.mkdtemp(prefix="pga-crash-"))
    memory = base_memory(work / "memory")
    trials: list[Trial] = []
    starts: list[float] = []
    with start_sim("--fast", "--household", "demo", robot="sim", log_dir=work) as node:
        expected: list[dict] | None = None
        pending: str | None = None  # a teach cut off by the last kill
        taught: bool | None = False  # the taught object is there (None: not known)
        for i in range(kills + 1):  # the last start only checks the last kill
            phase = phases[i % len(phases)] if i < kills else "none"  # aimed at, in turn
            action = {"none": "none", "fetch": "fetch"}.get(phase, "teach")
            child = _Child(memory, node.endpoint, action, seed * 1000 + i, work)
            try:
                ready = child.wait_for(lambda e: e["ev"] == "ready", READY_TIMEOUT)
                if ready is None:
                    raise RuntimeError(f"agent did not start:\n{child.tail()}")
                starts.append(float(ready["seconds"]))
                if expected is None:
                    expected = [o for o in ready["objects"] if o["name"] != TEACH[1]]
                elif trials:
                    fails, outcome = check_ready(ready, expected, pending, taught)
                    trials[-1].failures += fails
                    trials[-1].outcome = outcome or trials[-1].outcome
                    if pending is not None or taught is None:
                        taught = any(o["name"] == TEACH[1] for o in ready["objects"])
                    t = trials[-1]
                    echo(f"  kill {t.index + 1:>2} in {t.killed_in or '-':<11} "
                         f"{t.outcome or ('after done' if t.completed_before_kill else 'ok'):<12}"
                         f" {'; '.join(t.failures) or 'intact'}")  # fmt: skip
                if action == "none":
                    break
                trial = Trial(i, phase)
                trials.append(trial)
                # Only what follows the action counts (a forget before it also re-learns).
                started = child.wait_for(lambda e: e["ev"] == "action", READY_TIMEOUT)
                if started is not None:
                    started = child.wait_for(
                        lambda e, p=phase: _phase_of(e) == p or e["ev"] == "done", PHASE_TIMEOUT
                    )
                if started is None:
                    trial.failures.append(f"phase {phase} never began:\n{child.tail()}")
                elif started["ev"] != "done":
                    time.sleep(float(rng.uniform(0.0, KILL_WINDOW[phase])))
                child.kill()
                child.poll()
                pending, taught = after_kill(trial, action, child.lines, taught)
            finally:
                child.kill()
    failed = [t for t in trials if t.failures]
    # A kill that came after the turn had ended cut nothing off: counted apart.
    per_phase = {
        p: sum(1 for t in trials if t.killed_in == p and not t.completed_before_kill)
        for p in PHASES
    }
    metrics = {
        "crash_kills": len(trials),
        "crash_kills_survived": len(trials) - len(failed),
        "crash_teaches_rolled_back": sum(1 for t in trials if t.outcome == "rolled back"),
        "crash_teaches_completed": sum(1 for t in trials if t.outcome == "completed"),
        "crash_teaches_failed_before_kill": sum(
            1 for t in trials if t.outcome == "failed before the kill"
        ),
        "crash_kills_after_done": sum(1 for t in trials if t.completed_before_kill),
        "crash_restart_seconds_median": round(float(np.median(starts)), 1) if starts else 0.0,
        **{f"crash_kills_in_{p}": n for p, n in per_phase.items()},
    }
    return {"metrics": metrics, "trials": [t.__dict__ for t in trials], "work": str(work)}
