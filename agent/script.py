"""Dialogue scripts: YAML conversations run against an embedded agent in the sim.

    household: demo
    seed: 0
    speaker: Alex
    reminiscence: 40            # tables in the memory the script starts from (cached)
    taught:                     # objects already learned before the first turn (cached)
      - {owner: Sam, name: vitamins, instance: pill_bottle_02}
    config: {views: 4, finetune_epochs: 4}
    turns:
      - arrange: heterogeneous  # or {kind: homogeneous, seed: 3, include: [pill_bottle_03]}
      - show: pill_bottle_03    # put an object on the show spot
      - say: this is my sleeping pills
        expect: {reply: "Got it", intent: teach}
      - say: bring me the pills I take at night
        expect: {intent: fetch, grounded: sleeping pills, held: pill_bottle_03}
      - say: bring me my vitamins
        speaker: Sam            # who says it (default: the script's speaker)
        stop_after: 0.3         # say "stop" 0.3 s after the arm starts moving
      - say: get my vitamins
        unsure: true            # heard by voice, only just clearly ("Did you say …?")
      - restart: true           # restart the agent and the sim node; the memory stays

`expect` keys: `reply` (regex searched in the joined replies, case-insensitive), `no_reply`
(regex that must NOT match), `intent` (kind), `grounded` (name of the object the answer was
about), `held` (instance on the handover tray or in the gripper; `none` for nothing),
`speaker`. `pga script` prints each turn and exits non-zero at the first unmet expectation.

A script may carry `known_limit: "why"` at the top: a behaviour the agent is expected to get
wrong for now (the reason is printed); the test suite reports it as an expected failure, and
as a failure once it starts to pass, so the note is removed when the limit is fixed.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from agent.script_file import ScriptError, load_script

__all__ = ["ScriptError", "TurnResult", "cached_memory", "load_script", "run_script"]

CACHE = Path(tempfile.gettempdir()) / "pga-script-memories"
TRAY_RADIUS = 0.09  # [m] an object this close to the handover tray was handed over


@dataclass
class TurnResult:
    index: int
    action: str
    text: str = ""
    replies: list[str] = field(default_factory=list)
    intent: str = ""
    grounded: str = ""
    held: str = ""
    seconds: float = 0.0
    failures: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return self.__dict__.copy()


def cached_memory(
    household: str, n: int, seed: int, dest: Path, taught: list | None = None, config=None
) -> Path:
    """A memory with the Reminiscence of `n` tables and the `taught` objects already learned
    (each shown once on a sparse table, then propagation and fine-tuning), copied from a
    cache so scripts do not redo the robot's work. The Reminiscence alone is cached too, so
    scripts with different taught objects share it."""
    from agent.core import Agent, AgentConfig
    from agent.head import head_fingerprint
    from agent.learning import remember, teach
    from agent.simproc import start_sim
    from memory import Memory
    from skills.encoder import load_encoder
    from skills.encoders.instance import WEIGHTS_PATH
    from skills.robot import RobotClient

    encoder = load_encoder()
    config = config or AgentConfig()
    taught = taught or []
    base_key = [household, n, seed, encoder.encoder_id, 4]
    # the instance vectors are part of every node: a new instance encoder means a new cache
    base_key.append(head_fingerprint(WEIGHTS_PATH))
    key = base_key + [taught, config.views, config.finetune_epochs, head_fingerprint()]
    src = _cache_dir(household, n, key if taught else base_key)
    if not (src / ".complete").exists():
        shutil.rmtree(src, ignore_errors=True)
        src.mkdir(parents=True)
        if taught:  # start from the cached Reminiscence
            cached_memory(household, n, seed, src / "memory", None, config)
        with (
            start_sim("--fast", "--household", household, robot="script") as node,
            RobotClient("script", [node.endpoint]) as robot,
            Memory.open(src / "memory") as mem,
        ):
            robot.wait_until_ready()
            if n > 0 and not taught:
                remember(robot, mem, encoder, household, n=n, seed=seed)
            for k, t in enumerate(taught):
                robot.sim_reset("sparse", 80_000 + k, household=household)
                robot.sim_place(t["instance"], spot="show")
                res = teach(
                    robot,
                    mem,
                    encoder,
                    t["owner"],
                    t["name"],
                    t.get("paraphrases", []),
                    n_views=config.views,
                )
                mem.advance_teach(res.teach_id, "done")
            if taught:
                agent = Agent(robot, mem, config)
                agent._encoder = encoder
                agent.relearn()
        (src / ".complete").write_text("ok\n")
    if dest.exists():
        shutil.rmtree(dest)
    shutil.copytree(src / "memory", dest)
    return dest


def _cache_dir(household: str, n: int, key: list) -> Path:
    return CACHE / f"{household}-{n}-{hashlib.sha1(json.dumps(key).encode()).hexdigest()[:10]}"


def run_script(path: str | Path, echo=print, as_json: bool = False) -> list[TurnResult]:
    """Run every turn; stops at the first unmet expectation (its TurnResult has failures)."""
    from agent.core import AgentConfig
    from agent.service import AgentService, ServiceConfig

    script = load_script(path)
    if script.get("known_limit") and not as_json:
        echo(f"(known limit: {script['known_limit']})")
    household = str(script.get("household", "demo"))
    n = int(script.get("reminiscence", 40))
    config = AgentConfig(**{k: v for k, v in (script.get("config") or {}).items()})
    work = Path(tempfile.mkdtemp(prefix="pga-script-"))
    memory_dir = cached_memory(
        household, n, int(script.get("seed", 0)), work / "memory", script.get("taught"), config
    )
    cfg = ServiceConfig(
        household=household,
        memory=memory_dir,
        fast=True,
        speaker=script.get("speaker"),
        reminiscence=0,
        agent=config,
    )
    out: list[TurnResult] = []
    try:
        with AgentService(cfg) as svc:
            for i, turn in enumerate(script["turns"], start=1):
                result = _turn(svc, i, turn, int(script.get("seed", 0)))
                out.append(result)
                _echo(echo, result, as_json)
                if result.failures:
                    break
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


def _turn(svc, i: int, turn: dict, seed: int) -> TurnResult:
    t0 = time.monotonic()
    robot = svc.robot
    if "speaker" in turn and "say" not in turn:
        svc.dialogue.speaker = str(turn["speaker"])
    if turn.get("restart"):
        svc.restart()
        res = TurnResult(i, "restart")
    elif "arrange" in turn:
        spec = turn["arrange"]
        spec = {"kind": spec} if isinstance(spec, str) else dict(spec)
        robot = svc.robot
        robot.sim_reset(
            spec.get("kind", "heterogeneous"),
            int(spec.get("seed", seed)),
            include=spec.get("include", []),
        )
        res = TurnResult(i, "arrange", text=json.dumps(spec))
    elif "show" in turn:
        robot.sim_place(str(turn["show"]), spot="show")
        res = TurnResult(i, "show", text=str(turn["show"]))
    elif "remove" in turn:
        robot.sim_place(str(turn["remove"]), remove=True)
        res = TurnResult(i, "remove", text=str(turn["remove"]))
    else:
        before = {o["name"]: o["pos"] for o in robot.sim_objects()}
        text = turn.get("say", "")
        svc.dialogue.last_grounded = None
        stopper = _Stopper(svc, float(turn["stop_after"])) if "stop_after" in turn else None
        try:
            replies = svc.say(text, turn.get("speaker"), unsure=bool(turn.get("unsure")))
        finally:
            if stopper is not None:
                stopper.close()
        intent = svc.dialogue.last_intent
        res = TurnResult(
            i,
            "say",
            text=text,
            replies=[r.text for r in replies],
            intent=str(intent.kind) if intent is not None else "",
            grounded=svc.dialogue.last_grounded or "",
        )
        res.held = _held(svc, before)
    res.seconds = round(time.monotonic() - t0, 2)
    res.failures = _check(turn.get("expect") or {}, res, svc)
    return res


class _Stopper:
    """Says "stop" `delay` seconds after the arm starts moving in this turn.

    Counted from the motion, not from the utterance: how long grounding takes before the arm
    moves depends on the machine, and a stop meant for mid-reach must not land after the grasp.
    """

    def __init__(self, svc, delay: float) -> None:
        import threading

        from agent.events import Motion

        self._svc, self._delay = svc, delay
        self._timer: threading.Timer | None = None
        self._lock = threading.Lock()

        def on_event(event) -> None:
            if isinstance(event, Motion) and event.state == "moving":
                with self._lock:
                    if self._timer is None:
                        self._timer = threading.Timer(self._delay, self._stop)
                        self._timer.start()

        self._unsubscribe = svc.bus.subscribe(on_event)

    def _stop(self) -> None:
        self._svc.say("stop")

    def close(self) -> None:
        self._unsubscribe()
        with self._lock:
            timer = self._timer
        if timer is not None:
            timer.join()


def _held(svc, before: dict) -> str:
    """The object the turn put on the handover tray (or left in the gripper), if any."""
    tray = svc.robot.description()["handover_spot"]
    for o in svc.robot.sim_objects():
        moved = math.dist(o["pos"][:2], before.get(o["name"], o["pos"])[:2]) > 0.05
        near_tray = math.dist(o["pos"][:2], tray[:2]) < TRAY_RADIUS
        if o.get("held") or (o["on_table"] and moved and near_tray):
            return str(o["name"])
    return ""


def _check(expect: dict, res: TurnResult, svc) -> list[str]:
    fails = []
    joined = "\n".join(res.replies)
    if "reply" in expect and not re.search(str(expect["reply"]), joined, re.I | re.S):
        fails.append(f"reply {joined!r} does not match /{expect['reply']}/")
    if "no_reply" in expect and re.search(str(expect["no_reply"]), joined, re.I | re.S):
        fails.append(f"reply {joined!r} matches /{expect['no_reply']}/ but should not")
    if "intent" in expect and res.intent != str(expect["intent"]):
        fails.append(f"intent {res.intent!r}, expected {expect['intent']!r}")
    if "grounded" in expect and res.grounded.lower() != str(expect["grounded"]).lower():
        fails.append(f"grounded {res.grounded!r}, expected {expect['grounded']!r}")
    if "held" in expect:
        want = "" if str(expect["held"]).lower() == "none" else str(expect["held"])
        if res.held != want:
            fails.append(f"held {res.held or 'nothing'!r}, expected {want or 'nothing'!r}")
    if "speaker" in expect and svc.dialogue.speaker != str(expect["speaker"]):
        fails.append(f"speaker {svc.dialogue.speaker!r}, expected {expect['speaker']!r}")
    return fails


def printable(text: str) -> str:
    """`text` with control characters shown as escapes: a script's junk input (escape
    sequences, NULs) must not drive the terminal it is printed on."""
    return "".join(
        c if c.isprintable() or c == " " else c.encode("unicode_escape").decode() for c in text
    )


def _echo(echo, res: TurnResult, as_json: bool) -> None:
    if as_json:
        echo(json.dumps(res.to_dict()))
        return
    if res.action == "say":
        echo(f"[{res.index}] you: {printable(res.text[:120])}")
        for r in res.replies:
            echo(f"    pga: {printable(r)}")
    else:
        echo(f"[{res.index}] ({res.action} {res.text})")
    for f in res.failures:
        echo(f"    FAILED: {f}")
