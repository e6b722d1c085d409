"""Grasping from an object's 3D points: plan a grasp, pick, verify, put back or hand over.

The object is known only from its points in one RGB-D frame (`skills.proposals`): no sim
truth. From the points: the footprint's principal axes (PCA in the table plane), the extents
along them and the height give grasp candidates — top-down grasps across the narrow side, at
the centre and shifted along the object, turned a little, opened wide or snug — each sized by
the object's own points in the pads' lane and checked against the neighbours' points in the
fingers' path. The clear ones are tried best first through IK (mink) and time-optimal motion
(ruckig). The arm must arrive at the grasp (fingers blocked on the way: no closing), and a
pick is verified twice — the gripper must report something between its pads, and after the
lift the depth camera must no longer see the object standing where it was. A retry looks
again (the first try may have pushed the object) and takes a genuinely different grasp.
Where every grasp within reach has a neighbour in the fingers' way, the neighbour is first
put down on a free place of the table (`Grasper.clear_the_way`, `free_spots`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from skills import protocol as P
from skills.errors import PgaError
from skills.kinematics import ArmKinematics, IKConfig, UnreachableError, top_down_rotation
from skills.motion import plan_cartesian, plan_joint_move, plan_joint_path, plan_pose_move
from skills.robot import GripperResult, MotionStopped, RobotClient

log = logging.getLogger(__name__)

MAX_GRIP_WIDTH = 0.100  # [m] widest grasp: 111.6 mm open pads (shared/ref/gen3_lite.md) - margin
MIN_GRIP_WIDTH = 0.004  # [m] narrower than this is nothing (a closed gripper's gap)
PAD_BELOW_TCP = 0.025  # [m] pads reach this far past the TCP (world/assets/gen3_lite.xml)
PAD_ABOVE_TCP = 0.020  # [m] and start this far before it
GRIPPER_BODY = 0.058  # [m] TCP to the gripper body's face: the body must stay above the object
# [m] fingertips stay this far above the table at a grasp: flat objects (4 mm key fobs,
# 9 mm phones) need the pads as low as they go; the arm tracks to well under 1 mm here ...
TABLE_CLEARANCE = 0.0015
IK_TABLE_MARGIN = 0.001  # [m] ... and IK keeps every gripper geom this far from it
GRASP_DEPTH = 0.03  # [m] how far below the object's top the TCP goes (tall objects)
BODY_CLEARANCE = 0.01  # [m] the gripper body stays this far above the object's top
APPROACH = 0.10  # [m] pre-grasp distance above the grasp pose (top grasps)
SIDE_APPROACH = 0.06  # [m] ... and before it (side grasps: the arm cannot fold closer)
SAFE_HEIGHT = 0.30  # [m] TCP height above the table for joint moves over the objects
LIFT = 0.15  # [m] lift after closing; a pick counts when the object rose >= 10 cm
PLACE_DROP = 0.006  # [m] release this far above where the object stood
HANDOVER_HEIGHT = 0.06  # [m] the object's bottom above the handover tray on release
VERIFY_BAND = 0.015  # [m] depth points below LIFT - this over the footprint mean "still there"
VERIFY_LOW = 0.015  # [m] ... and above this: 5 sigma of D435-like noise at 1 m (2.8 mm)
VERIFY_MIN_HEIGHT = 0.02  # [m] flatter objects are verified by the gripper alone
VERIFY_MAX_FRACTION = 0.25  # more of the footprint than this still occupied: not lifted
BLOCKED_TOLERANCE = 0.008  # [m] the TCP this far from the grasp pose: the fingers were blocked
MIN_POINTS = 30  # fewer object points than this is not enough to plan a grasp
TOP_BAND = 0.01  # [m] points this close to an object's top locate its centre
PRESHAPE_MARGIN = 0.024  # [m] the pads open this much wider than the object (12 mm a side)
SNUG_MARGIN = 0.012  # [m] ... or only this much (6 mm a side) to fit between neighbours
PAD_THICKNESS = 0.010  # [m] and are this thick (world/assets/gen3_lite.xml)
PAD_HALF_WIDTH = 0.011  # [m] half their width across the closing direction
# [m] gripper body half sizes (x, y) in the tool frame (x: the closing direction; the MJCF's
# box is 0.033 x 0.045 in the gripper frame, which is turned 90 degrees from the tool frame)
BODY_HALF = (0.045, 0.033)
COLLISION_POINTS = 12  # more neighbour points than this in the fingers' path: a collision
PATH_MARGIN = 0.005  # [m] the fingers' path is widened by this (depth noise, hidden sides)
LANE_MARGIN = 0.005  # [m] the object's points this far beside the pads count for the width
MIN_LANE_POINTS = 15  # fewer of the object's points in the pads' lane: nothing to hold there
LANE_GAP = 0.006  # [m] a gap this wide between the object's points in the lane ends it
HIDDEN_STEP = 0.003  # [m] the lane is followed this finely into what the camera cannot see
HIDDEN_TOLERANCE = 0.01  # [m] a depth this much nearer than a point means it is covered
SHIFT_STEP = 0.02  # [m] grasps shifted along the object by multiples of this ...
MAX_SHIFT = 0.06  # [m] ... up to this ...
MAX_SHIFT_FRACTION = 0.3  # ... and this fraction of its length (the centre of mass)
YAW_OFFSETS = (0.0, 0.26, -0.26, 0.52, -0.52)  # [rad] grasps turned from across the object
BLOCKED_COST = 100.0  # a grasp costs at least this when a neighbour is in the fingers' way
RAISE_CLEARANCE = 0.005  # [m] pads raised over a lower neighbour clear its top by this ...
MIN_RAISED_HOLD = 0.01  # [m] ... where they still cover this much of the object's side
RAISED_COST = 5.0  # such a grasp comes after every one that is clear at its usual height
CLEAR_GAP = 0.025  # [m] a neighbour moved out of the way lands this far from anything seen
CLEAR_AWAY = 0.12  # [m] ... and this far from the object it was in the way of
CLEAR_STEP = 0.02  # [m] grid of the places looked at for it
CLEAR_KEEP_OUT = 0.12  # [m] ... which keep this far from the show spot and the handover tray
MAX_CLEAR_SPOTS = 4  # places tried (reach) before the neighbour is left where it is
MAX_CLEARINGS = 3  # neighbours moved out of the way per pick, theirs included ...
MAX_CLEAR_DEPTH = 1  # ... where a neighbour's own pick may first move one of its neighbours
FREE_CELL = 0.01  # [m] the table is looked at in cells this size for free places ...
FREE_MIN_POINTS = 5  # ... seen when they hold this many points ...
FREE_MAX_HEIGHT = 0.003  # [m] ... and bare when the points' mean height is under this
APPROACH_SOLUTIONS = 3  # IK solutions tried for the approach's start (`_approach_start`)
LIFT_INWARD = (0.0, 0.05, 0.10)  # [m] the lift leans this far towards the arm if it must
MAX_IK_CHECKS = 8  # candidates checked for reach per attempt, best first
RELOCATE_RADIUS = 0.04  # [m] after a failed try, the object is looked for this far around
SAME_PLACE = 0.012  # [m] grasps closer than this (and SAME_YAW) are the same grasp
SAME_YAW = 0.3  # [rad] (15 degrees turns the pads but 1 cm: the same place)
# Published pad gap [m] at right_finger_bottom_joint q [rad] (shared/ref/gen3_lite.md).
_GAP_Q = np.array([0.0, 0.106, 0.212, 0.319, 0.425, 0.531, 0.637, 0.744, 0.78])
_GAP_M = np.array([111.6, 100.6, 89.0, 76.6, 64.1, 51.7, 34.2, 9.0, 0.0]) / 1000.0


class GraspError(PgaError):
    """A pick failed; `reason` is a short machine-readable cause, the message says more."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


