"""Object proposals on rendered tables: boxes match the truth, the bare table and the resting
arm give none, box -> points removes the table, same frame -> same answer, garbage is refused.

The truth (`Scene.segmentation`) is used only to score; `propose` sees the RGB-D frame alone.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmarks.proposals import IOU, VISIBLE_PIXELS, match, visible_boxes
from skills.proposals import (
    MIN_HEIGHT,
    NoTablePlaneError,
    Plane,
    ProposalConfig,
    Proposals,
    find_table_plane,
    points_in_box,
    propose,
)
from skills.protocol import Intrinsics, RGBDFrame

HOUSEHOLD = "kim"
SPARSE_SEEDS = (0, 1)
CLUTTERED_SEEDS = (0, 1)
# Recall bars (IoU > 0.5, targets with >= 150 visible pixels) on the mean over these scenes,
# and a floor for every scene. The benchmark's averages over 200 scenes are ~0.98 (sparse) and
# ~0.83 (cluttered), with single cluttered scenes down to ~0.5; without the touching-object
# split the cluttered ones fall below 0.1.
MIN_RECALL_SPARSE = 0.9
MIN_RECALL_CLUTTERED = 0.6
MIN_RECALL_ANY_SCENE = 0.4
ARM_LIFT = 0.02  # [m] non-object pixels this far above the table top (z = 0) are the arm


@dataclasses.dataclass
class Table:
    frame: RGBDFrame
    seg: np.ndarray
    names: list[str]
    on_table: set[str]
    positions: dict[str, np.ndarray]  # [m] object origins, world frame
    reach: dict[str, float]  # [m] half-diagonal of each object's footprint


@pytest.fixture(scope="module")
def tables() -> dict[str, list[Table]]:
    """Rendered frames (depth noise on, as a D435) of one household: bare, sparse, cluttered."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    pytest.importorskip("mujoco")
    from world.household import load_household
    from world.sampler import lay, sample
    from world.scene import CameraConfig, Scene, SceneConfig

    household = load_household(HOUSEHOLD)
    out: dict[str, list[Table]] = {"bare": [], "sparse": [], "cluttered": []}
    cfg = SceneConfig(camera=CameraConfig(depth_noise=True))
    with Scene(household.instances, cfg) as scene:

        def grab(kind: str, seed: int, names: list[str]) -> Table:
            frame = scene.render(np.random.default_rng(seed))
            on = set(scene.on_table()) & set(names)
            return Table(
                frame,
                scene.segmentation(),
                scene.object_names,
                on,
                {n: scene.object_pose(n)[0] for n in on},
                {n: float(np.hypot(*scene.instances[n].half_extents[:2])) for n in on},
            )

        scene.reset()
        out["bare"].append(grab("bare", 0, []))
        for kind, seeds in (("sparse", SPARSE_SEEDS), ("cluttered", CLUTTERED_SEEDS)):
            for seed in seeds:
                arrangement = sample(household.instances, kind, seed)
                lay(scene, arrangement)
                out[kind].append(grab(kind, seed, arrangement.names))
    return out


def _recall(table: Table, found: Proposals) -> float:
    boxes, counts = visible_boxes(table.seg, table.names)
    targets = {
        n: b for n, b in boxes.items() if n in table.on_table and counts[n] >= VISIBLE_PIXELS
    }
    assert targets, "the scene should have visible objects"
    return len(match(found.boxes, targets, IOU)) / len(targets)


@pytest.mark.parametrize(
    "kind, bar", [("sparse", MIN_RECALL_SPARSE), ("cluttered", MIN_RECALL_CLUTTERED)]
)
def test_proposals_match_the_truth_boxes(
    tables: dict[str, list[Table]], kind: str, bar: float
) -> None:
    recalls = []
    for table in tables[kind]:
        found = propose(table.frame)
        recalls.append(_recall(table, found))
        assert recalls[-1] >= MIN_RECALL_ANY_SCENE, f"{kind}: recall {recalls[-1]:.2f} in a scene"
        # Every proposal is on an object: no box on the bare table or on the arm.
        for p in found:
            assert np.mean(table.seg[p.mask] >= 0) > 0.5, f"proposal {p.box} is not on an object"
    assert np.mean(recalls) >= bar, (
        f"{kind}: mean recall {np.mean(recalls):.2f} < {bar} ({recalls})"
    )


