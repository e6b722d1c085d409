"""Rotate-and-capture: the paper's robot-object interaction (object-information acquisition).

The robot picks the object a person showed it, holds it up in front of its camera and turns
it through A poses (spins about the tool axis, and tilts), so that the camera sees it from
every side; then it puts the object back where it was. In every view the object is cropped
from depth and the known gripper pose: the camera points that fall inside the object's box,
carried rigidly in the tool frame since the grasp, are the object (no simulation truth).

Views are small wrist moves (joints 5 and 6, the arm's fastest), so capturing A = 10 views
takes seconds, not minutes.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from skills import protocol as P
from skills.grasp import Grasper, ObjectGeometry, PickResult, _tool_rotation
from skills.motion import plan_joint_move

log = logging.getLogger(__name__)

Box = tuple[int, int, int, int]

DEFAULT_VIEWS = 10  # A in the paper
PRESENT_XY = (0.16, 0.15)  # [m] held up beside the arm, close to the camera
PRESENT_MIN_Z = 0.42  # [m] TCP height when presenting ...
PRESENT_CLEARANCE = 0.08  # [m] ... and at least this much under the object's bottom
CROP_MARGIN = 0.012  # [m] the object's box is grown by this much (grasp slip, depth noise)
MIN_CROP_PIXELS = 40  # fewer pixels than this: the view shows too little of the object
SPIN_RANGE = 2.4  # [rad] joint 6 turns within +-this (its limit is 2.59)
TILTS = (0.35, -0.35)  # [rad] joint-5 tilts of the tilted views (towards / away from the camera)

ProgressFn = Callable[[float, str], None]


@dataclass(frozen=True, eq=False)
class View:
    """One captured view: the frame, the object's box in it, and the wrist offsets used."""

    frame: P.RGBDFrame
    box: Box
    spin: float  # [rad] joint-6 offset from the presentation pose
    tilt: float  # [rad] joint-5 offset
    pixels: int  # object pixels found in the crop


@dataclass(frozen=True, eq=False)
class CaptureResult:
    views: tuple[View, ...]
    pick: PickResult
    placed_at: tuple[float, float]  # [m] where the object was put back (its old centre)
    failed_views: int  # views where too little of the object was visible to crop


def view_offsets(n: int) -> list[tuple[float, float]]:
    """(spin, tilt) wrist offsets of `n` views: about two thirds upright spins, the rest tilted."""
    if n < 1:
        raise ValueError("at least one view")
    n_tilted = n // 3
    n_spin = n - n_tilted
    spins = np.linspace(-SPIN_RANGE, SPIN_RANGE, n_spin) if n_spin > 1 else np.zeros(1)
    out = [(float(s), 0.0) for s in spins]
    for i in range(n_tilted):
        out.append((float(spins[(i * 2 + 1) % n_spin] / 2), TILTS[i % 2]))
    return out


class ObjectBox:
    """The object as an oriented box in the tool frame, frozen at the grasp."""

    def __init__(
        self, geom: ObjectGeometry, tcp_pos: np.ndarray, tcp_rot: np.ndarray, table_z: float
    ) -> None:
        c, s = math.cos(geom.yaw), math.sin(geom.yaw)
        axes_world = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # columns
        center_world = np.array([geom.center[0], geom.center[1], table_z + geom.height / 2])
        self.half = np.array([geom.length / 2, geom.width / 2, geom.height / 2]) + CROP_MARGIN
        # Box frame in the tool frame.
        self.rot = tcp_rot.T @ axes_world
        self.center = tcp_rot.T @ (center_world - tcp_pos)

    def contains(self, points_tool: np.ndarray) -> np.ndarray:
        local = (points_tool - self.center) @ self.rot
        return np.all(np.abs(local) <= self.half, axis=1)

    def corners_tool(self) -> np.ndarray:
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return (signs * self.half) @ self.rot.T + self.center


