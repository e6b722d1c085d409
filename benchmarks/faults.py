"""Robot faults during a fetch: the robot node dies, hangs (SIGSTOP), the gripper drops the
object, the object is moved between grounding and grasp.

`FaultRig` runs a sim node of its own on a fixed loopback endpoint (so it can be killed,
stopped and started again there) and an `AgentService` connected to it. Each scenario returns
a `FaultResult`: whether the agent noticed (its reply says what happened), and whether it
recovered (a next turn that needs the robot works and the arm is at home, still).
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from benchmarks.crash import HOME_TOLERANCE, base_memory

log = logging.getLogger(__name__)

TARGET = ("mug_03", "coffee mug")  # Alex's, in the base memory
TABLE_SEED = 60_000  # first table seed tried
SURE = 0.6  # grounding confidence the scenarios' tables need (camera noise moves it a little)
PLACES = ((0.42, -0.2), (0.42, 0.2), (0.3, -0.22), (0.3, 0.22), (0.5, 0.0), (0.25, 0.1))
REPLY_TIMEOUT = 60.0  # [s]
MOVING_TIMEOUT = 60.0  # [s]
ALIVE_TIMEOUT = 60.0  # [s]


@dataclass
class FaultResult:
    fault: str
    noticed: bool
    recovered: bool
    reply: str
    recovery_reply: str = ""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.noticed and self.recovered


class FaultRig:
    """A sim node on a fixed endpoint and an agent service connected to it."""

    def __init__(self, work: Path | None = None) -> None:
        from agent.simproc import free_port

        self.work = Path(work or tempfile.mkdtemp(prefix="pga-faults-"))
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.node = None
        self.svc = None
        self._table_seed: int | None = None

    def __enter__(self) -> FaultRig:
        from agent.core import AgentConfig
        from agent.service import AgentService, ServiceConfig

        memory = base_memory(self.work / "memory")
        self.start_node()
        cfg = ServiceConfig(
            household="demo",
            memory=memory,
            connect=self.endpoint,
            speaker="Alex",
            reminiscence=0,
            agent=AgentConfig(views=2, finetune_epochs=2, finetune_seconds=3.0),
        )
        self.svc = AgentService(cfg)
        self.svc.start()
        self.svc.agent.warm_up()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.svc is not None:
            self.svc.close()
        if self.node is not None:
            self.node.stop()
        shutil.rmtree(self.work, ignore_errors=True)

    # -- the node --------------------------------------------------------------------------
    def start_node(self) -> None:
        from agent.simproc import start_sim

        self.node = start_sim("--fast", "--household", "demo", endpoint=self.endpoint,
                              log_dir=self.work)  # fmt: skip

    def wait_alive(self, alive: bool = True, timeout: float = ALIVE_TIMEOUT) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.svc.robot.alive == alive:
                return True
            time.sleep(0.05)
        return False

    # -- turns -----------------------------------------------------------------------------
    def lay_table(self, seed: int = 0) -> None:
        """A table with the mug on it where the agent finds the mug unambiguously (the first
        such seed; the same table for every scenario)."""
        del seed
        robot, agent = self.svc.robot, self.svc.agent
        if self._table_seed is None:
            cfg = agent.config
            for s in range(TABLE_SEED, TABLE_SEED + 10):
                robot.sim_reset("sparse", s, include=[TARGET[0]])
                g = agent.ground_object(agent.observe(), self._target_id())
                ok = g.best >= 0 and g.confidence >= SURE
                if ok and (g.runner_up < 0 or g.margin >= cfg.ambiguity_margin):
                    self._table_seed = s
                    return
            raise RuntimeError(f"no table where the agent finds the {TARGET[1]}")
        robot.sim_reset("sparse", self._table_seed, include=[TARGET[0]])

    def findable_place(self, old) -> tuple[float, float]:
        """A place on this table, away from `old`, where the agent finds the mug (the person
        may put it anywhere; the test needs a place where grounding works)."""
        robot, agent = self.svc.robot, self.svc.agent
        far = [p for p in PLACES if math.dist(p, old[:2]) > 0.12]
        for p in far:
            robot.sim_place(TARGET[0], pose=(p[0], p[1], 0.0))
            g = agent.ground_object(agent.observe(), self._target_id())
            if g.best >= 0 and g.confidence >= SURE and g.margin >= agent.config.ambiguity_margin:
                return p
        return far[0]

    def _target_id(self) -> int:
        mem = self.svc.memory
        obj = mem.find_object(mem.get_user("Alex").id, TARGET[1])
        assert obj is not None, f"the base memory has no {TARGET[1]}"
        return int(obj.id)

    def say_async(self, text: str) -> Callable[[], str]:
        """Start a turn in a thread; the returned function waits for its joined replies."""
        out: list[str] = []

        def run() -> None:
            out.append("\n".join(r.text for r in self.svc.say(text)))

        t = threading.Thread(target=run, name="pga-fault-turn", daemon=True)
        t.start()
        self._turn = t

        def wait() -> str:
            t.join(REPLY_TIMEOUT)
            return out[0] if out else "(no reply: the turn hung)"

        return wait

    def wait_moving(self, timeout: float = MOVING_TIMEOUT) -> bool:
        """Until the arm moves (False if the turn ended first)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and self._turn.is_alive():
            s = self.svc.robot.latest_state()
            if s is not None and s.moving:
                return True
            time.sleep(0.005)
        return False

    def at_home(self, settle_s: float = 5.0) -> bool:
        """The arm at home, still and empty — allowing `settle_s` for the last motion's end
        to reach the state stream (a loaded machine lags)."""
        home = self.svc.agent.grasper.home
        deadline = time.monotonic() + settle_s
        while True:
            state = self.svc.robot.state()
            err = max(abs(a - b) for a, b in zip(state.q, home, strict=True))
            if err <= HOME_TOLERANCE and not state.moving and not state.holding:
                return True
            if time.monotonic() > deadline:
                log.info("not at home: joint error %.3f rad, moving %s, holding %s",
                         err, state.moving, state.holding)  # fmt: skip
                return False
            time.sleep(0.1)

    def recovers(self) -> tuple[bool, str]:
        """A turn that needs the robot works again, and the arm ends at home."""
        said = "\n".join(r.text for r in self.svc.say(f"where is my {TARGET[1]}?"))
        ok = "can't do that now" not in said and "lost" not in said and self.at_home()
        return ok, said

    def held_on_tray(self) -> bool:
        tray = self.svc.robot.description()["handover_spot"]
        pos = {o["name"]: o["pos"] for o in self.svc.robot.sim_objects()}[TARGET[0]]
        return math.dist(pos[:2], tray[:2]) < 0.09


