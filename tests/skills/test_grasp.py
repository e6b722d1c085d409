"""Grasp planning from points, and picking / capturing through the sim node."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skills.grasp import (
    BLOCKED_COST,
    COLLISION_POINTS,
    LIFT,
    MAX_GRIP_WIDTH,
    PAD_BELOW_TCP,
    TABLE_CLEARANCE,
    Grasper,
    GraspError,
    GraspPlan,
    ObjectGeometry,
    PickResult,
    finger_collisions,
    follow_object,
    free_spots,
    grasp_candidates,
    lane_extent,
    plan_grasps,
    q_for_gap,
    same_grasp,
    unseen_by,
)
from skills.robot import RobotClient
from world import gripper as G


def _box_points(center, size, yaw, n=4000, seed=0, visible_side=False):
    """Points on the top and sides of a box standing on the table (world frame)."""
    rng = np.random.default_rng(seed)
    lx, ly, h = size
    local = rng.uniform([-lx / 2, -ly / 2, 0], [lx / 2, ly / 2, h], size=(n, 3))
    face = rng.integers(0, 3, n)
    local[face == 0, 2] = h  # top
    local[face == 1, 0] = -lx / 2 if visible_side else np.sign(local[face == 1, 0]) * lx / 2
    local[face == 2, 1] = np.sign(local[face == 2, 1]) * ly / 2
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return local @ rot.T + [*center, 0.0]


def test_geometry_of_a_rotated_box() -> None:
    pts = _box_points((0.3, 0.1), (0.12, 0.05, 0.08), yaw=0.6)
    g = ObjectGeometry.from_points(pts)
    assert g.center == pytest.approx((0.3, 0.1), abs=0.004)
    assert g.length == pytest.approx(0.12, abs=0.006) and g.width == pytest.approx(0.05, abs=0.004)
    assert g.height == pytest.approx(0.08, abs=0.003)
    assert min(abs(g.yaw - 0.6), abs(abs(g.yaw - 0.6) - math.pi)) < 0.05


def test_top_view_centre_is_not_biased_by_the_visible_side() -> None:
    pts = _box_points((0.3, 0.0), (0.07, 0.07, 0.12), yaw=0.0, visible_side=True)
    g = ObjectGeometry.from_points(pts)
    assert g.center == pytest.approx((0.3, 0.0), abs=0.005)


def test_candidates_close_across_the_narrow_side_first() -> None:
    g = ObjectGeometry.from_points(_box_points((0.3, 0.0), (0.14, 0.06, 0.03), yaw=0.0))
    plans = grasp_candidates(g)
    assert plans[0].kind == "top" and plans[0].width == pytest.approx(0.06, abs=0.005)
    closing = plans[0].rotation[:, 0]  # the pads close along tool x
    assert abs(closing[1]) > 0.99, "across the box's narrow (y) side"
    tips = plans[0].position[2] - PAD_BELOW_TCP
    assert TABLE_CLEARANCE - 1e-9 <= tips < 0.02, "fingertips low, but above the table"


def test_too_wide_objects_have_no_grasp() -> None:
    g = ObjectGeometry.from_points(_box_points((0.3, 0.0), (0.2, 0.15, 0.03), yaw=0.0))
    assert MAX_GRIP_WIDTH < 0.15
    assert grasp_candidates(g) == []


def test_neighbours_in_the_fingers_path_are_counted() -> None:
    g = ObjectGeometry.from_points(_box_points((0.3, 0.0), (0.06, 0.06, 0.08), yaw=0.0))
    plan = grasp_candidates(g)[0]
    across = plan.rotation[:, 0]
    beside = np.array([0.3, 0.0, 0.05]) + across * (plan.width / 2 + 0.018)
    wall = beside + np.random.default_rng(1).normal(0, 0.002, size=(200, 3))
    assert finger_collisions(plan, wall) > 50
    far = wall + np.array([0.0, 0.0, 0.5])
    assert finger_collisions(plan, far) == 0


def _cylinder_points(center, r, h, n=3000, seed=2):
    """Points on the top and the side of an upright cylinder (world frame)."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 2 * math.pi, n)
    rad = np.where(rng.random(n) < 0.5, r, r * np.sqrt(rng.random(n)))
    z = np.where(rad >= r - 1e-9, rng.uniform(0, h, n), h)
    return np.stack([center[0] + rad * np.cos(a), center[1] + rad * np.sin(a), z], axis=1)


