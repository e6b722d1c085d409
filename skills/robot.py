"""`RobotClient`: the one piece of code that speaks the robot's Zenoh keys.

Every call has a timeout and turns a missing or failed answer into a typed error whose
message says what to do. The client works the same against the sim node (`pga sim`) and a
real-robot bridge; the `sim_*` calls exist only on the sim.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from skills import protocol as P
from skills.errors import PgaError

log = logging.getLogger(__name__)

QUICK_TIMEOUT = 2.0  # [s] state, description, stop, camera: a live node answers in ms
CAMERA_TIMEOUT = 10.0  # [s] a software-rendered frame on a loaded 2-core machine can take seconds
GRIPPER_TIMEOUT = 6.0  # [s] the node gives the fingers up to 2 s of sim time
SIM_TIMEOUT = 30.0  # [s] a table reset settles physics (and may rebuild the model)
TRAJECTORY_MARGIN = 10.0  # [s] added to a trajectory's duration before giving up
POLL = 0.01  # [s] how often a long call looks at its reply channel and the node's liveliness


class RobotError(PgaError):
    """The robot refused or failed a command; the message is the robot's reason."""


class RobotUnavailable(RobotError):
    """No robot node is answering."""


class MotionStopped(RobotError):
    """A trajectory ended early: stopped on request, or by a fault (the message says which)."""


@dataclass(frozen=True)
class GripperResult:
    q: float  # [rad] right_finger_bottom_joint
    gap: float  # [m] between the pads
    holding: bool  # both pads touch an object


@dataclass(frozen=True)
class MotionResult:
    q: tuple[float, ...]  # [rad] where the arm ended
    max_tracking_error: float  # [rad]
    max_speed: tuple[float, ...]  # [rad/s] fastest each joint moved
    duration: float  # [s] trajectory time


