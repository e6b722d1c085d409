"""The agent's body and memory: one object that owns the robot connection, the memory graph,
the models and the event stream, and offers the operations the dialogue composes.

The dialogue manager (`agent.dialogue`) decides *what* to do; this module knows *how*: look
at the table, ground a name, pick and hand over, teach, re-learn. Heavy models load on first
use; `warm_up()` loads them ahead of the first turn.
"""

from __future__ import annotations

import io
import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from agent.events import EventBus, ImageShown, MemoryChanged, Motion, Progress

log = logging.getLogger(__name__)

MOVED_RADIUS = 0.03  # [m] a grounded object further than this from where it was has moved
SAFE_RELEASE = 0.25  # [m] TCP height over the tray when putting down what a restart found held
STILL_SPEED = 0.02  # [rad/s] joint speed below which a stopped arm counts as at rest
STILL_TIMEOUT = 2.0  # [s] how long a restart waits for the stopped arm to come to rest
RECOVERY_GRACE_S = 8.0  # [s] a node that is back may take this long to answer again
RECOVERY_RETRY_S = 0.5  # [s] between tries of the recovery in that time
# [s] A node's token can go and come back within milliseconds when its link is re-established
# (a node resumed after hanging: its old link is torn down just after it is back). A turn
# that finds the robot gone this soon after it went waits until then before refusing.
RECONNECT_GRACE_S = 2.0
LOST_ROBOT = (
    "I've lost contact with the robot, so I stopped. I'll move the arm home when it's back."
)
ROBOT_BACK = "The robot is back."


@dataclass
class AgentConfig:
    household: str = "demo"  # the sim household (what `sim/*` calls lay out)
    views: int = 10  # A, rotate-and-capture views per taught object
    finetune_epochs: int = 12
    finetune_seconds: float = 45.0  # the 60 s teach-to-ready budget minus capture time
    ambiguity_margin: float = 0.2  # best and runner-up closer than this in probability: ask
    min_confidence: float = 0.35  # below this the object is "not here"
    grasp_retries: int = 1
    hand_over: bool = True  # fetch ends on the handover tray (else the object is put back)
    seed: int = 0
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class LookalikeSpace:
    """What `Agent.ground_object` holds a frame's proposals against (`agent.head`): the
    known objects' ids and (K, H) unit means of their taught and view nodes, each object's
    look on the tables (`OwnLook`), the instance head's weights, and whether the space has
    the instance encoder's vectors."""

    ids: list[int]
    protos: np.ndarray
    looks: dict
    weights: np.ndarray | None
    with_instance: bool


def robot_there(robot, robot_lost: str | None) -> bool:
    """Whether the robot node is there: its client's liveliness, or without one the agent's
    own flag (`robot_lost`). A node whose token went less than RECONNECT_GRACE_S ago is given
    until then to come back (a `make test` run hit that flap in the hang fault test)."""
    if not hasattr(robot, "alive"):
        return robot_lost is None
    lost_at = getattr(robot, "lost_at", None)
    while not robot.alive:
        if lost_at is None or time.monotonic() > lost_at + RECONNECT_GRACE_S:
            return False
        time.sleep(0.02)
    return True