def test_flat_objects_are_held_by_their_lowest_millimetres() -> None:
    # A 4 mm key fob seen with depth noise: the measured height is well above its 4 mm.
    pts = _box_points((0.35, 0.05), (0.07, 0.04, 0.004), yaw=0.4, n=3000)
    pts = np.vstack([pts, _box_points((0.35, 0.05), (0.045, 0.03, 0.0065), yaw=0.4, seed=3)])
    pts[:, 2] += np.random.default_rng(4).normal(0, 0.002, len(pts))
    plan = grasp_candidates(ObjectGeometry.from_points(pts))[0]
    tips = plan.position[2] - PAD_BELOW_TCP
    assert tips == pytest.approx(TABLE_CLEARANCE, abs=1e-6), "pads as low as they go"
    assert 0.004 - tips >= 0.002, "the pads cover at least 2 mm of the fob's edge"
    assert plan.width == pytest.approx(0.04, abs=0.006)


def test_grasp_steps_aside_from_a_neighbour_beside_one_pad() -> None:
    # A glasses case; a pill bottle stands where the centre grasp's pad would come down.
    case = _box_points((0.35, 0.0), (0.16, 0.06, 0.045), yaw=0.0)
    centre = grasp_candidates(ObjectGeometry.from_points(case))[0]
    pad_at = centre.position[:2] + centre.rotation[:2, 0] * (centre.opening / 2 + 0.02)
    mug = _cylinder_points(pad_at + [0.01, 0.0], 0.02, 0.09)
    assert finger_collisions(centre, mug) > 50, "the centre grasp would land on the mug"
    plans = grasp_candidates(ObjectGeometry.from_points(case), obstacles=mug)
    best = plans[0]
    assert finger_collisions(best, mug) <= COLLISION_POINTS, "clear of the bottle"
    assert finger_collisions(best, case) <= COLLISION_POINTS, "nor on the case itself"
    assert not same_grasp(best, centre), "shifted along the case or turned"
    assert best.position[2] - PAD_BELOW_TCP < 0.01


def test_pads_are_raised_over_a_lower_neighbour_but_not_over_a_taller_one() -> None:
    # A 4.5 cm glasses case with a 2.2 cm book against its long side, 1 cm away: every pad
    # lane at the table has the book under one pad. Held by its upper 1.6 cm instead.
    case = _box_points((0.35, 0.0), (0.16, 0.06, 0.045), yaw=0.0)
    geom = ObjectGeometry.from_points(case)
    book = _box_points((0.35, 0.03 + 0.01 + 0.07), (0.2, 0.14, 0.022), yaw=0.0, seed=5)
    best = grasp_candidates(geom, obstacles=book)[0]
    tips = best.position[2] - PAD_BELOW_TCP
    assert 0.022 < tips < 0.045 - 0.01, "the pads' bottom over the book, on the case's side"
    assert finger_collisions(best, book) <= COLLISION_POINTS
    assert best.cost < BLOCKED_COST
    # A 6 cm box there instead: nothing to raise the pads over.
    box = _box_points((0.35, 0.03 + 0.01 + 0.07), (0.2, 0.14, 0.06), yaw=0.0, seed=5)
    plans = [p for p in grasp_candidates(geom, obstacles=box) if p.kind == "top"]
    assert plans and min(p.cost for p in plans) >= BLOCKED_COST