def test_the_bare_table_has_no_proposal(tables: dict[str, list[Table]]) -> None:
    found = propose(tables["bare"][0].frame)
    assert len(found) == 0, f"proposals on an empty table: {found.boxes}"
    # The table top is z = 0 in the world frame; the plane fit finds it to within a few mm.
    assert found.plane.normal[2] > 0.999
    assert abs(found.plane.offset) < 0.003


def test_the_arm_at_home_is_not_proposed(tables: dict[str, list[Table]]) -> None:
    table = tables["bare"][0]
    world = table.frame.points_world()
    arm_pixels = int(np.count_nonzero(world[:, 2] > ARM_LIFT))
    assert arm_pixels > 5000, "the arm at home should be in view"
    assert len(propose(table.frame)) == 0
    # The guards are what keeps it out: without the robot keep-out and the table-edge test
    # the resting arm is proposed.
    unguarded = ProposalConfig(keepout_radius=0.0, max_outside=1.0)
    assert len(propose(table.frame, unguarded)) > 0


def test_points_in_box_are_the_object_above_the_table(tables: dict[str, list[Table]]) -> None:
    table = tables["sparse"][0]
    plane = find_table_plane(table.frame)
    boxes, counts = visible_boxes(table.seg, table.names)
    checked = 0
    for name in sorted(table.on_table):
        if counts.get(name, 0) < VISIBLE_PIXELS:
            continue
        pts = points_in_box(table.frame, boxes[name], plane, largest=True)
        assert pts.shape[1] == 3 and len(pts) > 50, name
        # The table is removed: only an object's very base (and noise) is this close to it.
        low = np.mean(plane.height(pts) < MIN_HEIGHT / 2)
        assert low < 0.03, f"{name}: {low:.1%} of the points lie on the table"
        near = np.hypot(*(pts[:, :2] - table.positions[name][:2]).T) < table.reach[name] + 0.01
        assert near.mean() > 0.95, f"{name}: {near.mean():.2f} of the points are on it"
        checked += 1
    assert checked >= 3
    # A box on the bare table holds no object point.
    bare = tables["bare"][0].frame
    empty = points_in_box(bare, (300, 150, 360, 200), find_table_plane(bare))
    assert empty.shape == (0, 3)


def test_same_frame_same_proposals(tables: dict[str, list[Table]]) -> None:
    frame = tables["cluttered"][0].frame
    a, b = propose(frame), propose(frame)
    assert a.plane == b.plane
    assert [(p.box, p.score, p.height) for p in a] == [(p.box, p.score, p.height) for p in b]
    assert all(np.array_equal(p.points, q.points) for p, q in zip(a, b, strict=True))
    assert [p.score for p in a] == sorted((p.score for p in a), reverse=True)


_PROPOSE_SAVED = """
import json, sys
import numpy as np
from skills.proposals import propose
from skills.protocol import Intrinsics, RGBDFrame
z = np.load(sys.argv[1])
k = Intrinsics(*[float(v) if i > 1 else int(v) for i, v in enumerate(z["k"])])
found = propose(RGBDFrame(z["rgb"], z["depth"], k, z["pose"]))
print(json.dumps([list(found.plane.normal), found.plane.offset, found.boxes,
                  [p.score for p in found]]))
"""


def test_same_frame_same_proposals_in_another_process(
    tables: dict[str, list[Table]], tmp_path: Path
) -> None:
    """open3d's RANSAC runs on several threads: the answer must not depend on their timing."""
    f = tables["cluttered"][1].frame
    k = f.intrinsics
    path = tmp_path / "frame.npz"
    np.savez(path, rgb=f.rgb, depth=f.depth, pose=f.T_world_camera,
             k=np.array([k.width, k.height, k.fx, k.fy, k.cx, k.cy]))  # fmt: skip
    runs = [
        subprocess.run(
            [sys.executable, "-c", _PROPOSE_SAVED, str(path)],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).parents[2],
        ).stdout
        for _ in range(2)
    ]
    assert json.loads(runs[0]) == json.loads(runs[1])