class Agent:
    """Everything the dialogue needs. Thread-safe where it matters: `stop()` from any thread."""

    def __init__(
        self,
        robot,
        memory,
        config: AgentConfig | None = None,
        bus: EventBus | None = None,
        generic=None,
    ) -> None:
        self.robot = robot
        self.memory = memory
        self.config = config or AgentConfig()
        self.bus = bus or EventBus()
        self._generic = generic
        self._personal = None
        self._personal_model_id: int | None = None
        self._encoder = None
        self._text = None
        self._grasper = None
        self._stop = threading.Event()
        self._proto_cache: tuple | None = None
        self.turn = 0
        self.robot_lost: str | None = None  # why the robot went away (None: it is there)
        self._needs_recovery = False  # the robot came back: home the arm before using it
        watch = getattr(robot, "on_liveliness", None)
        if watch is not None:
            watch(self._on_robot_liveliness)
        self.bus.subscribe(self._on_event)

    def _on_event(self, event) -> None:
        if isinstance(event, MemoryChanged):
            # labels, objects or models changed: the look-alike space is rebuilt when next
            # needed (the key check alone can miss a forgotten object's ids reused by a teach)
            self._proto_cache = None

    # -- resources ---------------------------------------------------------------------------
    @property
    def encoder(self):
        if self._encoder is None:
            from skills.encoder import load_encoder

            self._encoder = load_encoder()
        return self._encoder

    @property
    def text(self):
        if self._text is None:
            from skills.text import shared_text_encoder

            self._text = shared_text_encoder()
        return self._text

    @property
    def generic(self):
        if self._generic is None:
            from agent.runtime import load_generic

            self._generic = load_generic()
        return self._generic

    @property
    def grasper(self):
        if self._grasper is None:
            from skills.grasp import Grasper

            # "stop" also holds back the next motion when it lands between two of them
            self._grasper = Grasper(self.robot, should_stop=lambda: self.stopping)
        return self._grasper

    def grounder(self):
        """The newest personal grounder in memory (or the generic one)."""
        record = self.memory.latest_model("personal")
        if record is None:
            return self.generic
        if record.id != self._personal_model_id:
            from skills.ground import Grounder

            try:
                self._personal = Grounder.from_bytes(self.memory.model_bytes(record.id))
            except Exception as exc:  # noqa: BLE001 - torch raises many kinds for bad bytes
                # a damaged checkpoint (a disk error, a hand-edited file): the generic model,
                # said once, instead of a traceback on every turn; the next relearn replaces it
                log.warning(
                    "the personal grounding model %d cannot be loaded (%s: %s); using the "
                    "generic one until the next relearn (`pga train personal` makes one now)",
                    record.id, type(exc).__name__, str(exc)[:200],
                )  # fmt: skip
                self._personal = self.generic
            self._personal_model_id = record.id
        return self._personal

    def warm_up(self) -> None:
        """Load the models now rather than on the first turn."""
        _ = self.encoder, self.text.embed(["hello"]), self.generic, self.grounder()

    # -- stop --------------------------------------------------------------------------------
    def stop(self) -> None:
        """Stop the arm now and make long work give up at its next step."""
        self._stop.set()
        try:
            self.robot.stop()
        except Exception as exc:  # noqa: BLE001 - a dead robot cannot move either
            log.warning("stop: %s", exc)
        self.bus.publish(Motion("stopped", "stop requested", turn=self.turn))

    def clear_stop(self) -> None:
        self._stop.clear()

    @property
    def stopping(self) -> bool:
        return self._stop.is_set()

    # -- the robot's health ------------------------------------------------------------------
    def _on_robot_liveliness(self, alive: bool) -> None:
        """The robot node's liveliness token came or went (a Zenoh callback thread)."""
        from agent.events import Reply

        if not alive and self.robot_lost is None:
            self.robot_lost = "the robot node stopped answering"
            self._needs_recovery = True
            log.warning("robot node lost")
            self.bus.publish(Motion("fault", self.robot_lost, turn=self.turn))
            self.bus.publish(Reply(LOST_ROBOT, turn=self.turn))
        elif alive and self.robot_lost is not None:
            self.robot_lost = None
            log.info("robot node back")
            self.bus.publish(Reply(ROBOT_BACK, turn=self.turn))

    def ensure_robot(self) -> str | None:
        """Before using the robot: fail clearly while it is away; once it is back after a
        fault, stop it and bring the arm home first. Returns what was done (for the person)."""
        from skills.robot import RobotUnavailable

        # The client's liveliness is the truth: it is set before the listeners run, so just
        # after the node came back `robot_lost` may still be set for a moment (the callback
        # that clears it has not run yet) — that is no reason to refuse the turn.
        if not robot_there(self.robot, self.robot_lost):
            raise RobotUnavailable(
                "I've lost contact with the robot — is it switched on? I'll carry on when it's back"
            )
        if not self._needs_recovery:
            return None
        deadline = time.monotonic() + RECOVERY_GRACE_S
        while True:
            try:
                said = self.safe_pose()
                break
            except RobotUnavailable:
                # A node that has just come back (restarted, or resumed after hanging) may
                # miss its first queries while it catches up: a few seconds' grace before
                # the person is told (fault bench: 1 of 3 resumed hangs failed here).
                if time.monotonic() > deadline or not getattr(self.robot, "alive", True):
                    raise
                time.sleep(RECOVERY_RETRY_S)
        self._needs_recovery = False
        return said

    def safe_pose(self) -> str | None:
        """Stop the arm, put down anything it holds on the handover tray, and go home (after
        a restart or a robot fault: the arm may be anywhere). Returns a sentence for the
        person when something was in the gripper; raises RobotError if the robot fails."""
        from skills.grasp import HANDOVER_HEIGHT, LIFT, _tool_rotation
        from skills.kinematics import UnreachableError
        from skills.robot import MotionStopped

        robot, grasper = self.robot, self.grasper
        robot.stop()
        said = None
        state = self._wait_still()
        if state.holding:
            tray = np.array([*grasper.handover[:2], grasper.table_z + SAFE_RELEASE])
            rot = _tool_rotation(state)
            try:
                try:
                    grasper.move_to(tray, rot, free_yaw=True)
                except UnreachableError:
                    # Down low with it (the agent died between closing the gripper and the
                    # lift): no joint path leaves the table's clearance from there, so
                    # straight up first, as the pick would have.
                    grasper.line_to(np.asarray(state.tcp_pos) + np.array([0.0, 0.0, LIFT]), rot)
                    grasper.move_to(tray, _tool_rotation(robot.state()), free_yaw=True)
                low = tray - np.array([0.0, 0.0, SAFE_RELEASE - 2 * HANDOVER_HEIGHT])
                try:
                    grasper.line_to(low, _tool_rotation(robot.state()))
                except (UnreachableError, MotionStopped) as exc:  # something tall held
                    log.info("could not lower over the tray: %s", exc)
                robot.open_gripper()
                said = "I was holding something when I started, so I put it on the tray."
            except (UnreachableError, MotionStopped) as exc:
                log.warning("could not reach the tray with the held object: %s", exc)
                said = "I'm holding something I couldn't put down — please take it from me."
        try:
            grasper.go_home()
        except UnreachableError as exc:
            log.warning("no checked path home (%s); moving home directly", exc)
            from skills.motion import plan_joint_move

            robot.execute(plan_joint_move(grasper._q(), grasper.home, grasper.kin.limits))
        self.bus.publish(Motion("idle", "arm home", turn=self.turn))
        return said

    def _wait_still(self):
        """The state once the stopped arm is at rest: a stop brakes the arm over a moment, and
        a plan made from the state before that would start where the arm no longer is."""
        deadline = time.monotonic() + STILL_TIMEOUT
        state = self.robot.state()
        while time.monotonic() < deadline:
            if not state.moving and max(map(abs, state.qd), default=0.0) < STILL_SPEED:
                break
            time.sleep(0.05)
            state = self.robot.state()
        return state

    # -- perception --------------------------------------------------------------------------
    def observe(self):
        from agent.learning import observe

        self.ensure_robot()
        return observe(self.robot, self.encoder)

    def still_there(self, obs, index: int) -> bool:
        """Whether proposal `index` of `obs` still stands where it was (a fresh frame, no
        embeddings): the person may have moved it since it was grounded."""
        from skills.proposals import propose

        was = np.asarray(obs.proposals[index].centroid[:2], dtype=float)
        now = [np.asarray(p.centroid[:2], dtype=float) for p in propose(self.robot.camera())]
        return any(float(np.linalg.norm(c - was)) < MOVED_RADIUS for c in now)

    def show_image(self, obs, boxes: list[tuple[int, str]], caption: str = "") -> None:
        """Publish the frame with the given proposals boxed and labelled."""
        from agent.learning import encode_png

        drawn = tuple((tuple(int(v) for v in obs.proposals[i].box), label) for i, label in boxes)
        self.bus.publish(ImageShown(encode_png(obs.frame.rgb), drawn, caption, turn=self.turn))

    def known_objects(self):
        from agent.intents import KnownObject

        users = {u.id: u.name for u in self.memory.list_users()}
        return [
            KnownObject(o.id, users.get(o.owner, "?"), o.name, tuple(o.paraphrases))
            for o in self.memory.list_objects()
        ]

    def owners(self) -> list[str]:
        return [u.name for u in self.memory.list_users()]

    def indicator(self, object_id: int) -> str:
        """The text the grounder was trained with for this object."""
        o = self.memory.get_object(object_id)
        return f"{self.memory.get_user(o.owner).name}'s {o.name}"

    def ground_object(self, obs, object_id: int):
        """Ground the person's object: the grounder's answer, with proposals that look more
        like another of the memory's objects pushed down (`agent.head.penalise_lookalikes`)
        and those far from the object's own look on the tables where it was found
        (`agent.head.unlike_own_look`), compared in `skills.encoders.instance.instance_space`."""
        from agent.head import among_lookalikes, project
        from agent.learning import instance_vectors
        from skills.encoders.instance import instance_space

        model = self.grounder()
        g = model.ground(obs.features, self.text.embed_one(self.indicator(object_id)))
        space = self._lookalike_space()
        look = space.looks.get(object_id)
        if look is not None and look.floor is None:
            look = None  # too few table crops to know its spread: nothing to compare with
        known = object_id in space.ids and len(space.ids) >= 2
        if len(obs.proposals) == 0 or (look is None and not known):
            return g
        inst = instance_vectors(obs.frame.rgb, obs.boxes) if space.with_instance else None
        head = project(np.asarray(obs.features.visual, dtype=np.float32), space.weights)
        z = instance_space(head, next(iter(inst.values())) if inst else None)
        return among_lookalikes(g, z, space.ids, space.protos, object_id, model.threshold, look)

    def _lookalike_space(self) -> LookalikeSpace:
        """What `ground_object` compares proposals with (`LookalikeSpace`), cached until the
        memory's labels change."""
        from agent.head import load_head, own_looks, project, prototypes
        from agent.learning import learning_table
        from skills.encoders.instance import instance_space

        encoder_id = self.encoder.encoder_id
        quick = self.memory.node_table(encoder_id=encoder_id)  # no vectors: a quick query
        labelled = quick.labels >= 0
        key = (
            tuple(quick.ids[labelled].tolist()),
            tuple(quick.labels[labelled].tolist()),
            tuple(quick.sources[labelled].tolist()),
        )
        if self._proto_cache is not None and self._proto_cache[0] == key:
            return self._proto_cache[1]
        table = learning_table(self.memory, encoder_id)  # with the instance vectors
        weights = load_head(encoder_id)
        rows = np.flatnonzero(table.labels >= 0)
        if len(rows) == 0:  # nothing taught yet (or all forgotten): nothing to compare with
            value = LookalikeSpace([], np.zeros((0, 0), np.float32), {}, weights, False)
            self._proto_cache = (key, value)
            return value
        inst = table.aligned_embeddings()
        z = instance_space(
            project(np.asarray(table.embeddings(), dtype=np.float32)[rows], weights),
            None if inst is None else inst[rows],
        )
        labels, sources = table.labels[rows], table.sources[rows]
        mine = np.isin(sources, ("taught", "view"))
        ids, protos = prototypes(z[mine], labels[mine])
        looks = own_looks(z, labels, sources)
        value = LookalikeSpace(ids, protos, looks, weights, inst is not None)
        self._proto_cache = (key, value)
        return value

    def ground_text(self, obs, text: str, personal: bool = False):
        model = self.grounder() if personal else self.generic
        return model.ground(obs.features, self.text.embed_one(text))

    def describe(self, obs, i: int, others: list[int]) -> str:
        """A few words that tell proposal i from `others`: its colour, or where it stands."""
        from agent.phrases import describe_proposal

        return describe_proposal(obs, i, others)

    # -- acting ------------------------------------------------------------------------------
    def fetch(
        self, obs, index: int, name: str, progress: Callable[[float, str], None] | None = None
    ):
        """Pick proposal `index` and hand it over (or put it back). Returns the PickResult."""
        from agent.events import GraspResult
        from skills.grasp import GraspError
        from skills.robot import MotionStopped

        self.ensure_robot()
        self.bus.publish(Motion("moving", f"fetching {name}", turn=self.turn))
        prop = obs.proposals[index]
        try:
            result = self.grasper.pick(
                prop.points,
                scene=obs.frame,
                retries=self.config.grasp_retries,
                progress=lambda m: progress and progress(0.3, m),
            )
        except Exception as exc:
            self.bus.publish(GraspResult(False, name, str(exc), turn=self.turn))
            raise
        self.bus.publish(GraspResult(True, name, attempts=result.attempts, turn=self.turn))
        if progress:
            progress(0.7, "bringing it over")
        if self.stopping:  # stopped between the lift and the way to the tray: hold still
            raise MotionStopped("stopped by request")
        try:
            if self.config.hand_over:
                self.grasper.hand_over(result)
            else:
                self.grasper.put_down(result)
                self.grasper.go_home()
        except GraspError as exc:  # dropped on the way: open, go home, say so
            self.bus.publish(GraspResult(False, name, str(exc), turn=self.turn))
            self._home_after_drop()
            raise
        self.bus.publish(Motion("idle", "", turn=self.turn))
        return result

    def _home_after_drop(self) -> None:
        from skills.kinematics import UnreachableError
        from skills.robot import RobotError

        try:
            self.robot.open_gripper()
            self.grasper.go_home()
        except (RobotError, UnreachableError) as exc:
            log.warning("could not go home after dropping: %s", exc)

    def teach(self, owner: str, name: str, target_box=None, progress=None):
        from agent.learning import teach

        self.ensure_robot()
        self.bus.publish(Motion("moving", f"looking at your {name}", turn=self.turn))
        before = {t.id for t in self.memory.unfinished_teaches()}
        try:
            result = teach(
                self.robot,
                self.memory,
                self.encoder,
                owner,
                name,
                target_box=target_box,
                n_views=self.config.views,
                progress=progress,
                should_stop=lambda: self.stopping,
            )
        except BaseException:
            self.rollback_new_teaches(before)
            raise
        self.bus.publish(Motion("idle", "", turn=self.turn))
        self.bus.publish(MemoryChanged("taught", result.object_id, owner, name, turn=self.turn))
        return result

    def rollback_new_teaches(self, before: set[int]) -> None:
        """Undo the teaches begun since `before` (a failed or stopped teach leaves nothing
        half-learned behind)."""
        for t in self.memory.unfinished_teaches():
            if t.id not in before:
                self.memory.rollback_teach(t.id)
                self.bus.publish(MemoryChanged("rolled_back", t.object_id or 0, turn=self.turn))

    def relearn(self, progress=None) -> dict[int, int]:
        """Propagate over the memory and fine-tune the personal grounder. Returns, per object,
        how many nodes propagation found."""
        from agent.learning import run_propagation
        from agent.personal import NothingToLearn, PersonalTraining, train_personal

        say = progress or (lambda _f, _m: None)
        say(0.0, "finding it in my pictures")
        stats = run_propagation(self.memory, self.encoder.encoder_id)
        self.bus.publish(
            Progress("propagation", 1.0, f"{sum(stats.propagated.values())} found", turn=self.turn)
        )
        if not self.memory.list_objects():
            return {}
        cfg = PersonalTraining(
            epochs=self.config.finetune_epochs,
            max_seconds=self.config.finetune_seconds,
            seed=self.config.seed,
        )
        try:
            train_personal(
                self.memory,
                self.generic,
                self.encoder.encoder_id,
                self.text,
                cfg,
                progress=lambda f, m: say(f, m),
                likely=stats.likely,
            )
        except NothingToLearn as exc:  # the grounder in use stays as it is
            log.warning("not fine-tuning: %s", exc)
            return stats.propagated
        self.bus.publish(MemoryChanged("model", turn=self.turn))
        try:  # built now rather than on the next fetch's way to the arm
            self._lookalike_space()
        except Exception:  # the teach itself is done; the next grounding tries again
            log.warning("could not prepare the look-alike check", exc_info=True)
        return stats.propagated

    def reminiscence_size(self) -> int:
        return int(self.memory.stats().images.get("reminiscence", 0))

    def store_fetch_image(self, obs) -> list[int]:
        """Keep a frame the person talked about: its proposals become (unlabelled) nodes."""
        from agent.learning import store_observation

        _, ids = store_observation(self.memory, obs, "fetch", self.encoder.encoder_id)
        return ids


def png_of(rgb: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgb).save(buf, format="PNG")
    return buf.getvalue()


def now() -> float:
    return time.time()