def test_grasp_width_comes_from_the_points_in_the_pads_lane() -> None:
    # A toothbrush-like stick: 20 cm long, 18 mm wide; the grasp closes across it.
    pts = _box_points((0.3, -0.1), (0.2, 0.018, 0.015), yaw=1.1)
    plan = grasp_candidates(ObjectGeometry.from_points(pts))[0]
    assert plan.width == pytest.approx(0.018, abs=0.004)
    assert abs(plan.rotation[:2, 0] @ [math.cos(1.1), math.sin(1.1)]) < 0.05, "across it"
    assert plan.opening - plan.width >= 0.012


def test_a_half_hidden_edge_still_counts_for_the_width() -> None:
    # A wallet 85 mm across whose near edge a neighbour hides: few points there, but contiguous.
    rng = np.random.default_rng(5)
    dense = rng.uniform([-0.03, -0.05], [0.0425, 0.05], size=(3000, 2))
    sparse = rng.uniform([-0.0425, -0.05], [-0.03, 0.05], size=(40, 2))
    xy = np.vstack([dense, sparse])
    lo, hi = lane_extent(xy[:, 0])
    assert lo == pytest.approx(-0.0425, abs=0.003) and hi == pytest.approx(0.0425, abs=0.002)
    stray = np.append(xy[:, 0], [0.07, 0.071])  # a few points 3 cm off: not the object
    assert lane_extent(stray)[1] == pytest.approx(0.0425, abs=0.002)


def test_a_retry_is_a_different_grasp() -> None:
    g = ObjectGeometry.from_points(_box_points((0.3, 0.0), (0.16, 0.06, 0.045), yaw=0.3))
    plans = grasp_candidates(g)
    first = plans[0]
    assert same_grasp(first, plans[1]), "its half-turn twin puts the pads in the same place"
    others = [p for p in plans if not same_grasp(p, first)]
    assert others, "there is another grasp to retry with"
    moved = np.hypot(*(others[0].position[:2] - first.position[:2]))
    turned = abs(math.atan2(others[0].rotation[1, 0], others[0].rotation[0, 0]) - first_yaw(first))
    assert moved > 0.012 or min(turned % math.pi, math.pi - turned % math.pi) > 0.17


def test_failed_grasps_follow_the_object_when_a_try_pushed_it() -> None:
    g = ObjectGeometry.from_points(_box_points((0.3, 0.0), (0.16, 0.06, 0.045), yaw=0.3))
    pushed = ObjectGeometry.from_points(_box_points((0.33, 0.01), (0.16, 0.06, 0.045), yaw=0.33))
    failed = grasp_candidates(g)[0]
    (moved,) = follow_object([failed], g, pushed)
    assert not same_grasp(moved, failed)  # 3 cm on: the old place is not the grasp now ...
    assert same_grasp(moved, grasp_candidates(pushed)[0])  # ... the same one on the object is
    turned = ObjectGeometry.from_points(_box_points((0.33, 0.01), (0.16, 0.06, 0.045), yaw=1.1))
    assert follow_object([failed], g, turned) == []  # turned: the old grasps say nothing


def test_a_book_half_hidden_by_a_taller_neighbour_is_gripped_whole() -> None:
    """A jar in front of a book hides the book's near half from the camera: the pads must not
    close on the book's last visible point (they would land on its hidden part)."""
    book = _box_points((0.34, 0.0), (0.088, 0.135, 0.022), yaw=0.0, n=6000)
    seen = book[book[:, 0] > 0.335]  # the far half: what the camera sees

    def hidden(points: np.ndarray) -> np.ndarray:  # the jar's shadow; the jar itself < 0.30
        return (points[:, 0] >= 0.30) & (points[:, 0] < 0.335)

    g = ObjectGeometry.from_points(seen)
    blind = next(p for p in grasp_candidates(g) if abs(first_yaw(p)) < 0.3)
    aware = [p for p in grasp_candidates(g, unseen=hidden) if abs(first_yaw(p)) < 0.3]
    assert blind.width < 0.06  # only the visible half: a pad would land on the book
    assert aware and aware[0].width > 0.08  # as far as the shadow goes: about the whole book