@dataclass(frozen=True)
class ObjectGeometry:
    """What the points say about an object standing on the table (world frame)."""

    center: tuple[float, float]  # [m] footprint centre (x, y)
    yaw: float  # [rad] direction of the footprint's major axis
    length: float  # [m] extent along the major axis
    width: float  # [m] extent along the minor axis
    height: float  # [m] top above the table
    footprint: np.ndarray = field(repr=False)  # (N, 2) points of the footprint [m]
    # (N, 3) the object's points above the table [m] (world frame)
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)

    @classmethod
    def from_points(cls, points: np.ndarray, table_z: float = 0.0) -> ObjectGeometry:
        pts = np.asarray(points, dtype=float)
        pts = pts[np.isfinite(pts).all(axis=1)]
        pts = pts[pts[:, 2] > table_z + 0.003]
        if len(pts) < MIN_POINTS:
            raise GraspError(
                "no_points", f"only {len(pts)} points on the object: cannot plan a grasp"
            )
        xy = pts[:, :2]
        mean = xy.mean(axis=0)
        cov = np.cov((xy - mean).T)
        evals, evecs = np.linalg.eigh(cov)
        major = evecs[:, int(np.argmax(evals))]
        minor = np.array([-major[1], major[0]])
        along, across = (xy - mean) @ major, (xy - mean) @ minor
        # Robust extents (the 2nd-98th percentile) and the box centre, not the point mean:
        # the camera sees one side of an object, so the mean is biased towards it.
        a0, a1 = np.percentile(along, [2, 98])
        c0, c1 = np.percentile(across, [2, 98])
        height = float(np.percentile(pts[:, 2], 98) - table_z)
        # The centre comes from the top: seen from above it is whole, while the side the
        # camera sees biases the cloud towards the camera.
        top = pts[:, 2] >= table_z + height - max(TOP_BAND, 0.3 * height)
        if top.sum() >= MIN_POINTS // 2 and height > TOP_BAND:
            ta = np.percentile(along[top], [2, 98])
            tc = np.percentile(across[top], [2, 98])
            center = mean + major * ta.mean() + minor * tc.mean()
        else:
            center = mean + major * (a0 + a1) / 2 + minor * (c0 + c1) / 2
        return cls(
            center=(float(center[0]), float(center[1])),
            yaw=float(math.atan2(major[1], major[0])),
            length=float(a1 - a0),
            width=float(c1 - c0),
            height=height,
            footprint=xy,
            points=pts,
        )


@dataclass(frozen=True)
class GraspPlan:
    """One grasp: the TCP pose at closing, and how to get there."""

    kind: str  # "top" (tool down) or "side" (tool horizontal)
    position: np.ndarray  # [m] TCP at the grasp
    rotation: np.ndarray  # (3, 3) tool frame at the grasp
    approach: np.ndarray  # unit vector the TCP travels along to reach the grasp
    width: float  # [m] object width between the pads
    lift_height: float  # [m] height of the object's bottom above the table, in the grasp
    approach_distance: float = 0.10  # [m] pre-grasp distance before the grasp pose
    margin: float = PRESHAPE_MARGIN  # [m] the pads open this much wider than `width`
    cost: float = 0.0  # lower is better: off-centre, turned, snug, in a neighbour's way

    @property
    def opening(self) -> float:
        """[m] the pre-shaped gap between the pads on the way down."""
        return min(self.width + self.margin, _GAP_M[0])

    @property
    def pregrasp(self) -> np.ndarray:
        return self.position - self.approach * self.approach_distance


def grasp_tcp_height(geom: ObjectGeometry, table_z: float = 0.0) -> float:
    """TCP height [m] of a top-down grasp on `geom`.

    `GRASP_DEPTH` below the top on tall objects, the gripper body `BODY_CLEARANCE` above it,
    and never lower than the fingertips' `TABLE_CLEARANCE` above the table: flat objects are
    held by their lowest millimetres. (Deeper grasps on tall objects were tried: the body
    then lands on bottle caps the camera sees too few points of.)
    """
    tcp_z = max(
        table_z + TABLE_CLEARANCE + PAD_BELOW_TCP,  # fingertips above the table
        table_z + geom.height - GRASP_DEPTH,  # deep enough on tall objects
        table_z + geom.height - GRIPPER_BODY + BODY_CLEARANCE,  # the body above the top
    )
    return min(tcp_z, table_z + geom.height - 0.004 + PAD_BELOW_TCP)


def _top_grasp(
    geom: ObjectGeometry,
    center: np.ndarray,
    yaw: float,
    tcp_z: float,
    margin: float,
    table_z: float,
    unseen: Callable[[np.ndarray], np.ndarray] | None = None,
) -> GraspPlan | None:
    """A top grasp closing along `yaw` about `center`, sized by the object's points in the
    pads' lane; None where the lane holds too little of the object or it is too wide.

    `unseen` (world points -> which of them the camera cannot see, and no neighbour stands
    at): where the lane runs on into such space — a taller neighbour in front hides part of
    the object — the object may go on there, and the grasp is sized as if it did."""
    close = np.array([math.cos(yaw), math.sin(yaw)])
    lane = np.array([-close[1], close[0]])
    pts = geom.points
    if len(pts) == 0:  # no points kept (built by hand): the footprint extents
        width = geom.width if abs(math.sin(yaw - geom.yaw)) > 0.7 else geom.length
        offset = 0.0
    else:
        pad_bottom = tcp_z - PAD_BELOW_TCP
        rel = pts[:, :2] - center
        a, b = rel @ close, rel @ lane
        sel = (np.abs(b) <= PAD_HALF_WIDTH + LANE_MARGIN) & (pts[:, 2] > pad_bottom + 0.001)
        if sel.sum() < MIN_LANE_POINTS:
            return None
        lo, hi = lane_extent(a[sel])
        if unseen is not None:
            z = table_z + max(geom.height - 0.004, 0.004)  # just under the object's top
            lo, hi = _into_hidden(center, close, lo, hi, z, unseen)
        width, offset = hi - lo, (hi + lo) / 2
    if not MIN_GRIP_WIDTH <= width <= MAX_GRIP_WIDTH:
        return None
    at = center + close * offset
    return GraspPlan(
        "top",
        np.array([at[0], at[1], tcp_z]),
        top_down_rotation(_wrap(yaw)),
        np.array([0.0, 0.0, -1.0]),
        width,
        0.0,
        margin=min(margin, max(_GAP_M[0] - width, 0.0)),
    )