def crop_held_object(
    frame: P.RGBDFrame, tcp_pos: np.ndarray, tcp_rot: np.ndarray, obj: ObjectBox
) -> tuple[Box | None, int]:
    """The box [px] of the held object in `frame`, from depth and the tool pose.

    Pixels whose 3D point lies inside the object's box (carried in the tool frame) are the
    object; the gripper's pads, which sit at the box's sides, are cut by the tight margin.
    """
    valid = frame.depth > 0
    v, u = np.nonzero(valid)
    pts = frame.points_world()
    tool = (pts - tcp_pos) @ tcp_rot
    inside = obj.contains(tool)
    if inside.sum() < MIN_CROP_PIXELS:
        return None, int(inside.sum())
    uu, vv = u[inside], v[inside]
    x1, x2 = np.percentile(uu, [0.5, 99.5])
    y1, y2 = np.percentile(vv, [0.5, 99.5])
    k = frame.intrinsics
    box = (
        int(max(0, math.floor(x1))),
        int(max(0, math.floor(y1))),
        int(min(k.width, math.ceil(x2) + 1)),
        int(min(k.height, math.ceil(y2) + 1)),
    )
    return box, int(inside.sum())


def rotate_and_capture(
    grasper: Grasper,
    points: np.ndarray,
    n_views: int = DEFAULT_VIEWS,
    progress: ProgressFn | None = None,
    should_stop: Callable[[], bool] | None = None,
    on_view: Callable[[View], None] | None = None,
    scene: P.RGBDFrame | None = None,
) -> CaptureResult:
    """Pick the object with world points `points`, show it to the camera in `n_views` poses,
    put it back. `progress(fraction, message)` is called as it goes, `on_view` with each view
    as it is captured, and `should_stop()` is checked between views. `scene`: the frame the
    points came from, so the pick knows the neighbours (`Grasper.pick`)."""
    robot = grasper.robot
    say = progress or (lambda _f, _m: None)
    stop = should_stop or (lambda: False)
    say(0.0, "picking it up")
    pick = grasper.pick(points, scene=scene)
    grasp_rot = pick.plan.rotation
    obj = ObjectBox(pick.geometry, pick.plan.position, grasp_rot, grasper.table_z)
    # Hold it up in the middle of the camera's view, its bottom well above the table.
    drop = pick.plan.position[2] - grasper.table_z  # TCP height above the object's bottom
    z = max(PRESENT_MIN_Z, grasper.table_z + drop + PRESENT_CLEARANCE)
    say(0.1, "holding it up to the camera")
    grasper.move_to(np.array([*PRESENT_XY, z]), grasp_rot if pick.plan.kind == "top" else None,
                    free_yaw=pick.plan.kind == "top")  # fmt: skip
    q_present = np.asarray(robot.state().q, dtype=float)
    lo, hi = grasper.kin.limits.lower, grasper.kin.limits.upper
    views: list[View] = []
    failed = 0
    offsets = view_offsets(n_views)
    for i, (spin, tilt) in enumerate(offsets):
        if stop():
            break
        q = q_present.copy()
        q[4] = float(np.clip(q[4] + tilt, lo[4] + 0.05, hi[4] - 0.05))
        q[5] = float(np.clip(q[5] + spin, lo[5] + 0.05, hi[5] - 0.05))
        robot.execute(plan_joint_move(np.asarray(robot.state().q), q, grasper.kin.limits))
        state = robot.state()
        frame = robot.camera()
        box, pixels = crop_held_object(frame, np.asarray(state.tcp_pos), _tool_rotation(state), obj)
        if box is None:
            failed += 1
            log.info("view %d: only %d object pixels, skipped", i, pixels)
        else:
            views.append(View(frame, box, spin, tilt, pixels))
            if on_view is not None:
                on_view(views[-1])
        say(0.15 + 0.7 * (i + 1) / len(offsets), f"view {i + 1} of {len(offsets)}")
    say(0.9, "putting it back")
    robot.execute(plan_joint_move(np.asarray(robot.state().q), q_present, grasper.kin.limits))
    grasper.put_down(pick)
    grasper.go_home()
    say(1.0, f"captured {len(views)} views")
    return CaptureResult(tuple(views), pick, pick.geometry.center, failed)