def test_unseen_points_are_the_ones_something_nearer_covers() -> None:
    from skills import protocol as P

    k = P.Intrinsics(64, 48, 60.0, 60.0, 32.0, 24.0)
    pose = np.eye(4)  # looking straight down from 1 m above (0.3, 0): x right, y down, z down
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
    pose[:3, 3] = (0.3, 0.0, 1.0)
    depth = np.full((48, 64), 1.0, dtype=np.float32)  # the table
    depth[:, :20] = 0.9  # something 10 cm tall on the left of the image (x < 0.3 - 0.2)
    frame = P.RGBDFrame(np.zeros((48, 64, 3), np.uint8), depth, k, pose)
    pts = np.array([[0.05, 0.0, 0.02], [0.35, 0.0, 0.02], [0.05, 0.0, 0.12], [5.0, 0.0, 0.02]])
    assert unseen_by(frame)(pts).tolist() == [True, False, False, False]
    neighbour = np.array([[0.052, 0.001, 0.1]])
    assert unseen_by(frame, neighbour)(pts).tolist() == [False, False, False, False]


def first_yaw(plan) -> float:
    return math.atan2(plan.rotation[1, 0], plan.rotation[0, 0])


def test_gap_curve_matches_the_robot_model() -> None:
    for gap in (0.1, 0.07, 0.03):
        assert G.gap_from_q(q_for_gap(gap)) == pytest.approx(gap, abs=1e-4)


def test_too_few_points_is_a_clear_error() -> None:
    with pytest.raises(GraspError, match="points"):
        ObjectGeometry.from_points(np.zeros((5, 3)) + [0.3, 0, 0.05])


class _Points:
    """A stand-in frame: only `points_world` is needed."""

    def __init__(self, pts: np.ndarray) -> None:
        self.pts = pts

    def points_world(self) -> np.ndarray:
        return self.pts


def _table_scene(seed: int = 0) -> np.ndarray:
    """A noisy table top (3 mm depth noise) with a tall box at (0.35, 0.1), flat keys (4 mm)
    at (0.3, -0.15), and a patch the camera cannot see behind the box."""
    rng = np.random.default_rng(seed)
    xy = np.stack(np.meshgrid(np.arange(-0.05, 0.55, 0.003), np.arange(-0.4, 0.4, 0.003)), -1)
    xy = xy.reshape(-1, 2)
    hidden = (np.abs(xy[:, 0] - 0.45) < 0.04) & (np.abs(xy[:, 1] - 0.1) < 0.06)
    xy = xy[~hidden]
    z = rng.normal(0.0, 0.003, len(xy))
    box = (np.abs(xy[:, 0] - 0.35) < 0.04) & (np.abs(xy[:, 1] - 0.1) < 0.04)
    z[box] = 0.08
    keys = (np.abs(xy[:, 0] - 0.3) < 0.03) & (np.abs(xy[:, 1] + 0.15) < 0.015)
    z[keys] += 0.004
    floor = np.column_stack([rng.uniform(-0.5, 1.0, (5000, 2)), np.full(5000, -0.75)])
    return np.vstack([np.column_stack([xy, z]), floor])