def test_proposal_fields(tables: dict[str, list[Table]]) -> None:
    for p in propose(tables["sparse"][0].frame):
        x1, y1, x2, y2 = p.box
        v, u = np.nonzero(p.mask)
        assert (x1, y1, x2, y2) == (u.min(), v.min(), u.max() + 1, v.max() + 1)
        assert len(p.points) == int(p.mask.sum())
        assert np.allclose(p.centroid, p.points.mean(axis=0))
        assert MIN_HEIGHT < p.height < 0.4 and 0 < p.score <= 1
        assert not p.points.flags.writeable and not p.mask.flags.writeable


def _frame(depth: np.ndarray, pose: np.ndarray | None = None) -> RGBDFrame:
    h, w = depth.shape
    k = Intrinsics(w, h, 500.0, 500.0, w / 2, h / 2)
    return RGBDFrame(np.zeros((h, w, 3), np.uint8), depth, k, np.eye(4) if pose is None else pose)


def test_garbage_input_is_refused_with_a_clear_error(tables: dict[str, list[Table]]) -> None:
    with pytest.raises(ValueError, match="no valid pixel"):
        propose(_frame(np.zeros((48, 64), np.float32)))
    nan = np.full((48, 64), 1.0, np.float32)
    nan[3, 4] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        propose(_frame(nan))
    with pytest.raises(ValueError, match="negative"):
        propose(_frame(np.full((48, 64), -1.0, np.float32)))
    with pytest.raises(ValueError, match="depth must be"):
        RGBDFrame(
            np.zeros((48, 64, 3), np.uint8),
            np.ones((48, 63), np.float32),
            Intrinsics(64, 48, 500.0, 500.0, 32, 24),
            np.eye(4),
        )
    frame = _frame(np.ones((48, 64), np.float32))
    object.__setattr__(frame, "depth", np.ones((48, 63), np.float32))  # bypass the dataclass
    with pytest.raises(ValueError, match="depth must be"):
        propose(frame)
    with pytest.raises(TypeError, match="RGBDFrame"):
        propose(np.ones((48, 64)))  # type: ignore[arg-type]
    real = tables["sparse"][0].frame
    plane = find_table_plane(real)
    for box in [(10, 10, 10, 40), (700, 10, 800, 40), (1, 2, 3), ("a", 1, 2, 3)]:
        with pytest.raises(ValueError, match="box"):
            points_in_box(real, box, plane)  # type: ignore[arg-type]


def test_no_table_in_view_says_so() -> None:
    # A camera looking level at a wall 1 m away: a plane, but a vertical one.
    look_along_x = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    pose = np.eye(4)
    pose[:3, :3] = look_along_x
    pose[:3, 3] = (0.0, 0.0, 1.0)
    with pytest.raises(NoTablePlaneError, match="no table in view"):
        propose(_frame(np.full((120, 160), 1.0, np.float32), pose))


def test_without_a_pose_the_largest_plane_faces_the_camera() -> None:
    # A fronto-parallel plane 1.2 m ahead, pose unknown (identity): the plane is z = 1.2 in the
    # camera frame with its normal towards the camera.
    plane = find_table_plane(_frame(np.full((120, 160), 1.2, np.float32)))
    assert isinstance(plane, Plane)
    assert plane.normal[2] < -0.999
    assert plane.height(np.zeros(3)) == pytest.approx(1.2, abs=1e-3)


def test_a_toothbrush_lying_at_an_angle_is_one_proposal() -> None:
    # A long thin top (17 mm across) at an angle: noise can break its plateau in two and the
    # halves must be put together again (`_seamless`; the convexity of the two is measured
    # in grid cells, so a thin diagonal object is not penalised by its staircase edges).
    os.environ.setdefault("MUJOCO_GL", "egl")
    pytest.importorskip("mujoco")
    import math

    from world.household import load_household
    from world.scene import CameraConfig, Scene, SceneConfig

    household = load_household(HOUSEHOLD)
    brushes = [i.name for i in household.instances if i.name.startswith("toothbrush")]
    cfg = SceneConfig(camera=CameraConfig(depth_noise=True))
    found_all = []
    with Scene(household.instances, cfg) as scene:
        for k, (x, y, yaw) in enumerate(
            [(0.33, 0.12, 0.5), (0.30, -0.12, 1.1), (0.38, 0.05, 2.0), (0.27, 0.2, 2.6),
             (0.36, -0.2, 0.9), (0.31, 0.0, 2.3)]
        ):  # fmt: skip
            scene.reset()
            name = brushes[k % len(brushes)]
            scene.set_object_pose(name, (x, y, 0.003), (math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)))
            scene.step(0.5)
            frame = scene.render(np.random.default_rng(k))
            boxes, _ = visible_boxes(scene.segmentation(), scene.object_names)
            found = propose(frame)
            found_all.append(len(match(found.boxes, {name: boxes[name]}, IOU)) == 1)
    assert all(found_all), found_all


