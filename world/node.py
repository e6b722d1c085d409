"""The sim robot node: a process that owns the MuJoCo scene and serves the robot over Zenoh.

It speaks exactly the keys of `skills.protocol.Keys`, so a real Gen3 Lite bridge could take
its place. One thread (the sim thread) owns the MuJoCo data and the GL context: it steps
physics, executes trajectories and renders. Zenoh callbacks only parse a request and queue
it; the sim thread answers when the work is done (a trajectory replies when the arm has
arrived, was stopped, or faulted). `robot/stop` is acted on at the next physics step.

Real time by default; `fast=True` steps as fast as the CPU allows and only while there is
work (a motion, a gripper action, settling), so sim seconds cost little wall time.
"""

from __future__ import annotations

import json
import logging
import math
import queue
import threading
import time
import zlib
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from skills import protocol as P
from world import constants as C
from world import gripper as G
from world.description import VELOCITY_LIMITS, description
from world.household import Household, load_household
from world.sampler import (
    KINDS,
    check_settled,
    footprint,
    lay,
    placed_footprint,
    quat_yaw,
    sample,
    separated,
)
from world.scene import CameraConfig, Scene, SceneConfig

log = logging.getLogger(__name__)

STEP_CHUNK = 0.01  # [s] physics advanced between looks at the request queue
SETTLE_AFTER_TRAJECTORY = 0.15  # [s] the arm keeps tracking the last sample this long
TRAJECTORY_START_TOLERANCE = 0.05  # [rad] a trajectory must start where the arm is
TRACKING_FAULT = 0.35  # [rad] tracking error that stops the arm (blocked, collision)
VELOCITY_TOLERANCE = 1.05  # trajectories may touch the published limit, not exceed it by 5 %
GRIPPER_TIMEOUT = 2.0  # [s] sim time for an open / close to settle
GRIPPER_STILL = 0.002  # [m/s] finger speed below which the fingers have stopped
PLACE_SETTLE = 0.5  # [s] physics after putting an object down
PLACE_GAP = 0.01  # [m] clearance an object put on a spot gets from its neighbours' footprints
HALT_SETTLE = 0.4  # [s] physics after a stop, while the arm brakes (fast mode)
MAX_PAYLOAD = 4_000_000  # [bytes] larger requests are refused unread


# Fields each command accepts; anything else is refused (a typo must not silently do nothing).
FIELDS = {
    "camera": set(),
    "trajectory": {"times", "positions", "velocities"},
    "gripper": {"command", "q"},
    "objects": {"boxes"},
    "place": {"name", "spot", "pose", "yaw", "remove"},
    "reset": {"kind", "seed", "include", "household"},
}


class BadRequest(ValueError):
    """The request cannot be carried out as sent; the message says why."""


@dataclass
class NodeConfig:
    robot: str = P.DEFAULT_ROBOT
    listen: list[str] = field(default_factory=lambda: [P.DEFAULT_ENDPOINT])
    connect: list[str] = field(default_factory=list)
    household: str = "demo"
    kind: str = "heterogeneous"
    seed: int = 0
    fast: bool = False
    state_hz: float = 50.0  # [Hz] robot/state publication rate (wall clock)
    depth_noise: bool = True


@dataclass
class _Request:
    kind: str
    query: Any  # zenoh.Query, replied by the sim thread or the encoder
    body: dict


@dataclass
class _Motion:
    """A trajectory being executed."""

    query: Any
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    start_time: float  # [s] sim time at which sample 0 is commanded
    max_error: float = 0.0  # [rad] worst tracking error so far
    max_speed: np.ndarray = field(default_factory=lambda: np.zeros(6))  # [rad/s] per joint
    q_ref: np.ndarray | None = None  # [rad] the reference being tracked now


@dataclass
class _GripperAction:
    query: Any
    target_slide: float
    start_time: float
    still_since: float | None = None


def _reply_json(query: Any, payload: dict) -> None:
    query.reply(query.key_expr, json.dumps(payload), encoding="application/json")


def _reply_error(query: Any, message: str) -> None:
    query.reply_err(json.dumps(P.error(message)), encoding="application/json")