def test_free_spots_are_bare_table_within_reach_clear_of_everything() -> None:
    table = {"center": [0.25, 0.0, 0.0], "size": [0.6, 0.8]}
    spots = free_spots(
        _Points(_table_scene()), 0.04, near=(0.3, 0.1), avoid=(0.35, 0.1), table=table,
        reach_band=(0.2, 0.48), keep_out=[(0.3, 0.3)],
    )  # fmt: skip
    assert len(spots) > 5
    xy = np.array(spots)
    r = np.hypot(xy[:, 0], xy[:, 1])
    assert np.all((r >= 0.24 - 1e-9) & (r <= 0.44 + 1e-9)), "inside the reach band"
    assert np.all(np.abs(xy[:, 1]) <= 0.4 - 0.04), "on the table"
    assert np.all(np.hypot(xy[:, 0] - 0.35, xy[:, 1] - 0.1) >= 0.16 - 1e-9), "away from it"
    assert np.all(np.hypot(xy[:, 0] - 0.3, xy[:, 1] - 0.3) >= 0.16 - 1e-9), "off the tray"

    # Not on the flat keys (a 4 mm rise, within the noise of one point), nor where the
    # camera cannot see.
    def to_patch(cx, cy, hx, hy):  # distance of each spot to a rectangle
        return np.hypot(np.maximum(np.abs(xy[:, 0] - cx) - hx, 0.0),
                        np.maximum(np.abs(xy[:, 1] - cy) - hy, 0.0))  # fmt: skip

    cell = 0.015  # the 1 cm cells blur an edge by up to a cell's diagonal
    assert np.all(to_patch(0.3, -0.15, 0.03, 0.015) >= 0.04 + 0.025 - cell), "not by the keys"
    assert np.all(to_patch(0.35, 0.1, 0.04, 0.04) >= 0.04 + 0.025 - cell), "not by the box"
    assert np.all(to_patch(0.45, 0.1, 0.04, 0.06) >= 0.04 - cell), "not where nothing is seen"
    d = np.hypot(xy[:, 0] - 0.3, xy[:, 1] - 0.1)
    assert np.all(np.diff(d) >= -1e-9), "nearest the neighbour's old place first"


def test_no_free_spot_on_a_full_table() -> None:
    pts = _table_scene()
    pts[pts[:, 2] > -0.1, 2] = 0.05  # everything covered
    table = {"center": [0.25, 0.0, 0.0], "size": [0.6, 0.8]}
    assert free_spots(_Points(pts), 0.04, (0.3, 0.0), (0.35, 0.1), table, (0.2, 0.48)) == []


@pytest.fixture(scope="module")
def robot(sim_node):
    with RobotClient(connect=[sim_node.endpoint]) as c:
        c.wait_until_ready(30)
        yield c


def _mug_on_the_table(robot: RobotClient):
    """mug_01 alone on a sparse table: the camera frame, its truth and its proposal."""
    from benchmarks.common import iou
    from skills.proposals import propose

    robot.sim_reset("sparse", 2)
    robot.sim_place("mug_01", pose=(0.30, -0.12, 0.4))
    frame = robot.camera()
    truth = {o["name"]: o for o in robot.sim_objects(boxes=True)}["mug_01"]
    return frame, truth, max(propose(frame), key=lambda p: iou(p.box, truth["box"]))


def test_pick_put_back_and_hand_over_in_the_sim(robot: RobotClient) -> None:
    frame, truth, prop = _mug_on_the_table(robot)
    grasper = Grasper(robot)
    pick = grasper.pick(prop.points, scene=frame)
    held = {o["name"]: o for o in robot.sim_objects()}["mug_01"]
    assert held["held"] and held["pos"][2] > 0.10
    grasper.put_down(pick)
    back = {o["name"]: o for o in robot.sim_objects()}["mug_01"]
    assert not back["held"] and math.dist(back["pos"][:2], truth["pos"][:2]) < 0.03
    assert back["pos"][2] == pytest.approx(0.0, abs=0.005), "standing on the table again"
    grasper.go_home()


def test_a_stop_between_two_motions_holds_back_the_next_one(robot: RobotClient) -> None:
    # "stop" landing while the next motion is being planned finds the arm still: the robot's
    # own stop has nothing to halt, so the grasper must not start that motion.
    from skills.robot import MotionStopped

    frame, _, prop = _mug_on_the_table(robot)
    asked: list[int] = []

    def should_stop() -> bool:  # the fingers' pre-shape runs; then the person says "stop"
        asked.append(1)
        return len(asked) > 1

    q0 = np.asarray(robot.state().q)
    with pytest.raises(MotionStopped, match="stopped by request"):
        Grasper(robot, should_stop=should_stop).pick(prop.points, scene=frame)
    assert len(asked) == 2, "asked before each motion, and nothing after the stop"
    assert np.abs(np.asarray(robot.state().q) - q0).max() < 1e-2, "the arm never left"
    assert not {o["name"]: o for o in robot.sim_objects()}["mug_01"]["held"]