def test_convexity_is_measured_in_cells_at_any_turn() -> None:
    import math

    from skills.proposals import CONVEX_UNION, _solidity

    cols, cell = 600, 0.003

    def cells(points) -> np.ndarray:
        return np.unique([int(y / cell) * cols + int(x / cell) for x, y in points])

    def strip(angle: float, width: float, length: float = 0.2):
        a = math.radians(angle)
        return [(0.9 + s * math.cos(a) - t * math.sin(a), 0.9 + s * math.sin(a) + t * math.cos(a))
                for s in np.arange(-length / 2, length / 2, cell / 2)
                for t in np.arange(-width / 2, width / 2, cell / 2)]  # fmt: skip

    def disc(x: float, y: float, r: float):
        steps = np.arange(-r, r, cell / 2)
        return [(x + u, y + v) for u in steps for v in steps if u * u + v * v <= r * r]

    for angle in (0, 20, 30, 60, 80):
        assert _solidity(cells(strip(angle, 0.017)), cols) >= CONVEX_UNION, angle
    two_cans = cells(disc(0.9, 0.9, 0.033) + disc(0.966, 0.9, 0.033))
    assert _solidity(two_cans, cols) < CONVEX_UNION


def test_a_tube_standing_against_a_mug_is_its_own_proposal() -> None:
    # A standing tube's top is smaller than a mug's handle (a few cm^2), so as a "small
    # fragment" it was merged into the mug or the sponge it touched; it rises several cm
    # above them, which a handle never does (`PART_RISE`). Layouts of two grasp-benchmark
    # tables (kim, cluttered, seeds 41 and 49) moved about the table; the pill bottle beside
    # them must keep its cap.
    import math

    os.environ.setdefault("MUJOCO_GL", "egl")
    pytest.importorskip("mujoco")

    from world.household import load_household
    from world.scene import CameraConfig, Scene, SceneConfig

    def quat(yaw: float) -> tuple[float, float, float, float]:
        return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))

    household = load_household(HOUSEHOLD)
    tube, bottle = "cosmetics_tube_02", "pill_bottle_03"
    layouts = [("mug_05", 2.93, (0.046, 0.033)), ("sponge_01", -0.49, (0.071, 0.010))]
    cfg = SceneConfig(camera=CameraConfig(depth_noise=True))
    found, without_rule = [], []
    with Scene(household.instances, cfg) as scene:
        for k, ((other, yaw, (dx, dy)), (x, y)) in enumerate(
            (layout, at) for layout in layouts for at in [(0.38, 0.11), (0.30, -0.10), (0.26, 0.14)]
        ):
            scene.reset()
            scene.set_object_pose(other, (x, y, 0.0), quat(yaw))
            scene.set_object_pose(tube, (x + dx, y + dy, 0.0), quat(-0.7))
            scene.set_object_pose(bottle, (x - 0.14, y, 0.0))
            scene.step(0.5)
            frame = scene.render(np.random.default_rng(k))
            boxes, _ = visible_boxes(scene.segmentation(), scene.object_names)
            want = {n: boxes[n] for n in (tube, other, bottle)}
            found.append(len(match(propose(frame).boxes, want, IOU)))
            old = ProposalConfig(part_rise=np.inf)  # the rule off: the tube is a "part"
            without_rule.append(len(match(propose(frame, old).boxes, want, IOU)))
    # Never worse, and better on several layouts. (Where the tube is mostly hidden behind
    # the mug its visible top still comes apart in pieces: not every layout is solved.)
    assert all(a >= b for a, b in zip(found, without_rule, strict=True)), (found, without_rule)
    assert sum(a > b for a, b in zip(found, without_rule, strict=True)) >= 2, (found, without_rule)
    assert sum(n == 3 for n in found) >= 4, found