def _raised(
    plan: GraspPlan,
    at: tuple[np.ndarray, float],
    geom: ObjectGeometry,
    obstacles: np.ndarray,
    table_z: float,
    margin: float,
    unseen: Callable[[np.ndarray], np.ndarray] | None,
) -> GraspPlan | None:
    """`plan` (laid out `at` a centre and yaw) with the pads lifted over the neighbours in
    their path, as a person takes a glasses case by its upper edge when a book lies against
    it; None where that leaves less than `MIN_RAISED_HOLD` of the object between the pads, or
    something is still in the way (a taller neighbour, the object's own points, the gripper
    body on something)."""
    if len(obstacles) == 0:
        return None
    path = _under_pads(plan, (obstacles - plan.position) @ plan.rotation)
    if np.count_nonzero(path) <= COLLISION_POINTS:  # not the pads: the body, or the object
        return None
    pad_bottom = float(np.percentile(obstacles[path, 2], 98)) + RAISE_CLEARANCE
    pad_bottom = max(pad_bottom, plan.position[2] - PAD_BELOW_TCP)
    if table_z + geom.height - pad_bottom < MIN_RAISED_HOLD:
        return None
    center, yaw = at  # where `plan` was laid out from (`_top_grasp`)
    raised = _top_grasp(geom, center, yaw, pad_bottom + PAD_BELOW_TCP, margin, table_z, unseen)
    if raised is None:
        return None
    hits = finger_collisions(raised, obstacles) + finger_collisions(raised, geom.points)
    return raised if hits <= COLLISION_POINTS else None


def lane_extent(along: np.ndarray) -> tuple[float, float]:
    """The extent [m] of the object's points along the closing direction, in the pads' lane.

    From the median outwards for as long as the points are contiguous (no gap wider than
    `LANE_GAP`): an edge a neighbour half hides in front of the camera keeps its few points,
    where a percentile would cut them and the pads would land on the object's edge.
    """
    a = np.sort(np.asarray(along, dtype=float))
    mid = len(a) // 2
    gaps = np.flatnonzero(np.diff(a) > LANE_GAP)  # a gap between a[i] and a[i + 1]
    below, above = gaps[gaps < mid], gaps[gaps >= mid]
    lo = a[below[-1] + 1] if len(below) else a[0]
    hi = a[above[0]] if len(above) else a[-1]
    return float(lo), float(hi)


def _into_hidden(
    center: np.ndarray,
    close: np.ndarray,
    lo: float,
    hi: float,
    z: float,
    unseen: Callable[[np.ndarray], np.ndarray],
) -> tuple[float, float]:
    """The lane's ends [lo, hi] moved on, each for as long as what lies beyond is unseen."""
    steps = np.arange(1, int(MAX_GRIP_WIDTH / HIDDEN_STEP) + 1) * HIDDEN_STEP
    ends = []
    for edge, side in ((lo, -1.0), (hi, 1.0)):
        along = edge + side * steps
        pts = np.column_stack([center + np.outer(along, close), np.full(len(along), z)])
        hid = unseen(pts)
        n = len(hid) if hid.all() else int(np.argmin(hid))  # leading unseen steps
        ends.append(edge + side * n * HIDDEN_STEP)
    return ends[0], ends[1]