def test_rotate_and_capture_in_the_sim(robot: RobotClient) -> None:
    from benchmarks.common import iou
    from skills.capture import rotate_and_capture
    from skills.proposals import propose

    robot.sim_reset("sparse", 3)
    robot.sim_place("can_11", spot="show")
    before = {o["name"]: o for o in robot.sim_objects()}["can_11"]["pos"]
    frame = robot.camera()
    prop = min(propose(frame), key=lambda p: math.dist(p.centroid[:2], (0.33, 0.0)))
    ious: list[float] = []

    def score(view) -> None:
        truth = {o["name"]: o for o in robot.sim_objects(boxes=True)}["can_11"]
        ious.append(iou(view.box, truth["box"]))

    result = rotate_and_capture(Grasper(robot), prop.points, n_views=4, on_view=score)
    assert len(result.views) == 4 and min(ious) >= 0.5
    assert len({v.spin for v in result.views}) >= 3, "the views turn the object"
    after = {o["name"]: o for o in robot.sim_objects()}["can_11"]["pos"]
    assert math.dist(before[:2], after[:2]) < 0.03


def _bare_table(robot: RobotClient) -> None:
    """A table with nothing on it."""
    robot.sim_reset("sparse", 2)
    for o in robot.sim_objects():
        if o["on_table"]:
            robot.sim_place(o["name"], remove=True)


def _pick_watched(robot: RobotClient, name: str) -> tuple[Grasper, PickResult, dict, list[str]]:
    """Pick `name` from its proposal in a new frame: the grasper, the pick, the sim's truth
    before it and the progress the pick reported."""
    from benchmarks.common import iou
    from skills.proposals import propose

    before = {o["name"]: o for o in robot.sim_objects(boxes=True)}
    frame = robot.camera()
    prop = max(propose(frame), key=lambda p: iou(p.box, before[name].get("box", (0, 0, 0, 0))))
    grasper = Grasper(robot)
    said: list[str] = []
    pick = grasper.pick(prop.points, scene=frame, progress=said.append)
    return grasper, pick, before, said


def test_a_boxed_in_object_is_picked_after_moving_its_neighbours_aside(robot) -> None:
    # A wallet with a jar against one long side and a can against the other, 1.2 cm away:
    # no top grasp has room for a pad. The robot puts both aside, upright, then picks it.
    _bare_table(robot)
    gap = 0.012
    robot.sim_place("wallet_01", pose=(0.33, -0.12, 0.0))  # 10.4 x 8.4 cm, long side along x
    robot.sim_place("jar_05", pose=(0.33, -0.12 + 0.042 + gap + 0.039, 0.0))
    robot.sim_place("can_11", pose=(0.33, -0.12 - 0.042 - gap - 0.033, 0.0))
    grasper, pick, before, said = _pick_watched(robot, "wallet_01")
    now = {o["name"]: o for o in robot.sim_objects()}
    assert now["wallet_01"]["held"] and now["wallet_01"]["pos"][2] > 0.10
    assert said.count("moving something out of the way") == 2
    for name in ("jar_05", "can_11"):
        assert now[name]["on_table"] and not now[name]["held"]
        assert math.dist(now[name]["pos"][:2], before[name]["pos"][:2]) > 0.05, "moved aside"
        w, x, y, _z = now[name]["quat"]
        assert abs(w) > 0.99 and math.hypot(x, y) < 0.1, f"{name} stands upright"
    grasper.put_down(pick)
    grasper.go_home()