class RobotClient:
    """Client of one robot node. Use as a context manager, or call `close()`.

    `connect` lists the node's endpoints (default: loopback 7447). Pass an open `session`
    to share one Zenoh session between clients (it is then not closed here).
    """

    def __init__(
        self,
        robot: str = P.DEFAULT_ROBOT,
        connect: Sequence[str] = (P.DEFAULT_ENDPOINT,),
        session: Any = None,
    ) -> None:
        import zenoh

        self.keys = P.Keys(robot)
        self.connect = list(connect)
        self._own_session = session is None
        if session is None:
            conf = P.zenoh_config(connect=self.connect)
            session = zenoh.open(zenoh.Config.from_json5(json.dumps(conf)))
        self.session = session
        self._zenoh = zenoh
        self._alive = threading.Event()
        self.lost_at: float | None = None  # [s, monotonic] when the token last went away
        self._latest: P.RobotState | None = None
        self._latest_lock = threading.Lock()
        self._description: dict | None = None
        self._listeners: list[Callable[[bool], None]] = []
        self._subs = [
            session.liveliness().declare_subscriber(
                self.keys.alive, self._on_liveliness, history=True
            ),
            session.declare_subscriber(self.keys.state, self._on_state),
        ]

    # -- lifecycle ---------------------------------------------------------------------------
    def __enter__(self) -> RobotClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        for sub in self._subs:
            try:
                sub.undeclare()
            except Exception as exc:  # noqa: BLE001 - the session may already be closed
                log.debug("undeclare failed: %s", exc)
        self._subs = []
        if self._own_session:
            self.session.close()

    def _on_liveliness(self, sample: Any) -> None:
        alive = sample.kind == self._zenoh.SampleKind.PUT
        if alive:
            self._alive.set()
        else:
            self.lost_at = time.monotonic()
            self._alive.clear()
        for fn in list(self._listeners):
            try:
                fn(alive)
            except Exception:  # a listener's bug must not stop the others
                log.exception("liveliness listener failed")

    def on_liveliness(self, fn: Callable[[bool], None]) -> None:
        """Call `fn(alive)` from a Zenoh thread whenever the node's liveliness token comes
        (True) or goes (False): a node that dies or hangs past its lease is noticed at once."""
        self._listeners.append(fn)

    def _on_state(self, sample: Any) -> None:
        try:
            state = P.RobotState.from_dict(json.loads(sample.payload.to_bytes()))
        except _MALFORMED as exc:
            log.warning("ignoring a malformed robot/state sample: %s", exc)
            return
        with self._latest_lock:
            self._latest = state

    @property
    def alive(self) -> bool:
        """Whether the node's liveliness token is present."""
        return self._alive.is_set()

    def wait_until_ready(self, timeout: float = 30.0) -> None:
        """Block until the node answers (used right after starting it)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                self.description()
                return
            except RobotUnavailable:
                time.sleep(0.1)
        raise self._unavailable(f"after waiting {timeout:.0f} s")

    def _unavailable(self, detail: str = "") -> RobotUnavailable:
        where = ", ".join(self.connect) or "this Zenoh session"
        extra = f" ({detail})" if detail else ""
        return RobotUnavailable(
            f"robot node {self.keys.robot!r} is not answering on {where}{extra} "
            "— is `pga sim` running?"
        )

    # -- the query path ----------------------------------------------------------------------
    def _get(self, key: str, body: dict | None, timeout: float, watch_liveliness: bool = False):
        """One query; returns the first reply (ok) or raises RobotError / RobotUnavailable."""
        payload = json.dumps(body) if body is not None else None
        try:
            replies = self.session.get(key, payload=payload, timeout=timeout)
        except self._zenoh.ZError as exc:
            raise self._unavailable(str(exc)) from None
        deadline = time.monotonic() + timeout + 0.5
        was_alive = self.alive
        while True:
            try:
                reply = replies.try_recv()
            except self._zenoh.ZError:  # channel closed: the query is over, no reply came
                raise self._unavailable() from None
            if reply is not None:
                break
            if watch_liveliness and was_alive and not self.alive:
                raise self._unavailable("it went away during the command")
            if time.monotonic() > deadline:
                raise self._unavailable(f"no reply within {timeout:.1f} s")
            time.sleep(POLL)
        if reply.ok is None:
            text = _error_text(reply.err.payload.to_bytes())
            if text == "Timeout":  # Zenoh's own answer: the node took longer than `timeout`
                raise self._unavailable(f"{key} took longer than {timeout:.1f} s")
            raise RobotError(text)
        return reply.ok

    def _get_json(self, key: str, body: dict | None, timeout: float, **kw: Any) -> dict:
        sample = self._get(key, body, timeout, **kw)
        try:
            data = json.loads(sample.payload.to_bytes())
        except (ValueError, RecursionError) as exc:  # and JSON nested too deeply
            raise RobotError(f"malformed reply on {key}: {exc!r}") from None
        if not isinstance(data, dict) or not data.get("ok", False):
            raise RobotError(str(data.get("error", data)) if isinstance(data, dict) else str(data))
        return data

    # -- robot -------------------------------------------------------------------------------
    def description(self) -> dict:
        """The robot description (MJCF, joint names, limits); fetched once."""
        if self._description is None:
            data = self._get_json(self.keys.description, None, QUICK_TIMEOUT)
            found = data.get("description")
            if not isinstance(found, dict):
                raise RobotError("robot sent a malformed description: no `description` object")
            self._description = found
        return self._description

    def state(self) -> P.RobotState:
        """The current state, asked for now."""
        data = self._get_json(self.keys.state, None, QUICK_TIMEOUT)
        try:
            return P.RobotState.from_dict(data["state"])
        except _MALFORMED as exc:
            raise RobotError(f"robot sent a malformed state: {exc}") from None

    def latest_state(self) -> P.RobotState | None:
        """The newest published state (no round trip), or None before the first one."""
        with self._latest_lock:
            return self._latest

    def camera(self) -> P.RGBDFrame:
        """One RGB-D frame from the robot's camera."""
        sample = self._get(self.keys.camera, None, CAMERA_TIMEOUT)
        try:
            meta = json.loads(sample.attachment.to_bytes())
            data = sample.payload.to_bytes()
            n = int(meta["rgb_bytes"])
            return P.decode_frame(data[:n], data[n : n + int(meta["depth_bytes"])], meta)
        except (AttributeError, *_MALFORMED) as exc:
            raise RobotError(f"robot sent a malformed camera frame: {exc}") from None

    def execute(self, trajectory: P.JointTrajectory) -> MotionResult:
        """Run a joint trajectory; returns when the arm has arrived.

        Raises MotionStopped when it was stopped or faulted on the way.
        """
        timeout = trajectory.duration + TRAJECTORY_MARGIN
        try:
            data = self._get_json(
                self.keys.trajectory, trajectory.to_dict(), timeout, watch_liveliness=True
            )
        except RobotUnavailable:
            raise
        except RobotError as exc:
            raise MotionStopped(str(exc)) from None
        return _built(self.keys.trajectory, lambda: MotionResult(
            tuple(float(v) for v in data["q"]),
            float(data.get("max_tracking_error", 0.0)),
            tuple(float(v) for v in data.get("max_speed", [])),
            float(data.get("duration", trajectory.duration)),
        ))  # fmt: skip

    def gripper(self, command: str, q: float | None = None) -> GripperResult:
        """`open`, `close` or `move` (to q [rad]); returns when the fingers have stopped."""
        if command not in P.GRIPPER_COMMANDS:
            raise ValueError(f"gripper command must be one of {P.GRIPPER_COMMANDS}")
        body: dict[str, Any] = {"command": command}
        if q is not None:
            body["q"] = float(q)
        data = self._get_json(self.keys.gripper, body, GRIPPER_TIMEOUT, watch_liveliness=True)
        return _built(self.keys.gripper, lambda: GripperResult(
            float(data["q"]), float(data["gap"]), bool(data["holding"])
        ))  # fmt: skip

    def open_gripper(self) -> GripperResult:
        return self.gripper("open")

    def close_gripper(self) -> GripperResult:
        return self.gripper("close")

    def stop(self) -> None:
        """Stop the arm now; it holds its position."""
        self._get_json(self.keys.stop, None, QUICK_TIMEOUT)

    # -- sim only ----------------------------------------------------------------------------
    def sim_objects(self, boxes: bool = False) -> list[dict]:
        """Sim truth: every object with its pose (and, with `boxes`, its 2D box in view)."""
        data = self._get_json(self.keys.sim_objects, {"boxes": boxes}, SIM_TIMEOUT)
        objects = _built(self.keys.sim_objects, lambda: list(data["objects"]))
        if not all(isinstance(o, dict) for o in objects):
            raise RobotError(f"robot sent a malformed reply on {self.keys.sim_objects}")
        return objects

    def sim_place(
        self,
        name: str,
        spot: str | None = None,
        pose: tuple[float, float, float] | None = None,
        remove: bool = False,
    ) -> dict:
        """Put an object on the show spot / handover tray, at (x, y, yaw), or away."""
        body: dict[str, Any] = {"name": name}
        if remove:
            body["remove"] = True
        elif spot is not None:
            body["spot"] = spot
        elif pose is not None:
            body["pose"] = list(pose)
        else:
            raise ValueError("sim_place needs a spot, a pose or remove=True")
        return self._get_json(self.keys.sim_place, body, SIM_TIMEOUT)

    def sim_reset(
        self,
        kind: str = "heterogeneous",
        seed: int = 0,
        include: Sequence[str] = (),
        household: str | None = None,
    ) -> dict:
        """Lay a new seeded table (the arm goes home). Returns the objects laid."""
        body: dict[str, Any] = {"kind": kind, "seed": int(seed), "include": list(include)}
        if household is not None:
            body["household"] = household
        return self._get_json(self.keys.sim_reset, body, SIM_TIMEOUT)


#: What a reply that is not what the protocol says raises while it is read: JSON nested too
#: deeply, an integer of thousands of digits or one past a float (OverflowError), a field
#: missing or of the wrong type.
_MALFORMED = (KeyError, TypeError, ValueError, OverflowError, RecursionError)


def _built(key: str, build: Callable[[], Any]) -> Any:
    """`build()` from a reply's fields; RobotError naming `key` when they are not as sent."""
    try:
        return build()
    except _MALFORMED as exc:
        raise RobotError(f"robot sent a malformed reply on {key}: {exc!r}") from None


def _error_text(raw: bytes) -> str:
    try:
        data = json.loads(raw)
        if isinstance(data, dict) and "error" in data:
            return str(data["error"])
    except (ValueError, RecursionError):
        pass
    return raw.decode("utf-8", "replace")