def _finish(query: Any, payload: dict) -> None:
    try:
        if payload.get("ok", False):
            _reply_json(query, payload)
        else:
            _reply_error(query, str(payload.get("error")))
    except Exception as exc:  # noqa: BLE001 - a client that went away must not stop the node
        log.debug("could not reply: %s", exc)
    finally:
        query.drop()


def _parse_body(query: Any) -> dict:
    raw = query.payload
    if raw is None:
        return {}
    data = raw.to_bytes()
    if len(data) > MAX_PAYLOAD:
        raise BadRequest(f"request of {len(data)} bytes is larger than the {MAX_PAYLOAD} allowed")
    if not data.strip():
        return {}
    try:
        body = json.loads(data)
    except ValueError as exc:  # not UTF-8, not JSON, or an integer of thousands of digits
        raise BadRequest(f"request is not valid JSON: {exc}") from None
    except RecursionError:  # "[[[[…" thousands deep: json gives up; answer, don't go silent
        raise BadRequest("request JSON is nested too deeply; send a flat JSON object") from None
    if not isinstance(body, dict):
        raise BadRequest(f"request must be a JSON object, got {type(body).__name__}")
    return body


class SimNode:
    """The simulated robot. `run()` serves until `shutdown()` (or Ctrl+C)."""

    def __init__(self, cfg: NodeConfig) -> None:
        self.cfg = cfg
        self.keys = P.Keys(cfg.robot)
        self._requests: queue.Queue[_Request] = queue.Queue()
        self._stop_now = threading.Event()
        self._running = threading.Event()
        self._wake = threading.Event()  # set when a request arrives (fast mode sleeps on it)
        self._encoder = ThreadPoolExecutor(max_workers=1, thread_name_prefix="pga-encode")
        self._rng = np.random.default_rng(cfg.seed)  # depth noise; reseeded with each table
        self._motion: _Motion | None = None
        self._gripper: _GripperAction | None = None
        self._state: dict = {}
        self._state_lock = threading.Lock()
        self._description = description()
        self._clock_base = 0.0  # [s] robot clock at the last scene reset
        self._settle_until = 0.0  # [s] sim time until which physics runs even when idle
        self.household: Household = load_household(cfg.household)
        self.scene = self._make_scene(self.household)
        self._reset_table(cfg.kind, cfg.seed, ())

    # -- set-up ------------------------------------------------------------------------------
    def _make_scene(self, household: Household) -> Scene:
        cam = CameraConfig(depth_noise=self.cfg.depth_noise)
        scene = Scene(household.instances, SceneConfig(camera=cam))
        m = scene.model
        self._arm_qpos = np.array([m.joint(n).qposadr[0] for n in C.ARM_JOINTS])
        self._arm_dof = np.array([m.joint(n).dofadr[0] for n in C.ARM_JOINTS])
        self._arm_act = np.array([m.actuator(n).id for n in C.ARM_JOINTS])
        self._grip_act = m.actuator(C.GRIPPER_ACTUATOR).id
        self._finger_qpos = m.joint(C.FINGER_JOINTS[0]).qposadr[0]
        self._finger_dof = m.joint(C.FINGER_JOINTS[0]).dofadr[0]
        self._ranges = np.array([m.jnt_range[m.joint(n).id] for n in C.ARM_JOINTS])
        # Position actuators damp velocity (kv); feeding kv/kp * qd forward cancels the lag.
        kp = m.actuator_gainprm[self._arm_act, 0]
        kv = -m.actuator_biasprm[self._arm_act, 2]
        self._ff = np.where(kp > 0, kv / kp, 0.0)
        self._pad_geoms = {m.geom(n).id for n in ("right_pad", "left_pad")}
        self._robot_bodies = set(range(m.body("base_link").id, m.body("left_finger").id + 1))
        self._object_bodies = {m.body(n).id: n for n in scene.object_names}
        return scene

    def _reset_table(self, kind: str, seed: int, include: tuple[str, ...]) -> dict:
        arrangement = sample(self.household.instances, kind, seed, include)
        self._clock_base += self.scene.data.time  # the robot clock never runs backwards
        self._settle_until = 0.0
        lay(self.scene, arrangement)
        # The camera's noise follows from the table too: the same reset shows the same
        # frames whatever was rendered before (a benchmark's failure can be replayed alone).
        self._rng = np.random.default_rng([self.cfg.seed & 0xFFFFFFFF, zlib.crc32(kind.encode()),
                                           seed & 0xFFFFFFFF])  # fmt: skip
        self._hold_current()
        problems = check_settled(self.scene, arrangement)
        if problems:
            log.warning("arrangement %s/%d: %s", kind, seed, "; ".join(problems))
        return {"kind": kind, "seed": seed, "objects": arrangement.names, "problems": problems}

    # -- zenoh -------------------------------------------------------------------------------
    def run(self, ready: Callable[[], None] | None = None) -> None:
        import zenoh

        conf = zenoh.Config.from_json5(
            json.dumps(P.zenoh_config(listen=self.cfg.listen, connect=self.cfg.connect))
        )
        self._running.set()
        with zenoh.open(conf) as session:
            k = self.keys
            immediate = {
                k.description: lambda q: _reply_json(q, P.ok(description=self._description)),
                k.state: self._on_state_query,
                k.stop: self._on_stop,
            }
            queued = {
                k.camera: "camera",
                k.trajectory: "trajectory",
                k.gripper: "gripper",
                k.sim_objects: "objects",
                k.sim_place: "place",
                k.sim_reset: "reset",
            }
            handles = [
                session.declare_queryable(key, self._guard(fn)) for key, fn in immediate.items()
            ]
            handles += [
                session.declare_queryable(key, self._enqueuer(kind)) for key, kind in queued.items()
            ]
            publisher = session.declare_publisher(k.state, express=True)
            token = session.liveliness().declare_token(k.alive)
            log.info("robot node %r serving on %s", self.cfg.robot, ", ".join(self.cfg.listen))
            if ready is not None:
                ready()
            try:
                self._loop(publisher)
            finally:
                token.undeclare()
                for h in handles:
                    h.undeclare()
                self._encoder.shutdown(wait=True)
                self.scene.close()

    def shutdown(self) -> None:
        self._running.clear()

    def _guard(self, fn: Callable[[Any], None]) -> Callable[[Any], None]:
        def handler(query: Any) -> None:
            try:
                fn(query)
            except BadRequest as exc:
                _reply_error(query, str(exc))
            except Exception as exc:
                log.exception("request on %s failed", query.key_expr)
                _reply_error(query, f"internal error: {exc}")

        return handler

    def _enqueuer(self, kind: str) -> Callable[[Any], None]:
        def handler(query: Any) -> None:
            try:
                body = _parse_body(query)
                unknown = sorted(set(body) - FIELDS[kind])
                if unknown:
                    allowed = ", ".join(sorted(FIELDS[kind])) or "none"
                    raise BadRequest(f"unknown field(s) {unknown} for {kind}; allowed: {allowed}")
            except BadRequest as exc:
                _reply_error(query, str(exc))
                return
            self._requests.put(_Request(kind, query, body))
            self._wake.set()

        return handler

    def _on_state_query(self, query: Any) -> None:
        with self._state_lock:
            state = dict(self._state)
        _reply_json(query, P.ok(state=state))

    def _on_stop(self, query: Any) -> None:
        self._stop_now.set()
        self._wake.set()
        _reply_json(query, P.ok(stopped=True))

    # -- the sim thread ----------------------------------------------------------------------
    def _loop(self, publisher: Any) -> None:
        period = 1.0 / self.cfg.state_hz
        next_pub = 0.0
        wall0, sim0 = time.monotonic(), self.scene.data.time
        while self._running.is_set():
            self._drain_requests()
            if self._stop_now.is_set():
                self._stop_now.clear()
                self._halt("stopped by request")
            busy = (
                self._motion is not None
                or self._gripper is not None
                or self.scene.data.time < self._settle_until
            )
            if busy or not self.cfg.fast:
                self._advance(STEP_CHUNK)
            now = time.monotonic()
            if now >= next_pub:
                self._publish(publisher)
                next_pub = now + period
            if not self.cfg.fast:
                # Real time: let the wall clock catch up with the sim clock.
                lag = (self.scene.data.time - sim0) - (time.monotonic() - wall0)
                if lag > 0:
                    time.sleep(lag)
                elif lag < -0.5:  # fell behind (slow machine): do not try to catch up
                    wall0, sim0 = time.monotonic(), self.scene.data.time
            elif not busy:
                self._wake.wait(timeout=min(period, 0.02))
                self._wake.clear()

    def _drain_requests(self) -> None:
        while True:
            try:
                req = self._requests.get_nowait()
            except queue.Empty:
                return
            try:
                self._handle(req)
            except BadRequest as exc:
                _finish(req.query, P.error(str(exc)))
            except Exception as exc:
                log.exception("%s request failed", req.kind)
                _finish(req.query, P.error(f"internal error in {req.kind}: {exc}"))

    def _handle(self, req: _Request) -> None:
        if req.kind == "camera":
            frame = self.scene.render(self._rng)
            self._encoder.submit(self._reply_camera, req.query, frame)
        elif req.kind == "trajectory":
            self._start_trajectory(req)
        elif req.kind == "gripper":
            self._start_gripper(req)
        elif req.kind == "objects":
            _finish(req.query, P.ok(objects=self._objects(bool(req.body.get("boxes", False)))))
        elif req.kind == "place":
            self._answer(req.query, P.ok(**self._place(req.body)))
        elif req.kind == "reset":
            self._answer(req.query, P.ok(**self._reset(req.body)))
        else:  # pragma: no cover - the enqueuers only make the kinds above
            raise BadRequest(f"unknown request {req.kind}")

    def _reply_camera(self, query: Any, frame: P.RGBDFrame) -> None:
        try:
            rgb, depth, meta = P.encode_frame(frame)
            meta |= {"ok": True, "rgb_bytes": len(rgb), "depth_bytes": len(depth)}
            query.reply(
                query.key_expr, rgb + depth, encoding="application/octet-stream",
                attachment=json.dumps(meta).encode(),
            )  # fmt: skip
        except Exception as exc:  # noqa: BLE001 - the client may have gone; never kill the node
            log.debug("camera reply failed: %s", exc)
        finally:
            query.drop()

    # -- physics -----------------------------------------------------------------------------
    def _arm_q(self) -> np.ndarray:
        return self.scene.data.qpos[self._arm_qpos].copy()

    def _hold_current(self) -> None:
        """Command the arm to stay where it is."""
        self.scene.data.ctrl[self._arm_act] = self._arm_q()

    def _halt(self, reason: str) -> None:
        self._hold_current()
        self._settle_until = self.scene.data.time + HALT_SETTLE  # let the arm brake to rest
        if self._motion is not None:
            m, self._motion = self._motion, None
            self._answer(m.query, P.error(reason, q=self._arm_q().tolist()))
        if self._gripper is not None:
            slide = float(self.scene.data.qpos[self._finger_qpos])
            self.scene.data.ctrl[self._grip_act] = slide
            g, self._gripper = self._gripper, None
            self._answer(g.query, P.error(reason, **self._gripper_status()))

    def _advance(self, seconds: float) -> None:
        d = self.scene.data
        steps = max(1, round(seconds / self.scene.model.opt.timestep))
        for _ in range(steps):
            if self._motion is not None:
                self._track(self._motion)
            mujoco.mj_step(self.scene.model, d)
            if self._motion is not None:
                ref = self._motion.q_ref if self._motion.q_ref is not None else self._arm_q()
                err = float(np.abs(self._arm_q() - ref).max())
                self._motion.max_error = max(self._motion.max_error, err)
                speed = np.abs(d.qvel[self._arm_dof])
                np.maximum(self._motion.max_speed, speed, out=self._motion.max_speed)
                if err > TRACKING_FAULT:
                    self._halt(
                        f"motion fault: the arm is {err:.2f} rad off its trajectory "
                        "(blocked or in collision); stopped"
                    )
        if self._motion is not None and d.time - self._motion.start_time >= (
            self._motion.times[-1] + SETTLE_AFTER_TRAJECTORY
        ):
            m = self._motion
            self._motion = None
            self.scene.data.ctrl[self._arm_act] = m.positions[-1]
            self._answer(
                m.query,
                P.ok(q=self._arm_q().tolist(), max_tracking_error=round(m.max_error, 5),
                     max_speed=m.max_speed.round(4).tolist(), duration=float(m.times[-1])),
            )  # fmt: skip
        if self._gripper is not None:
            self._check_gripper(self._gripper)

    def _track(self, m: _Motion) -> None:
        t = self.scene.data.time - m.start_time
        i = int(np.searchsorted(m.times, t, side="right")) - 1
        if i >= len(m.times) - 1:
            q, qd = m.positions[-1], np.zeros(6)
        else:
            i = max(i, 0)
            a = (t - m.times[i]) / (m.times[i + 1] - m.times[i])
            q = m.positions[i] + a * (m.positions[i + 1] - m.positions[i])
            qd = m.velocities[i] + a * (m.velocities[i + 1] - m.velocities[i])
        m.q_ref = q
        self.scene.data.ctrl[self._arm_act] = q + self._ff * qd

    def _start_trajectory(self, req: _Request) -> None:
        if self._motion is not None:
            raise BadRequest("the arm is already executing a trajectory; stop it first")
        try:
            traj = P.JointTrajectory.from_dict(req.body)
        except (KeyError, TypeError, ValueError) as exc:
            raise BadRequest(f"malformed trajectory: {exc}") from None
        pos, vel = np.asarray(traj.positions), np.asarray(traj.velocities)
        lo, hi = self._ranges[:, 0], self._ranges[:, 1]
        if np.any(pos < lo - 1e-6) or np.any(pos > hi + 1e-6):
            j = int(np.argmax(np.any((pos < lo - 1e-6) | (pos > hi + 1e-6), axis=0)))
            raise BadRequest(f"trajectory leaves the range of {C.ARM_JOINTS[j]}")
        vmax = np.asarray(VELOCITY_LIMITS) * VELOCITY_TOLERANCE
        if np.any(np.abs(vel) > vmax):
            j = int(np.argmax(np.any(np.abs(vel) > vmax, axis=0)))
            raise BadRequest(f"trajectory exceeds the velocity limit of {C.ARM_JOINTS[j]}")
        off = float(np.abs(pos[0] - self._arm_q()).max())
        if off > TRAJECTORY_START_TOLERANCE:
            raise BadRequest(
                f"trajectory starts {off:.3f} rad away from the arm's current position; "
                "plan from the latest robot/state"
            )
        self._motion = _Motion(
            req.query, np.asarray(traj.times), pos, vel, start_time=self.scene.data.time
        )

    def _start_gripper(self, req: _Request) -> None:
        command = req.body.get("command")
        if command not in P.GRIPPER_COMMANDS:
            raise BadRequest(f"gripper command must be one of {', '.join(P.GRIPPER_COMMANDS)}")
        if self._gripper is not None:
            raise BadRequest("the gripper is already moving")
        if command == "open":
            q = G.Q_OPEN
        elif command == "close":
            q = G.Q_CLOSED
        else:
            try:
                q = float(req.body["q"])
            except (KeyError, TypeError, ValueError):
                raise BadRequest("gripper 'move' needs a number 'q' [rad]") from None
            if not math.isfinite(q) or not G.Q_OPEN <= q <= G.Q_CLOSED:
                raise BadRequest(f"gripper q must be within [{G.Q_OPEN}, {G.Q_CLOSED}] rad")
        slide = G.slide_from_q(q)
        self.scene.data.ctrl[self._grip_act] = slide
        self._gripper = _GripperAction(req.query, slide, self.scene.data.time)

    def _check_gripper(self, g: _GripperAction) -> None:
        d = self.scene.data
        speed = abs(float(d.qvel[self._finger_dof]))
        if speed < GRIPPER_STILL:
            g.still_since = g.still_since if g.still_since is not None else d.time
        else:
            g.still_since = None
        done = g.still_since is not None and d.time - g.still_since > 0.1
        if done or d.time - g.start_time > GRIPPER_TIMEOUT:
            self._gripper = None
            self._answer(g.query, P.ok(**self._gripper_status()))

    def _gripper_status(self) -> dict:
        slide = float(self.scene.data.qpos[self._finger_qpos])
        return {
            "q": G.q_from_slide(slide),
            "gap": G.MAX_GAP - 2 * slide,
            "holding": self._held_object() is not None,
        }

    def _held_object(self) -> str | None:
        """The object both pads touch, if the fingers are not closed on nothing."""
        m, d = self.scene.model, self.scene.data
        slide = float(d.qpos[self._finger_qpos])
        if G.MAX_GAP - 2 * slide < 0.003:
            return None
        touching: dict[int, set[int]] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            for pad, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if pad in self._pad_geoms:
                    body = int(m.geom_bodyid[other])
                    if body in self._object_bodies:
                        touching.setdefault(body, set()).add(int(pad))
        for body, pads in touching.items():
            if len(pads) == 2:
                return self._object_bodies[body]
        return None

    def _answer(self, query: Any, payload: dict) -> None:
        """Reply to a request that changed the robot or the table, with the state brought up
        to date first: a client that asks for the state on the answer must not get one from
        before it (in fast mode the published state can be many sim steps old)."""
        self._snapshot()
        _finish(query, payload)

    def _publish(self, publisher: Any) -> None:
        state = self._snapshot()
        try:
            publisher.put(json.dumps(state), encoding="application/json")
        except Exception as exc:  # noqa: BLE001 - a closing session must not crash the loop
            log.debug("state publish failed: %s", exc)

    def _snapshot(self) -> dict:
        """The robot's state now, kept for state queries (and returned)."""
        d = self.scene.data
        slide = float(d.qpos[self._finger_qpos])
        tcp = d.site(C.TCP_SITE)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, tcp.xmat)
        state = P.RobotState(
            q=tuple(self._arm_q().tolist()),
            qd=tuple(d.qvel[self._arm_dof].tolist()),
            gripper_q=G.q_from_slide(slide),
            gripper_gap=G.MAX_GAP - 2 * slide,
            tcp_pos=(float(tcp.xpos[0]), float(tcp.xpos[1]), float(tcp.xpos[2])),
            tcp_quat=(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
            moving=self._motion is not None,
            holding=self._held_object() is not None,
            time=self._clock_base + float(d.time),
        ).to_dict()
        with self._state_lock:
            self._state = state
        return state

    # -- sim-only services -------------------------------------------------------------------
    def _objects(self, with_boxes: bool) -> list[dict]:
        on_table = set(self.scene.on_table())
        held = self._held_object()
        boxes = self.scene.truth_boxes() if with_boxes else {}
        out = []
        for name in self.scene.object_names:
            pos, quat = self.scene.object_pose(name)
            inst = self.household.instance(name)
            item = {
                "name": name,
                "category": inst.category,
                "noun": inst.noun,
                "colour": inst.colour,
                "pos": pos.tolist(),
                "quat": quat.tolist(),
                "on_table": name in on_table,
                "held": name == held,
            }
            if with_boxes and name in boxes:
                item["box"] = list(boxes[name])
            out.append(item)
        return out

    def _place(self, body: dict) -> dict:
        name = body.get("name")
        if not isinstance(name, str) or name not in self.scene.instances:
            raise BadRequest(self.household.unknown_instance_message(str(name)))
        if body.get("remove"):
            self.scene.park(name)
        else:
            if "spot" in body:
                spots = {"show": C.SHOW_SPOT, "handover": C.HANDOVER_SPOT[:2]}
                if body["spot"] not in spots:
                    raise BadRequest(f"unknown spot {body['spot']!r}; use 'show' or 'handover'")
                x, y = spots[body["spot"]]
                yaw = float(body.get("yaw", 0.0))
            else:
                try:
                    x, y, yaw = (float(v) for v in body["pose"])
                except (KeyError, TypeError, ValueError):
                    raise BadRequest(
                        "place needs 'spot' or 'pose': [x, y, yaw] (m, m, rad)"
                    ) from None
            (x0, x1), (y0, y1) = C.TABLE_X_RANGE, C.TABLE_Y_RANGE
            if not (x0 < x < x1 and y0 < y < y1) or not math.isfinite(yaw):
                raise BadRequest(f"pose ({x:.2f}, {y:.2f}) is not on the table")
            # Whatever stands there, or so close that the object would land on it, is moved
            # aside to storage first.
            for other in self.crowding(name, x, y, yaw):
                self.scene.park(other)
            self.scene.set_object_pose(
                name, (x, y, 0.003), (math.cos(yaw / 2), 0, 0, math.sin(yaw / 2))
            )
        mujoco.mj_forward(self.scene.model, self.scene.data)
        self._advance(PLACE_SETTLE)
        pos, _ = self.scene.object_pose(name)
        return {"name": name, "pos": pos.tolist(), "on_table": name in self.scene.on_table()}

    def crowding(self, name: str, x: float, y: float, yaw: float) -> list[str]:
        """Objects on the table whose footprint comes within PLACE_GAP of `name`'s footprint
        put at (x, y, yaw). A centre distance is not enough: a long glasses case whose centre
        is 8 cm away can reach under the show spot and tip a bottle put there."""
        mine = placed_footprint(footprint(self.scene.instances[name]), x, y, yaw)
        out = []
        for other in self.scene.on_table():
            if other == name:
                continue
            p, q = self.scene.object_pose(other)
            theirs = placed_footprint(
                footprint(self.scene.instances[other]), p[0], p[1], quat_yaw(q)
            )
            if not separated(mine, theirs, PLACE_GAP):
                out.append(other)
        return out

    def _reset(self, body: dict) -> dict:
        if self._motion is not None:
            self._halt("table reset")
        kind = body.get("kind", "heterogeneous")
        if kind not in KINDS:
            raise BadRequest(f"unknown arrangement kind {kind!r}; use one of {', '.join(KINDS)}")
        try:
            seed = int(body.get("seed", 0))
        except (TypeError, ValueError, OverflowError):  # OverflowError: 1e400
            seed = -1
        if not 0 <= seed < 2**63:  # numpy's seeds are not negative
            raise BadRequest("seed must be a whole number, 0 or more (under 2**63)")
        include = body.get("include", [])
        if not isinstance(include, list) or not all(isinstance(n, str) for n in include):
            raise BadRequest("include must be a list of instance names")
        for n in include:
            if n not in self.scene.instances:
                raise BadRequest(self.household.unknown_instance_message(n))
        household = body.get("household")
        if household is not None and household != self.household.name:
            try:
                self.household = load_household(str(household))
            except ValueError as exc:
                raise BadRequest(str(exc)) from None
            self.scene.close()
            self.scene = self._make_scene(self.household)
        try:
            return self._reset_table(kind, seed, tuple(include))
        except RuntimeError as exc:
            raise BadRequest(str(exc)) from None


PARENT_POLL_S = 0.5  # [s] how often a started node checks that its parent lives


def serve(cfg: NodeConfig, ready_file: str | None = None, parent_pid: int | None = None) -> None:
    """Run a node until SIGINT / SIGTERM. `ready_file` is written once it is serving. With
    `parent_pid`, the node also stops when that process (the agent that started it) is gone,
    even if it was killed with no chance to stop the node."""
    import os
    import signal
    from pathlib import Path

    node = SimNode(cfg)

    def _stop(*_: object) -> None:
        node.shutdown()

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)

    def _watch_parent() -> None:
        while os.getppid() == parent_pid:  # an orphan is re-parented: getppid() changes
            time.sleep(PARENT_POLL_S)
        print("pga sim: the process that started me is gone; stopping", flush=True)
        node.shutdown()

    if parent_pid is not None:
        threading.Thread(target=_watch_parent, name="parent-watch", daemon=True).start()

    def _ready() -> None:
        print(
            f"pga sim: robot {cfg.robot!r} ready on {', '.join(cfg.listen)} "
            f"(household {cfg.household}, {'fast' if cfg.fast else 'real time'})",
            flush=True,
        )
        if ready_file:
            Path(ready_file).write_text("ready\n")

    node.run(ready=_ready)