def unseen_by(
    frame: P.RGBDFrame, obstacles: np.ndarray | None = None
) -> Callable[[np.ndarray], np.ndarray]:
    """World points -> which of them `frame`'s camera cannot see (something nearer covers
    them, or no reading) and no neighbour in `obstacles` stands at (within 6 mm, seen from
    above: a neighbour's own points are in the way, not the object)."""
    from scipy.spatial import cKDTree

    rot, t = frame.T_world_camera[:3, :3], frame.T_world_camera[:3, 3]
    k = frame.intrinsics
    obst = np.zeros((0, 3)) if obstacles is None else np.asarray(obstacles, dtype=float)
    tree = cKDTree(obst[:, :2]) if len(obst) else None

    def unseen(points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        cam = (points - t) @ rot
        z = cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.round(cam[:, 0] * k.fx / z + k.cx)
            v = np.round(cam[:, 1] * k.fy / z + k.cy)
        inside = (z > 0) & (u >= 0) & (u < k.width) & (v >= 0) & (v < k.height)
        out = np.zeros(len(points), dtype=bool)  # outside the image: not evidence
        d = frame.depth[v[inside].astype(int), u[inside].astype(int)]
        out[inside] = (d <= 0) | (d < z[inside] - HIDDEN_TOLERANCE)
        if tree is not None and out.any():
            idx = np.flatnonzero(out)
            dist, _ = tree.query(points[idx, :2])
            out[idx[dist < 0.006]] = False
        return out

    return unseen


def grasp_candidates(
    geom: ObjectGeometry,
    table_z: float = 0.0,
    obstacles: np.ndarray | None = None,
    unseen: Callable[[np.ndarray], np.ndarray] | None = None,
) -> list[GraspPlan]:
    """Grasps in the order to try them: clear of the neighbours' points (`obstacles`, world
    frame) first, then top-down across the narrow side at the centre, then shifted along the
    object, turned, snug, across the long side; side grasps last. `unseen`: see `_top_grasp`
    (`unseen_by(frame, obstacles)`).

    Each top grasp comes twice, turned by half a turn (the same pads, another wrist pose).
    """
    plans: list[GraspPlan] = []
    cx, cy = geom.center
    c = np.array([cx, cy])
    tcp_z = grasp_tcp_height(geom, table_z)
    major = np.array([math.cos(geom.yaw), math.sin(geom.yaw)])
    minor = np.array([-major[1], major[0]])
    reach = min(MAX_SHIFT, MAX_SHIFT_FRACTION * geom.length)
    n_shift = int(reach / SHIFT_STEP + 1e-9)
    shifts = [0.0] + [k * SHIFT_STEP * s for k in range(1, n_shift + 1) for s in (1, -1)]
    obst = _near(obstacles, c, 0.2) if obstacles is not None else np.zeros((0, 3))
    # The pads close along the tool x axis: across the object (the minor axis) first.
    for axis_cost, base, along, shift_list in (
        (0.0, geom.yaw + math.pi / 2, major, shifts),
        (2.0, geom.yaw, minor, [0.0]),
    ):
        for dyaw in YAW_OFFSETS:
            for shift in shift_list:
                for margin, margin_cost in ((PRESHAPE_MARGIN, 0.0), (SNUG_MARGIN, 0.4)):
                    plan = _top_grasp(
                        geom, c + along * shift, base + dyaw, tcp_z, margin, table_z, unseen
                    )
                    if plan is None:
                        continue
                    cost = axis_cost + margin_cost + abs(shift) / SHIFT_STEP * 0.5
                    cost += abs(dyaw) / YAW_OFFSETS[1] * 0.4
                    # The object's own points count too: a pad must not land on it either
                    # (an object wider than its lane says, or two objects seen as one).
                    hits = finger_collisions(plan, obst) + finger_collisions(plan, geom.points)
                    if hits > COLLISION_POINTS:
                        at = (c + along * shift, base + dyaw)
                        raised = _raised(plan, at, geom, obst, table_z, margin, unseen)
                        if raised is not None:  # over what is in the way
                            plan, cost = raised, cost + RAISED_COST
                        else:  # in the way: the least in the way first
                            cost += BLOCKED_COST + hits / 10.0
                    for flip in (0.0, math.pi):
                        yaw = math.atan2(plan.rotation[1, 0], plan.rotation[0, 0]) + flip
                        plans.append(
                            GraspPlan(
                                "top", plan.position, top_down_rotation(_wrap(yaw)),
                                plan.approach, plan.width, 0.0, margin=plan.margin,
                                cost=cost + flip * 1e-3,
                            )
                        )  # fmt: skip
    # Side grasp: from the arm's side, tool horizontal, pads across the object's width seen
    # along the approach; useful for tall objects far out where top-down is out of reach.
    if geom.height > 0.06:
        radial = math.atan2(cy, cx)
        approach = np.array([math.cos(radial), math.sin(radial), 0.0])
        across = abs(geom.width * math.cos(geom.yaw - radial)) + abs(
            geom.length * math.sin(geom.yaw - radial)
        )
        across = min(across, max(geom.width, geom.length))
        if MIN_GRIP_WIDTH <= across <= MAX_GRIP_WIDTH:
            z = table_z + min(geom.height * 0.5, geom.height - 0.02)
            side = GraspPlan(
                "side",
                np.array([cx, cy, z]),
                side_rotation(radial),
                approach,
                across,
                0.0,
                approach_distance=SIDE_APPROACH,
            )
            # After the clear top grasps: from the side the arm needs low elbow poses whose
            # joint paths often come too close to the table (measured on the bottles); but
            # before top grasps that would land on a neighbour.
            clear = finger_collisions(side, obst) <= COLLISION_POINTS
            plans.append(replace(side, cost=50.0 if clear else 1000.0))
    plans.sort(key=lambda p: p.cost)
    return plans


def plan_grasps(
    geom: ObjectGeometry,
    table_z: float = 0.0,
    obstacles: np.ndarray | None = None,
    unseen: Callable[[np.ndarray], np.ndarray] | None = None,
) -> list[GraspPlan]:
    """`grasp_candidates`; where taking the object to go on into what the camera cannot see
    (`unseen`) leaves no grasp at all (every lane wider than the gripper), the grasps of what
    is seen of it."""
    plans = grasp_candidates(geom, table_z, obstacles, unseen)
    if not plans and unseen is not None:
        plans = grasp_candidates(geom, table_z, obstacles)
    return plans


def same_grasp(a: GraspPlan, b: GraspPlan) -> bool:
    """Whether two grasps put the pads in the same place (half a turn apart counts)."""
    if a.kind != b.kind:
        return False
    if float(np.hypot(*(a.position[:2] - b.position[:2]))) > SAME_PLACE:
        return False
    ya = math.atan2(a.rotation[1, 0], a.rotation[0, 0])
    yb = math.atan2(b.rotation[1, 0], b.rotation[0, 0])
    d = abs(_wrap(ya - yb))
    return min(d, math.pi - d) < SAME_YAW


def follow_object(
    plans: list[GraspPlan], old: ObjectGeometry, new: ObjectGeometry
) -> list[GraspPlan]:
    """Grasps planned on `old`, moved with the object to where `new` sees it.

    A failed try often pushes the object a little (a finger blocked on a neighbour); the
    grasp that failed is still the same grasp relative to the object, and the same neighbour
    is still in its way. Where the object turned (more than `SAME_YAW`, as an axis), they say
    nothing about it any more: none is kept.
    """
    turn = abs(_wrap(new.yaw - old.yaw)) % math.pi
    if min(turn, math.pi - turn) > SAME_YAW:
        return []
    d = np.array([new.center[0] - old.center[0], new.center[1] - old.center[1], 0.0])
    return [replace(p, position=p.position + d) for p in plans]


def _near(points: np.ndarray, xy: np.ndarray, radius: float) -> np.ndarray:
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts[np.hypot(pts[:, 0] - xy[0], pts[:, 1] - xy[1]) < radius]


def side_rotation(radial: float) -> np.ndarray:
    """Tool z horizontal along `radial` (away from the base), tool x horizontal, across."""
    z = np.array([math.cos(radial), math.sin(radial), 0.0])
    x = np.array([-math.sin(radial), math.cos(radial), 0.0])
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


def q_for_gap(gap: float) -> float:
    """Gripper joint angle [rad] that opens the pads to `gap` [m] (published curve)."""
    return float(np.interp(np.clip(gap, 0.0, _GAP_M[0]), _GAP_M[::-1], _GAP_Q[::-1]))


def _voxel_keys(points: np.ndarray, voxel: float) -> np.ndarray:
    """One int64 key per point for its voxel (coordinates within +-100 m)."""
    k = np.floor(np.asarray(points) / voxel).astype(np.int64) + (1 << 20)
    return (k[:, 0] << 42) | (k[:, 1] << 21) | k[:, 2]


def obstacle_points(
    frame: P.RGBDFrame, object_points: np.ndarray, table_z: float = 0.0, voxel: float = 0.006
) -> np.ndarray:
    """Points of everything else standing on the table: the frame minus the object's points
    (and their neighbouring voxels)."""
    pts = frame.points_world()
    pts = pts[pts[:, 2] > table_z + 0.01]
    own = np.asarray(object_points, dtype=float)
    shifts = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)])
    grown = (own[:, None, :] + shifts[None, :, :] * voxel).reshape(-1, 3)
    near_own = np.isin(_voxel_keys(pts, voxel), np.unique(_voxel_keys(grown, voxel)))
    return pts[~near_own]


def _under_pads(plan: GraspPlan, local: np.ndarray) -> np.ndarray:
    """Which points (tool frame of a top grasp `plan`) are within the pre-shaped pads'
    footprint seen from above, widened by `PATH_MARGIN`; at any height."""
    inner = plan.opening / 2
    x, y = np.abs(local[:, 0]), np.abs(local[:, 1])
    return (
        (x >= inner - PATH_MARGIN)
        & (x <= inner + PAD_THICKNESS + PATH_MARGIN)
        & (y <= PAD_HALF_WIDTH + PATH_MARGIN)
    )