def test_a_neighbour_boxed_in_itself_is_freed_first(robot) -> None:
    # A wallet with a book's end 1.1 cm from its long side: every top grasp of the wallet has a
    # pad on the book. Along the book's other long side, 1.2 cm away, stand the end of a
    # glasses case and beside it a jar and a can: every grasp of the book has a pad on one of
    # them. So the robot moves one of them for the book, then the book for the wallet — and
    # never the wallet itself, which it is clearing the way for.
    _bare_table(robot)
    x, y = 0.34, -0.10
    robot.sim_place("wallet_01", pose=(x - 0.02, y, 0.0))  # 10.4 x 8.4 cm, long side along x
    book_y = y + 0.042 + 0.011 + 0.068
    robot.sim_place("book_10", pose=(x, book_y, 0.0))  # 8.8 x 13.6 cm, long side along y
    edge = x + 0.044 + 0.012
    robot.sim_place("glasses_case_01", pose=(edge + 0.085, book_y, 0.0))  # 17 x 6.8 cm
    robot.sim_place("jar_05", pose=(edge + 0.039, book_y + 0.034 + 0.011 + 0.039, 0.0))
    robot.sim_place("can_11", pose=(edge + 0.033, book_y - 0.034 - 0.011 - 0.033, 0.0))
    grasper, pick, before, said = _pick_watched(robot, "wallet_01")
    assert all("box" in before[n] for n in ("wallet_01", "book_10", "glasses_case_01"))
    now = {o["name"]: o for o in robot.sim_objects()}
    assert now["wallet_01"]["held"] and now["wallet_01"]["pos"][2] > 0.10, said
    assert said.count("moving something out of the way") >= 2, said
    others = ("book_10", "glasses_case_01", "jar_05", "can_11")
    moved = {n for n in others if math.dist(now[n]["pos"][:2], before[n]["pos"][:2]) > 0.05}
    assert "book_10" in moved and len(moved) >= 2, moved
    for name in moved:
        assert now[name]["on_table"] and not now[name]["held"]
    grasper.put_down(pick)
    grasper.go_home()


def test_a_lift_at_the_far_edge_of_the_reach_leans_towards_the_arm() -> None:
    # At (0.43, 0.22) a 15 cm straight-up lift leaves the arm's workspace; leaning towards
    # the arm it does not, and the object still rises the full 15 cm.
    from skills.kinematics import UnreachableError, top_down_rotation
    from skills.motion import plan_cartesian
    from world.description import description

    class _Described:
        def description(self) -> dict:
            return description()

    grasper = Grasper(_Described())  # type: ignore[arg-type]
    rot = top_down_rotation(0.8)
    pos = np.array([0.43, 0.22, 0.11])
    q = grasper.kin.solve_ik(pos, rot, rng=np.random.default_rng(0))
    with pytest.raises(UnreachableError):
        plan_cartesian(grasper.kin, q, pos + [0.0, 0.0, LIFT], rot)
    plan = GraspPlan("top", pos, rot, np.array([0.0, 0.0, -1.0]), 0.04, 0.0)
    target = grasper._lift_target(plan, q)
    assert target[2] == pytest.approx(pos[2] + LIFT)
    inward = np.hypot(*pos[:2]) - np.hypot(*target[:2])
    assert 0.0 < inward <= 0.10 + 1e-9
    plan_cartesian(grasper.kin, q, target, rot)  # followable


def test_when_hidden_space_leaves_no_grasp_the_seen_object_is_grasped() -> None:
    # Everything around a 7 cm box is "unseen": taken to go on there, it is wider than the
    # gripper on every side; the grasps of what is seen of it remain.
    g = ObjectGeometry.from_points(_box_points((0.3, 0.0), (0.12, 0.07, 0.03), yaw=0.0))

    def all_unseen(pts: np.ndarray) -> np.ndarray:
        return np.ones(len(pts), dtype=bool)

    assert grasp_candidates(g, unseen=all_unseen) == []
    plans = plan_grasps(g, unseen=all_unseen)
    assert plans and plans[0].width == pytest.approx(0.07, abs=0.01)
