"""An embedded agent: a sim node of its own (or a robot at an endpoint), the memory, the
dialogue manager — started and stopped together. `pga say`, `pga script`, `pga chat` and
`pga serve` run on it.

The Reminiscence, when it is missing or short, is collected in the background from a second,
headless sim node ("the robot's memory of other days"), so the table the person looks at is
never rearranged under them; propagation and fine-tuning re-run as it grows.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from pathlib import Path

from agent.core import Agent, AgentConfig
from agent.dialogue import DialogueManager
from agent.events import EventBus, MemoryChanged, Progress

log = logging.getLogger(__name__)

RELEARN_EVERY = 100  # tables: re-propagate and fine-tune as the Reminiscence grows


@dataclass
class ServiceConfig:
    household: str = "demo"
    memory: Path | None = None  # None: the default location
    connect: str | None = None  # a robot node already running; None: start a sim node
    robot: str = "sim"
    fast: bool = False  # sim physics as fast as possible (tests, scripts)
    speaker: str | None = None  # default: the household's default speaker
    reminiscence: int = 400  # tables to collect in the background (0: none)
    reminiscence_seed: int = 0
    agent: AgentConfig = field(default_factory=AgentConfig)


class AgentService:
    """Context manager: `with AgentService(cfg) as svc: svc.say("get my wallet")`."""

    def __init__(self, cfg: ServiceConfig, bus: EventBus | None = None) -> None:
        self.cfg = cfg
        self.bus = bus or EventBus()
        self.node = None
        self.robot = None
        self.memory = None
        self.agent: Agent | None = None
        self.dialogue: DialogueManager | None = None
        self._bg: threading.Thread | None = None
        self._bg_stop = threading.Event()
        self.interrupted: list[str] = []  # teaches rolled back after a crash (object names)

    # -- lifecycle ---------------------------------------------------------------------------
    def __enter__(self) -> AgentService:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def start(self) -> None:
        """Start the sim node (unless connecting to a robot), the robot client, the memory and
        the agent. If any of it fails, what was started is stopped again before the error
        goes up, so a failed start leaves no node or session behind (and the process exits)."""
        try:
            self._start()
        except BaseException:
            self.close()
            raise

    def _start(self) -> None:
        from agent.simproc import start_sim
        from memory import Memory
        from skills.robot import RobotClient

        cfg = self.cfg
        self.cfg.agent.household = cfg.household
        if cfg.connect is None:
            args = ["--household", cfg.household] + (["--fast"] if cfg.fast else [])
            self.node = start_sim(*args, robot=cfg.robot)
            endpoint = self.node.endpoint
        else:
            endpoint = cfg.connect
        self.robot = RobotClient(cfg.robot, [endpoint])
        self.robot.wait_until_ready(timeout=30.0)
        self.memory = Memory.open(cfg.memory)
        self.agent = Agent(self.robot, self.memory, cfg.agent, self.bus)
        speaker = cfg.speaker or self._default_speaker()
        self.dialogue = DialogueManager(self.agent, speaker)
        self._recover_interrupted_teaches()
        self._safe_pose()
        if cfg.reminiscence > self.agent.reminiscence_size():
            self._bg = threading.Thread(target=self._collect, name="pga-reminiscence", daemon=True)
            self._bg.start()

    def close(self) -> None:
        self._bg_stop.set()
        if self._bg is not None:
            self._bg.join(timeout=30)
        if self.robot is not None:
            self.robot.close()
        if self.memory is not None:
            self.memory.close()
        if self.node is not None:
            self.node.stop()
        self.robot = self.memory = self.node = None

    def restart(self) -> None:
        """Stop everything and start again (a script's `restart: true`)."""
        self.close()
        self._bg_stop.clear()
        self.start()

    def _default_speaker(self) -> str:
        return household_speaker(self.cfg.household)

    def _recover_interrupted_teaches(self) -> None:
        """A teach cut off by a crash is rolled back; the person is told once."""
        assert self.memory is not None
        for session in self.memory.unfinished_teaches():
            try:
                name = self.memory.get_object(session.object_id).name
            except Exception:  # noqa: BLE001 - the object may be gone with the rollback
                name = "something"
            self.memory.rollback_teach(session.id)
            self.interrupted.append(name)
            assert self.dialogue is not None
            self.dialogue.notices.append(
                f"I was interrupted while learning your {name} — show it to me again?"
            )

    def _safe_pose(self) -> None:
        """The arm may be anywhere after a crash (a robot outlives its agent): stop it, put
        down what it holds, go home. If the robot cannot, that is done before its next use."""
        from skills.kinematics import UnreachableError
        from skills.robot import RobotError

        assert self.agent is not None and self.dialogue is not None
        try:
            said = self.agent.safe_pose()
        except (RobotError, UnreachableError) as exc:
            log.warning("could not bring the arm home on start: %s", exc)
            self.agent._needs_recovery = True
            return
        if said:
            self.dialogue.notices.append(said)

    # -- turns -------------------------------------------------------------------------------
    def say(self, text: str, speaker: str | None = None, unsure: bool = False):
        """One turn (`DialogueManager.handle`; `unsure`: heard, not clearly)."""
        assert self.dialogue is not None, "the service is not started"
        return self.dialogue.handle(text, speaker, unsure=unsure)

    def stop(self) -> None:
        if self.dialogue is not None:
            self.dialogue.stop()

    # -- background Reminiscence -------------------------------------------------------------
    def _collect(self) -> None:
        from agent.learning import remember
        from agent.simproc import start_sim
        from memory import Memory
        from skills.robot import RobotClient

        cfg = self.cfg
        assert self.agent is not None
        try:
            with (
                start_sim("--fast", "--household", cfg.household, robot="memories") as node,
                RobotClient("memories", [node.endpoint]) as robot,
                Memory.open(self.memory.root if self.memory else cfg.memory) as mem,
            ):
                robot.wait_until_ready()
                done = 0

                def progress(fraction: float, message: str) -> None:
                    nonlocal done
                    done += 1
                    self.bus.publish(Progress("reminiscence", fraction, message))
                    if done % RELEARN_EVERY == 0:
                        self._relearn_in_background()

                remember(robot, mem, self.agent.encoder, cfg.household, n=cfg.reminiscence,
                         seed=cfg.reminiscence_seed, progress=progress,
                         should_stop=self._bg_stop.is_set)  # fmt: skip
            if not self._bg_stop.is_set():
                self._relearn_in_background()
        except Exception:
            log.exception("background Reminiscence stopped")

    def _relearn_in_background(self) -> None:
        """Re-propagate and fine-tune when the dialogue is not busy with the robot."""
        dm, agent = self.dialogue, self.agent
        if dm is None or agent is None or not agent.memory.list_objects():
            return
        if not dm._lock.acquire(timeout=60):
            return
        dm.background = "I'm finishing what I learned from my new pictures"
        try:
            agent.relearn()
            self.bus.publish(MemoryChanged("model"))
        except Exception:
            log.exception("background re-learning failed")
        finally:
            dm.background = None
            dm._lock.release()


def household_speaker(household: str) -> str:
    """Who speaks when nobody said: the sim household's default speaker ("Alex" in a home
    without a household file)."""
    try:
        from world.household import load_household  # sim households only

        return load_household(household).default_speaker
    except Exception:  # noqa: BLE001 - a real home has no household file
        return "Alex"