def finger_collisions(plan: GraspPlan, obstacles: np.ndarray, table_z: float = 0.0) -> int:
    """Obstacle points in the path of the pre-shaped fingers and the gripper body.

    Seen from above (tool frame: z out of the gripper, x the closing direction): a point
    above the pads' bottom within the pads' footprint, or above the gripper body's face within
    its footprint, is in the way — what stands on the table fills the column below what the
    camera sees of it. Footprints are widened by `PATH_MARGIN`; points higher than the arm's
    safe travel height are not on the table.
    """
    if len(obstacles) == 0:
        return 0
    obstacles = np.asarray(obstacles, dtype=float)
    obstacles = obstacles[obstacles[:, 2] < table_z + SAFE_HEIGHT]
    local = (obstacles - plan.position) @ plan.rotation
    x, y, z = local[:, 0], local[:, 1], local[:, 2]
    if plan.kind != "top":  # side grasps: the old box test along the approach
        inner = plan.opening / 2
        pads = (
            (np.abs(x) >= inner - 0.002)
            & (np.abs(x) <= inner + PAD_THICKNESS + 0.003)
            & (np.abs(y) <= PAD_HALF_WIDTH + 0.003)
            & (z >= -(PAD_ABOVE_TCP + APPROACH))
            & (z <= PAD_BELOW_TCP + 0.003)
        )
        return int(np.count_nonzero(pads))
    # Tool z points down: a point's height above the pads' bottom is PAD_BELOW_TCP - z.
    pads = _under_pads(plan, local) & (z <= PAD_BELOW_TCP - 0.003)
    body = (
        (np.abs(x) <= BODY_HALF[0] + PATH_MARGIN)
        & (np.abs(y) <= BODY_HALF[1] + PATH_MARGIN)
        & (z <= -GRIPPER_BODY + 0.003)
    )
    return int(np.count_nonzero(pads | body))


def _alike(a: ObjectGeometry, b: ObjectGeometry) -> bool:
    """Whether two views of an object agree on its size (not a neighbour, not knocked over)."""
    return all(
        abs(x - y) <= 0.015 + 0.25 * max(x, y)
        for x, y in ((a.length, b.length), (a.width, b.width), (a.height, b.height))
    )


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class PickResult:
    plan: GraspPlan
    gripper: GripperResult
    geometry: ObjectGeometry
    attempts: int


ProgressFn = Callable[[str], None]