# -- the scenarios ---------------------------------------------------------------------------
def node_dies(rig: FaultRig, seed: int = 0) -> FaultResult:
    """SIGKILL the robot node while the arm moves; start it again on the same endpoint."""
    t0 = time.monotonic()
    rig.lay_table(seed)
    wait = rig.say_async(f"bring me my {TARGET[1]}")
    rig.wait_moving()
    rig.node.kill()
    reply = wait()
    noticed = "lost the robot" in reply
    rig.start_node()
    back = rig.wait_alive()
    ok, said = rig.recovers() if back else (False, "the node did not come back")
    return FaultResult("node_dies", noticed, ok, reply, said, time.monotonic() - t0)


def node_hangs(rig: FaultRig, seed: int = 0) -> FaultResult:
    """SIGSTOP the robot node while the arm moves (it freezes, its connection stays open);
    SIGCONT it once the agent has given up on it."""
    t0 = time.monotonic()
    rig.lay_table(seed)
    wait = rig.say_async(f"bring me my {TARGET[1]}")
    rig.wait_moving()
    pid = rig.node.proc.pid
    os.kill(pid, signal.SIGSTOP)
    try:
        reply = wait()
    finally:
        os.kill(pid, signal.SIGCONT)
    noticed = "lost the robot" in reply
    back = rig.wait_alive()
    ok, said = rig.recovers() if back else (False, "the node did not come back")
    return FaultResult("node_hangs", noticed, ok, reply, said, time.monotonic() - t0)


def gripper_drops(rig: FaultRig, seed: int = 0) -> FaultResult:
    """The object falls out of the gripper while it is carried to the tray (the sim puts it
    back on the table from under the fingers)."""
    from agent.events import Progress

    t0 = time.monotonic()
    rig.lay_table(seed)
    carrying = threading.Event()

    def on_event(e) -> None:
        if isinstance(e, Progress) and e.task == "fetch" and "bringing" in e.message:
            carrying.set()

    unsubscribe = rig.svc.bus.subscribe(on_event)
    try:
        wait = rig.say_async(f"bring me my {TARGET[1]}")
        if carrying.wait(REPLY_TIMEOUT):
            rig.svc.robot.sim_place(TARGET[0], pose=(0.45, -0.18, 0.0))
        reply = wait()
    finally:
        unsubscribe()
    noticed = "dropped" in reply and not rig.held_on_tray()
    ok, said = rig.recovers()
    return FaultResult("gripper_drops", noticed, ok, reply, said, time.monotonic() - t0)


def object_moved(rig: FaultRig, seed: int = 0) -> FaultResult:
    """The person moves the object after the agent grounded it and before the grasp: the
    agent looks again, finds it at its new place, and fetches it from there."""
    from agent.events import ImageShown

    t0 = time.monotonic()
    rig.lay_table(seed)
    robot = rig.svc.robot
    old = {o["name"]: o["pos"] for o in robot.sim_objects()}[TARGET[0]]
    new = rig.findable_place(old)
    rig.lay_table(seed)
    moved: list[bool] = []

    def on_event(e) -> None:  # in the agent's thread, between grounding and grasp
        if isinstance(e, ImageShown) and e.caption.startswith("fetching") and not moved:
            robot.sim_place(TARGET[0], pose=(new[0], new[1], 0.0))
            moved.append(True)

    unsubscribe = rig.svc.bus.subscribe(on_event)
    try:
        reply = "\n".join(r.text for r in rig.svc.say(f"bring me my {TARGET[1]}"))
    finally:
        unsubscribe()
    noticed = bool(moved) and "moved" in reply
    recovered = rig.held_on_tray() and rig.at_home()
    return FaultResult("object_moved", noticed, recovered, reply, "", time.monotonic() - t0)


SCENARIOS = {
    "node_dies": node_dies,
    "node_hangs": node_hangs,
    "gripper_drops": gripper_drops,
    "object_moved": object_moved,
}