class Grasper:
    """Picks, places and hands over with a `RobotClient` and the arm's kinematics."""

    def __init__(
        self,
        robot: RobotClient,
        kin: ArmKinematics | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> None:
        """`should_stop`: asked before every motion; once it says yes, no further motion
        starts (MotionStopped "stopped by request"). The robot's own stop halts a motion
        under way, but a stop that lands while the next one is being planned finds the arm
        still, and that next motion would then run."""
        self.robot = robot
        self.should_stop = should_stop or (lambda: False)
        self.kin = kin or ArmKinematics(
            robot.description(), IKConfig(collision_margin=IK_TABLE_MARGIN)
        )
        desc = robot.description()
        self.table_z = float(desc.get("table", {}).get("top_z", 0.0))
        self.handover = tuple(desc["handover_spot"])
        self.home = np.asarray(desc.get("home", self.kin.home), dtype=float)
        self._rng = np.random.default_rng(0)
        self._clearings = 0  # neighbours this pick may still move out of the way (`pick`)

    # -- motion helpers ----------------------------------------------------------------------
    def _guard(self) -> None:
        if self.should_stop():
            raise MotionStopped("stopped by request")

    def _execute(self, trajectory: P.JointTrajectory):
        self._guard()
        return self.robot.execute(trajectory)

    def _open(self) -> GripperResult:
        self._guard()
        return self.robot.open_gripper()

    def _close(self) -> GripperResult:
        self._guard()
        return self.robot.close_gripper()

    def _q(self) -> np.ndarray:
        """The arm's measured joint angles, within the limits: pressed against something at a
        joint limit the physics overshoots it by a few microradians, which the planners
        refuse as a start."""
        lim = self.kin.limits
        return np.clip(np.asarray(self.robot.state().q, dtype=float), lim.lower, lim.upper)

    def move_to(self, position: np.ndarray, rotation: np.ndarray | None, free_yaw: bool = False):
        traj = plan_pose_move(
            self.kin, self._q(), position, rotation, free_yaw=free_yaw, rng=self._rng
        )
        return self._execute(traj)

    def line_to(self, position: np.ndarray, rotation: np.ndarray | None = None):
        traj = plan_cartesian(self.kin, self._q(), position, rotation)
        return self._execute(traj)

    def go_home(self):
        """Back to the home pose, lifting straight up first when the arm is down low."""
        try:
            traj = plan_joint_path(self.kin, self._q(), self.home)
        except UnreachableError:
            tcp = np.asarray(self.robot.state().tcp_pos)
            rot = _tool_rotation(self.robot.state())
            try:
                self.line_to(tcp + np.array([0.0, 0.0, 0.15]), rot)
            except UnreachableError as exc:
                log.info("could not lift before going home: %s", exc)
            traj = plan_joint_path(self.kin, self._q(), self.home)
        return self._execute(traj)

    # -- pick --------------------------------------------------------------------------------
    def pick(
        self,
        points: np.ndarray,
        scene: P.RGBDFrame | None = None,
        verify_frame: Callable[[], P.RGBDFrame] | None = None,
        retries: int = 1,
        progress: ProgressFn | None = None,
        clear_way: bool = True,
    ) -> PickResult:
        """Pick the object whose world points are `points`; lifted and held on return.

        `scene` (the frame the points came from) shows the neighbours: grasps whose fingers
        would hit them are tried last. Tries the best grasp, and on failure `retries` other
        grasps, then raises GraspError with the reason. Before a retry the camera looks again
        (the failed try may have pushed the object, or its neighbours) and the grasp that
        failed is not tried again. `verify_frame` (default: the robot camera) is used to check
        the lift. `clear_way`: when every grasp within reach has a neighbour in the fingers'
        way, that neighbour is first put down elsewhere on the table (`clear_the_way`; up to
        `MAX_CLEARINGS` of them).
        """
        # Every pick starts from the same random state (IK seeds): the same scene gives the
        # same pick, whatever was picked before, so a failure can be replayed. (A neighbour
        # moved out of the way is picked with `_pick`, on the pick's own random state.)
        self._rng = np.random.default_rng(0)
        self._clearings = MAX_CLEARINGS if clear_way else 0
        return self._pick(points, scene, verify_frame, retries, progress)

    def _pick(
        self,
        points: np.ndarray,
        scene: P.RGBDFrame | None,
        verify_frame: Callable[[], P.RGBDFrame] | None,
        retries: int,
        progress: ProgressFn | None,
        depth: int = 0,
        keep: tuple[tuple[float, float], ...] = (),
    ) -> PickResult:
        """`pick`, of the object or (`depth` > 0) of a neighbour in its way: then the pick is
        not verified with the camera (the gripper's word is enough to carry it aside; a
        neighbour seen merged with another is half lifted), and may clear its own way without
        moving the objects at `keep` (the ones it is being moved for)."""
        say = progress or (lambda _m: None)
        geom = ObjectGeometry.from_points(points, self.table_z)
        obstacles = obstacle_points(scene, points, self.table_z) if scene is not None else None
        view = scene
        failures: list[str] = []
        failed: list[GraspPlan] = []
        attempts = 0
        while attempts <= retries:
            unseen = unseen_by(view, obstacles) if view is not None else None
            plans = plan_grasps(geom, self.table_z, obstacles, unseen)
            if not plans:
                if attempts:
                    break
                size = f"{geom.width * 100:.0f} x {geom.length * 100:.0f} cm"
                if geom.width > MAX_GRIP_WIDTH:
                    raise GraspError(
                        "too_wide",
                        f"the object is {size} across: wider than my gripper's "
                        f"{MAX_GRIP_WIDTH * 100:.0f} cm on both sides",
                    )
                raise GraspError(
                    "no_grasp",
                    f"I found no place for my fingers on it ({size}): too little of it is in "
                    "view, or it is wider than it looks",
                )
            plan = self._first_reachable(
                [p for p in plans if not any(same_grasp(p, f) for f in failed)], failures
            )
            if plan is None:
                break
            if (
                self._clearings > 0
                and depth <= MAX_CLEAR_DEPTH
                and plan.cost >= BLOCKED_COST
                and view is not None
                and not attempts
            ):
                self._clearings -= 1
                cleared = self.clear_the_way(plan, geom, view, say, depth, keep)
                if cleared is not None:
                    points, view, geom = cleared
                    obstacles = obstacle_points(view, points, self.table_z)
                    continue
            attempts += 1
            if not depth:  # a neighbour's pick only says that it moves something
                say(f"grasp attempt {attempts}: {plan.kind}, {plan.width * 100:.1f} cm wide")
            try:
                return self._try(plan, geom, verify_frame, attempts, verify=depth == 0)
            except GraspError as exc:
                failures.append(str(exc))
                log.info("grasp attempt %d failed: %s", attempts, exc)
                self._recover()
            except UnreachableError as exc:
                failures.append(f"motion planning failed ({exc})")
                self._recover()
            except MotionStopped as exc:
                if "stopped by request" in str(exc):
                    raise
                failures.append(f"the arm was blocked ({exc})")
                self._recover()
            failed.append(plan)
            if attempts <= retries:
                geom, obstacles, view = self._look_again(geom, points, obstacles, view, failed)
        if attempts == 0:
            raise GraspError("unreachable", "I can't reach it: " + "; ".join(failures))
        raise GraspError("failed", f"the grasp failed {attempts} times: " + "; ".join(failures))

    def clear_the_way(
        self,
        plan: GraspPlan,
        geom: ObjectGeometry,
        scene: P.RGBDFrame,
        say: ProgressFn,
        depth: int = 0,
        keep: tuple[tuple[float, float], ...] = (),
    ) -> tuple[np.ndarray, P.RGBDFrame, ObjectGeometry] | None:
        """Move the neighbour most in the way of `plan` elsewhere on the table, as a person
        would before reaching into a pile; then look again. Returns the object's points, the
        new frame and the object's geometry in it (`_look_at`), or None where nothing was
        moved (no neighbour stands out, no free place, the neighbour cannot be picked: its
        pick's own failure is logged, and the arm is back home, out of the camera's view).

        The neighbour's pick may itself first move one of its neighbours (`MAX_CLEAR_DEPTH`,
        from the pick's budget of `MAX_CLEARINGS`), never this object or those at `keep`.
        """
        from skills.proposals import propose  # open3d: only loaded when needed

        props = propose(scene)
        if len(props) < 2:
            return None
        located = [(p.box, p.points) for p in props]
        keep = (*keep, (float(geom.center[0]), float(geom.center[1])))
        kept = {best_proposal_near(located, c) for c in keep}
        hits = [
            -1 if i in kept else finger_collisions(plan, p.points, self.table_z)
            for i, p in enumerate(props)
        ]
        k = int(np.argmax(hits))
        if hits[k] <= COLLISION_POINTS:
            return None
        other = props[k]
        try:
            their = ObjectGeometry.from_points(other.points, self.table_z)
        except GraspError:
            return None
        radius = 0.5 * math.hypot(their.length, their.width)
        desc = self.robot.description()
        keep_out = [tuple(desc["show_spot"][:2]), tuple(self.handover[:2])]
        spots = free_spots(
            scene, radius, near=their.center, avoid=geom.center, table=desc.get("table", {}),
            reach_band=self.kin.reach_band, keep_out=keep_out, table_z=self.table_z,
        )[:MAX_CLEAR_SPOTS]  # fmt: skip
        if not spots:
            log.info("no free place on the table for the neighbour in the way")
            return None
        say("moving something out of the way")
        try:
            held = self._pick(other.points, scene, None, retries=0, progress=say,
                              depth=depth + 1, keep=keep)  # fmt: skip
        except (GraspError, UnreachableError) as exc:
            log.info("could not move the neighbour in the way: %s", exc)
            self._recover()
            return self._look_at(geom)
        try:
            self._put_aside(held, spots)
        except (GraspError, UnreachableError, MotionStopped) as exc:
            if isinstance(exc, MotionStopped) and "stopped by request" in str(exc):
                raise
            log.info("putting the neighbour down failed: %s", exc)
            self._recover()
            if self.robot.state().holding:  # still in the gripper: let it go over the table
                log.warning("releasing the neighbour above the table")
                self._open()
        self.go_home()
        return self._look_at(geom)

    def _put_aside(self, held: PickResult, spots: list[tuple[float, float]]) -> None:
        """Put `held` down at the first of `spots` the arm reaches; else back where it was."""
        for spot in spots:
            try:
                self.put_down(held, where=spot)
                return
            except UnreachableError as exc:
                log.info("cannot put the neighbour at (%.2f, %.2f): %s", *spot, exc)
        self.put_down(held)

    def _look_at(
        self, geom: ObjectGeometry
    ) -> tuple[np.ndarray, P.RGBDFrame, ObjectGeometry] | None:
        """A new frame, the object's points in it and their geometry: the proposal nearest
        where it stood, if it is still there and looks the same; None otherwise."""
        from skills.proposals import propose  # open3d: only loaded when needed

        frame = self.robot.camera()
        props = propose(frame)
        if not props:
            return None
        best = props[best_proposal_near([(p.box, p.points) for p in props], geom.center)]
        moved = float(np.hypot(*(np.median(best.points[:, :2], axis=0) - geom.center)))
        if moved > RELOCATE_RADIUS:
            return None
        try:
            new = ObjectGeometry.from_points(best.points, self.table_z)
        except GraspError:
            return None
        if not _alike(new, geom):  # a neighbour, or the object knocked over
            log.info("looked again: what is there now does not look like the object")
            return None
        return best.points, frame, new

    def _first_reachable(self, plans: list[GraspPlan], failures: list[str]) -> GraspPlan | None:
        """The first of `plans` whose grasp and pre-grasp poses IK reaches (checked before
        moving: an unreachable plan is no attempt)."""
        unreachable = 0
        for plan in plans:
            if unreachable >= MAX_IK_CHECKS and plan.kind == "top":
                continue  # the side grasp is still checked
            try:
                self.kin.solve_ik(plan.position, plan.rotation, q_current=self._q(), rng=self._rng)
                self.kin.solve_ik(plan.pregrasp, plan.rotation, q_current=self._q(), rng=self._rng)
            except UnreachableError as exc:
                if not unreachable:
                    failures.append(f"{plan.kind} grasp out of reach ({exc})")
                unreachable += 1
                continue
            return plan
        return None

    def _look_again(
        self,
        geom: ObjectGeometry,
        points: np.ndarray,
        obstacles: np.ndarray | None,
        view: P.RGBDFrame | None,
        failed: list[GraspPlan],
    ) -> tuple[ObjectGeometry, np.ndarray | None, P.RGBDFrame | None]:
        """After a failed try: a new frame, the proposal nearest where the object stood.

        The try may have pushed it or its neighbours; where nothing is found near, the old
        view is kept. Where the object moved, the grasps that failed move with it
        (`follow_object`). Returns the geometry, the neighbours' points and the frame.
        """
        try:
            self.go_home()  # out of the camera's view
            seen = self._look_at(geom)
        except PgaError as exc:
            log.info("could not look again (%s); keeping the first view", exc)
            return geom, obstacles, view
        if seen is None:
            return geom, obstacles, view
        new_points, frame, new = seen
        shift = float(np.hypot(new.center[0] - geom.center[0], new.center[1] - geom.center[1]))
        log.info("looked again: the object is %.1f cm from where it was", shift * 100)
        failed[:] = follow_object(failed, geom, new)
        return new, obstacle_points(frame, new_points, self.table_z), frame

    def _try(
        self,
        plan: GraspPlan,
        geom: ObjectGeometry,
        verify_frame: Callable[[], P.RGBDFrame] | None,
        attempt: int,
        verify: bool = True,
    ) -> PickResult:
        # Open only as wide as needed (pre-shape): the fingers then fit between neighbours.
        self._guard()
        self.robot.gripper("move", q=q_for_gap(plan.opening))
        # Arrive from above: a joint move to a point high over the pre-grasp, then straight
        # lines down, so the arm never sweeps through the objects on the table.
        high, q_high, lift_to = self._approach_start(plan)
        self._execute(plan_joint_path(self.kin, self._q(), q_high, rng=self._rng))
        if high[2] > plan.pregrasp[2] + 1e-3:
            self.line_to(plan.pregrasp, plan.rotation)
        self.line_to(plan.position, plan.rotation)
        # Proprioception: a finger that landed on something stops the arm short of the grasp
        # (the compliant joints give way without a fault); closing there grabs air.
        off = float(np.linalg.norm(np.asarray(self.robot.state().tcp_pos) - plan.position))
        if off > BLOCKED_TOLERANCE:
            raise GraspError(
                "blocked",
                f"my fingers were stopped {off * 100:.1f} cm short of the grasp: "
                "something is in the way",
            )
        grip = self._close()
        if not grip.holding or grip.gap < MIN_GRIP_WIDTH:
            raise GraspError("empty", "the gripper closed on nothing")
        self.line_to(lift_to, plan.rotation)
        state = self.robot.state()
        if not state.holding:
            raise GraspError("slipped", "the object slipped out of the gripper while lifting")
        if not verify:
            return PickResult(plan, grip, geom, attempt)
        frame = (verify_frame or self.robot.camera)()
        still = occupied_fraction(frame, geom, self.table_z)
        if still > VERIFY_MAX_FRACTION:
            raise GraspError(
                "not_lifted", f"the camera still sees the object on the table ({still:.0%} of it)"
            )
        return PickResult(plan, grip, geom, attempt)

    def _approach_start(self, plan: GraspPlan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where the approach starts (high over the pre-grasp, lower if that is out of reach),
        the joint angles there, and where the lift ends, chosen so that the straight lines
        down to the grasp and up for the lift can be followed: the first IK solution can put
        the arm where such a line crosses a singularity ("joint_3 would jump"), another elbow
        pose not; at the far edge of the reach a straight-up lift leaves the workspace, one
        that leans towards the arm does not (`LIFT_INWARD`). Checked before the arm moves;
        raises UnreachableError when nothing works."""
        q_now = self._q()
        last: UnreachableError | None = None
        for z in (self.table_z + SAFE_HEIGHT, plan.pregrasp[2] + 0.12, plan.pregrasp[2]):
            high = np.array([plan.pregrasp[0], plan.pregrasp[1], max(z, plan.pregrasp[2])])
            tried: list[np.ndarray] = []
            for k in range(APPROACH_SOLUTIONS):
                try:
                    if k == 0:
                        q = self.kin.solve_ik(high, plan.rotation, q_current=q_now, rng=self._rng)
                    else:  # another solution: start the search from other seeds
                        seeds = self.kin.seeds(high, None, self._rng)[k:]
                        q = self.kin.solve_ik(high, plan.rotation, seeds=seeds, rng=self._rng)
                    if any(np.abs(q - t).max() < 0.2 for t in tried):
                        continue
                    tried.append(q)
                    q_line = q
                    stops = [plan.pregrasp] if high[2] > plan.pregrasp[2] + 1e-3 else []
                    for target in (*stops, plan.position):
                        line = plan_cartesian(self.kin, q_line, target, plan.rotation)
                        q_line = line.positions[-1]
                    return high, q, self._lift_target(plan, q_line)
                except UnreachableError as exc:
                    last = exc
        assert last is not None
        raise last

    def _lift_target(self, plan: GraspPlan, q_grasp: np.ndarray) -> np.ndarray:
        """The first of `LIFT` straight up, or leaning `LIFT_INWARD` towards the arm, that a
        straight line from the grasp (joint angles `q_grasp`) reaches."""
        last: UnreachableError | None = None
        for target in lifted(plan.position):
            try:
                plan_cartesian(self.kin, q_grasp, target, plan.rotation)
                return target
            except UnreachableError as exc:
                last = exc
        assert last is not None
        raise last

    def _recover(self) -> None:
        """After a failed attempt: open, back off upwards, so the next attempt starts clean."""
        self._open()
        state = self.robot.state()
        up = np.array(state.tcp_pos) + np.array([0.0, 0.0, 0.10])
        up[2] = max(up[2], self.table_z + 0.20)
        try:
            self.line_to(up, _tool_rotation(state))
            return
        except (UnreachableError, MotionStopped) as exc:
            self._guard()  # a stop request ends the recovery too: the arm holds still
            log.info("recovery lift failed (%s); going home", exc)
        try:
            self.go_home()
        except (UnreachableError, MotionStopped) as exc:
            self._guard()
            # Last resort: the direct joint move home, slow and without the path check.
            log.warning("no checked path home (%s); moving home directly", exc)
            self._execute(plan_joint_move(self._q(), self.home, self.kin.limits))

    # -- after the pick ----------------------------------------------------------------------
    def put_down(self, pick: PickResult, where: tuple[float, float] | None = None) -> None:
        """Put the held object back where it stood (or at `where`), release, retreat upwards.

        At a new place a top grasp may turn about the vertical (whatever yaw the arm reaches).
        """
        plan = pick.plan
        x, y = where if where is not None else pick.geometry.center
        shift = np.array([x - pick.geometry.center[0], y - pick.geometry.center[1], PLACE_DROP])
        target = plan.position + shift
        free_yaw = where is not None and plan.kind == "top"
        aboves = lifted(target)  # over the place; leaning towards the arm at the far edge
        for k, above in enumerate(aboves):
            try:
                self.move_to(above, plan.rotation, free_yaw=free_yaw)
                break
            except UnreachableError:
                if k == len(aboves) - 1:
                    raise
        state = self.robot.state()
        if not state.holding:  # it fell (or was taken) on the way: nothing to put down
            raise GraspError("dropped", "it fell out of my gripper on the way")
        rot = _tool_rotation(state)
        self.line_to(target, rot)
        self._open()
        self.line_to(target - plan.approach * plan.approach_distance, rot)

    def hand_over(self, pick: PickResult) -> None:
        """Put the held object on the handover tray for the person, step back, go home."""
        self.put_down(pick, where=(float(self.handover[0]), float(self.handover[1])))
        self.go_home()


def lifted(position: np.ndarray) -> list[np.ndarray]:
    """`LIFT` above `position` [m]: straight up, then leaning `LIFT_INWARD` towards the arm."""
    radial = np.array([position[0], position[1], 0.0])
    radial /= max(float(np.linalg.norm(radial)), 1e-9)
    up = np.asarray(position, dtype=float) + np.array([0.0, 0.0, LIFT])
    return [up - inward * radial for inward in LIFT_INWARD]


def _tool_rotation(state: P.RobotState) -> np.ndarray:
    """The tool's rotation matrix from a state's wxyz quaternion."""
    w, x, y, z = state.tcp_quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def occupied_fraction(frame: P.RGBDFrame, geom: ObjectGeometry, table_z: float = 0.0) -> float:
    """Fraction of the object's old footprint where the camera still sees it standing.

    After a lift of `LIFT` nothing of the object is left between `VERIFY_LOW` (above the depth
    noise of the table) and LIFT - VERIFY_BAND over its old footprint; if it is still
    standing there, most of the footprint is occupied. Objects flatter than
    `VERIFY_MIN_HEIGHT` cannot be told from the table this way: 0 is returned for them.
    """
    if geom.height < VERIFY_MIN_HEIGHT or len(geom.footprint) == 0:
        return 0.0
    lo = table_z + min(VERIFY_LOW, 0.5 * geom.height)
    pts = frame.points_world()
    low = pts[(pts[:, 2] > lo) & (pts[:, 2] < table_z + LIFT - VERIFY_BAND)]
    cell = 0.01  # [m] footprint grid
    fp = {tuple(c) for c in np.floor(geom.footprint / cell).astype(np.int64)}
    # Only the footprint's interior: its rim cells may hold a touching neighbour.
    interior = {
        c for c in fp if all((c[0] + dx, c[1] + dy) in fp for dx in (-1, 0, 1) for dy in (-1, 0, 1))
    }
    cells_of = interior if len(interior) >= 3 else fp
    cells, counts = np.unique(
        np.floor(low[:, :2] / cell).astype(np.int64), axis=0, return_counts=True
    )
    hits = sum(1 for c, n in zip(cells, counts, strict=True) if n >= 3 and tuple(c) in cells_of)
    return hits / max(len(cells_of), 1)


def free_spots(
    frame: P.RGBDFrame,
    radius: float,
    near: tuple[float, float],
    avoid: tuple[float, float],
    table: dict,
    reach_band: Sequence[float],
    keep_out: Sequence[tuple[float, float]] = (),
    table_z: float = 0.0,
) -> list[tuple[float, float]]:
    """Places [m] on the table for an object of footprint radius `radius`, nearest `near`
    first: the camera sees bare table under the whole footprint and nothing standing within
    `CLEAR_GAP` of it (space it cannot see is not free), inside the arm's top-down
    `reach_band` and the table's edges, `CLEAR_AWAY` from `avoid`, `CLEAR_KEEP_OUT` from
    each of `keep_out`. `table`: the robot description's table (centre, size).

    The table is looked at in 1 cm cells: a cell is seen when it holds `FREE_MIN_POINTS`
    points, and bare when their mean height is under `FREE_MAX_HEIGHT` (the mean of ~30
    points sits well inside the depth noise, which single points do not: a flat key fob
    raises a cell by 4 mm, the noise moves the mean by under 1 mm).
    """
    pts = frame.points_world()
    pts = pts[np.isfinite(pts).all(axis=1) & (pts[:, 2] > table_z - 0.02)]
    pts = pts[pts[:, 2] < table_z + 1.0]
    if len(pts) == 0:
        return []
    cells = np.floor(pts[:, :2] / FREE_CELL).astype(np.int64)
    keys, inverse, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    mean_z = np.bincount(inverse.ravel(), weights=pts[:, 2] - table_z) / counts
    seen = counts >= FREE_MIN_POINTS
    bare = {tuple(k) for k in keys[seen & (mean_z < FREE_MAX_HEIGHT)]}
    standing = {tuple(k) for k in keys[(counts >= 3) & (mean_z >= FREE_MAX_HEIGHT)]}
    cx, cy = (table.get("center") or (0.25, 0.0))[:2]
    sx, sy = (table.get("size") or (0.6, 0.8))[:2]
    edge = radius + 0.02
    xs = np.arange(cx - sx / 2 + edge, cx + sx / 2 - edge + 1e-9, CLEAR_STEP)
    ys = np.arange(cy - sy / 2 + edge, cy + sy / 2 - edge + 1e-9, CLEAR_STEP)
    grid = np.array([(x, y) for x in xs for y in ys]).reshape(-1, 2)
    r = np.hypot(grid[:, 0], grid[:, 1])
    ok = (r >= reach_band[0] + radius) & (r <= reach_band[1] - radius)
    ok &= np.hypot(*(grid - np.asarray(avoid)).T) >= CLEAR_AWAY + radius
    for spot in keep_out:
        ok &= np.hypot(*(grid - np.asarray(spot)).T) >= CLEAR_KEEP_OUT + radius
    reach = radius + CLEAR_GAP
    span = np.arange(-reach, reach + 1e-9, FREE_CELL)
    disc = np.array([(dx, dy) for dx in span for dy in span if dx * dx + dy * dy <= reach**2])
    inner = np.hypot(disc[:, 0], disc[:, 1]) <= radius
    out = []
    for g in grid[ok]:
        around = [tuple(c) for c in np.floor((g + disc) / FREE_CELL).astype(np.int64)]
        if any(c in standing for c in around):
            continue
        under = [c for c, i in zip(around, inner, strict=True) if i]
        if sum(c in bare for c in under) >= 0.9 * len(under):
            out.append((float(g[0]), float(g[1])))
    out.sort(key=lambda xy: math.hypot(xy[0] - near[0], xy[1] - near[1]))
    return out


def best_proposal_near(
    boxes_points: Sequence[tuple[tuple[int, int, int, int], np.ndarray]], xy: tuple[float, float]
) -> int:
    """Index of the (box, points) pair whose points' centre is closest to `xy` [m]."""
    d = [float(np.hypot(*(np.median(p[:, :2], axis=0) - xy))) for _, p in boxes_points]
    return int(np.argmin(d))
