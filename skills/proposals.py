"""Object proposals from one RGB-D frame: the table plane, what stands on it, as 2D boxes.

This is the paper's "detector" (Sec. III-A; theirs is bottom-up attention) rebuilt from
geometry, so it works on any RGB-D frame with intrinsics and a camera pose (a real D435 too):

1. the table: open3d RANSAC (1 cm, as in the paper, Sec. III-E) on a voxel-downsampled cloud;
   the highest large, roughly horizontal plane below the camera (floors lie under tables);
   without a camera pose (identity), the largest plane; refitted on all its inlier pixels;
2. what stands on it: pixels between `min_height` and `max_height` above the plane (on a
   noise-smoothed height map), above the table's area (the convex hull of its inliers),
   outside the robot's keep-out cylinder, linked into image clusters where neighbouring pixels
   have no depth step; clusters that reach past the table's edge (an arm) are dropped;
3. touching objects are split on a top-down height map: each object's top is a plateau and
   neighbours meet at a height step (a "wall"); fragments that are small, enclosed by one
   neighbour or that make it convex are merged back (a handle, a cap, a button panel), and
   so are two halves of one plateau that noise cut apart (no step along a seam that runs
   across them: a toothbrush's handle);
4. each segment of at least `min_pixels` becomes a `Proposal` with its pixel box and mask.

Limits (measured by `pga bench proposals`): touching objects of the same height whose tops
are flush (two wallets side by side) stay one proposal; an object seen in two pieces around
an occluder gives two. `points_in_box` turns a box (e.g. the grounded one) back into 3D points
with the table removed, for grasping. Nothing here knows the simulation.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple, overload

import numpy as np

from skills.errors import PgaError
from skills.protocol import RGBDFrame

log = logging.getLogger(__name__)

Box = tuple[int, int, int, int]  # (x1, y1, x2, y2) [px]; x2, y2 exclusive

# -- named constants (defaults of ProposalConfig), each with where it comes from -------------
RANSAC_DISTANCE = 0.01  # [m] plane inlier distance: the paper's RANSAC threshold (Sec. III-E)
RANSAC_ITERATIONS = 300  # RANSAC trials per plane; ~1e-9 miss odds for a 30 % inlier plane
RANSAC_SEED = 0  # open3d's global RNG seed, set before each call: same frame -> same plane
# 1.0 turns off open3d's adaptive early stop: with it, which trials ran depended on thread
# timing and the plane differed from run to run (measured: 2 of 8 frames) despite the seed.
RANSAC_PROBABILITY = 1.0
VOXEL_SIZE = 0.02  # [m] downsampling for RANSAC: 2 cm keeps a 80 x 60 cm table at ~1200 voxels
MAX_PLANE_ROUNDS = 6  # planes tried before giving up (floor, walls, table sides, table)
MIN_PLANE_AREA = 0.06  # [m^2] a table top is at least ~25 x 25 cm; larger than any object top
MAX_PLANE_TILT_DEG = 15.0  # [deg] a table is within this of horizontal (world +z up)
TABLE_PIECE = 0.05  # a piece of the table in the image has >= 5 % of the largest piece's pixels
REFINE_SIGMAS = 3.0  # refit the plane on inliers within this many residual std devs
REFINE_POINTS = 20000  # inliers used by the refit: plenty for a 3-parameter fit
MIN_HEIGHT = 0.004  # [m] lowest object surface: keys are 6.5 mm; D435 noise is ~3 mm at 1 m
MAX_HEIGHT = 0.40  # [m] tallest object: the catalog's are <= 25 cm; a 40 cm cap as briefed
SMOOTH_PX = 5  # [px] box filter of the height map: 5x5 cuts D435-like noise ~5x
LINK_DEPTH = 0.012  # [m] neighbours farther apart than this along the ray are not linked
LINK_DEPTH_REL = 0.01  # plus this fraction of the depth (noise grows with z^2)
MIN_PIXELS = 60  # [px] smallest proposal: keys at 1.3 m cover ~400 px; noise specks < 30
MAX_OUTSIDE = 0.15  # a cluster with more than this fraction off the table is not on it
# [m] points nearer than this to the world z axis are the robot (the world origin is the arm's
# base by the robot interface): the Gen3 Lite at `home` stays within 0.11 m of it over the
# table, and the arm cannot pick nearer than ~0.15 m anyway (shared/ref/gen3_lite.md). 0: off.
KEEPOUT_RADIUS = 0.15
HULL_MARGIN = 0.01  # [m] slack of the table-area test (plane inliers thin out at the edge)
GRID_CELL = 0.003  # [m] top-down height map cell: ~ the pixel footprint at 1.3 m (2-3 mm)
SPLIT_STEP = 0.004  # [m] a height step this big between cells parts two objects (> 3x noise)
WALL_RANGE = 0.003  # [m] a cell whose 3x3 neighbourhood spans more height is on a wall (a
#                    step, or the ramp smoothing makes of it); ~4 sigma of the top noise
WALL_PASSES = 3  # wall cells join a neighbouring segment over this many 1-cell growth steps
MERGE_REACH = 2  # [cells] fragments this close count as touching (edge dropout leaves holes)
MIN_PART_AREA = 0.0008  # [m^2] smaller top-down fragments are parts (8 cm^2: a mug handle)
PART_RISE = 0.02  # [m] ... unless their top rises this much above the neighbour's: a handle
# is below its mug's rim, but a tube standing against a mug (its top ~7 cm^2) is not a part of
# it. Chosen on other tables than the benchmark's (seed 3, 90 cluttered + 90 heterogeneous):
# cluttered recall 84.6 -> 88.0 %, heterogeneous unchanged; 1 cm found 3 more but split
# more objects in two (heterogeneous precision 97.7 -> 96.4 %), 3 and 4.5 cm found fewer.
ENCLOSED_FRAC = 0.5  # a fragment sharing more than this of its outline with one neighbour is
#                      part of it (a cap inside a bottle's shoulder)
MAX_FRAGMENT_AREA = 0.004  # [m^2] a segment up to 40 cm^2 (a phone is ~100) may be a part
CONVEX_UNION = 0.95  # ... of its neighbour when the two together are this convex from above
SEAMLESS_UNION = 0.75  # ... or this convex with no height step between them (`_seamless`)
SEAM_ACROSS = 0.6  # the seam of one plateau cut in two runs this much of its width
SCORE_PIXELS = 300.0  # [px] proposal score saturates over this size (1 - exp(-n / 300))
SCORE_HEIGHT = 0.005  # [m] and over this much height above `min_height`


class NoTablePlaneError(PgaError):
    """No horizontal surface large enough to be a table is in view."""


@dataclass(frozen=True)
class ProposalConfig:
    """Thresholds of `propose`; defaults are the named module constants above."""

    ransac_distance: float = RANSAC_DISTANCE
    ransac_iterations: int = RANSAC_ITERATIONS
    ransac_seed: int = RANSAC_SEED
    voxel_size: float = VOXEL_SIZE
    min_plane_area: float = MIN_PLANE_AREA
    max_plane_tilt_deg: float = MAX_PLANE_TILT_DEG
    min_height: float = MIN_HEIGHT
    max_height: float = MAX_HEIGHT
    smooth_px: int = SMOOTH_PX
    link_depth: float = LINK_DEPTH
    link_depth_rel: float = LINK_DEPTH_REL
    min_pixels: int = MIN_PIXELS
    max_outside: float = MAX_OUTSIDE
    keepout_radius: float = KEEPOUT_RADIUS
    grid_cell: float = GRID_CELL
    split_step: float = SPLIT_STEP
    wall_range: float = WALL_RANGE
    min_part_area: float = MIN_PART_AREA
    part_rise: float = PART_RISE
    enclosed_frac: float = ENCLOSED_FRAC
    max_fragment_area: float = MAX_FRAGMENT_AREA
    convex_union: float = CONVEX_UNION
    seamless_union: float = SEAMLESS_UNION
    seam_across: float = SEAM_ACROSS
    # Optional world-frame workspace box ((x0, y0, z0), (x1, y1, z1)) [m]: points outside it
    # are ignored. None: the table's area decides.
    workspace: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None

    def __post_init__(self) -> None:
        if not 0 < self.min_height < self.max_height:
            raise ValueError(f"need 0 < min_height < max_height, got {self}")
        if self.smooth_px < 1 or self.min_pixels < 1 or self.ransac_iterations < 1:
            raise ValueError(f"smooth_px, min_pixels and ransac_iterations must be >= 1: {self}")


@dataclass(frozen=True)
class Plane:
    """The plane n . p + offset = 0 (world frame); `normal` is unit and points up, off the
    table towards the camera, so `height` is positive above the table."""

    normal: tuple[float, float, float]
    offset: float  # [m]

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or abs(np.linalg.norm(n) - 1) > 1e-6:
            raise ValueError(f"plane normal must be a finite unit 3-vector, got {self.normal}")

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [m] of (..., 3) points above the plane."""
        return np.asarray(points) @ np.asarray(self.normal) + self.offset


@dataclass(frozen=True, eq=False)
class Proposal:
    """One object standing on the table, as seen in one frame.

    box: (x1, y1, x2, y2) [px], x2/y2 exclusive (like `Scene.truth_boxes`). mask: (H, W)
    bool, the object's pixels. points: (N, 3) world-frame points [m] of those pixels.
    centroid [m], height [m] above the table (98th percentile of the points), score in (0, 1]:
    how sure the geometry is that this is an object (size and height above the noise).
    """

    box: Box
    mask: np.ndarray
    points: np.ndarray
    centroid: tuple[float, float, float]
    height: float
    score: float

    @property
    def area(self) -> int:
        """Box area [px^2]."""
        x1, y1, x2, y2 = self.box
        return (x2 - x1) * (y2 - y1)


@dataclass(frozen=True)
class Proposals(Sequence[Proposal]):
    """What `propose` found: the table plane and the proposals, best score first."""

    plane: Plane
    items: tuple[Proposal, ...] = field(default=())

    def __len__(self) -> int:
        return len(self.items)

    @overload
    def __getitem__(self, i: int) -> Proposal: ...

    @overload
    def __getitem__(self, i: slice) -> tuple[Proposal, ...]: ...

    def __getitem__(self, i: int | slice) -> Proposal | tuple[Proposal, ...]:
        return self.items[i]

    def __iter__(self) -> Iterator[Proposal]:
        return iter(self.items)

    @property
    def boxes(self) -> list[Box]:
        return [p.box for p in self.items]


# -- input checks ------------------------------------------------------------------------------
def _check_frame(frame: RGBDFrame) -> np.ndarray:
    """The frame's depth as float64 [m], after checks that say what is wrong."""
    if not isinstance(frame, RGBDFrame):
        raise TypeError(f"expected an RGBDFrame, got {type(frame).__name__}")
    depth = np.asarray(frame.depth)
    if depth.ndim != 2 or depth.shape != (frame.intrinsics.height, frame.intrinsics.width):
        raise ValueError(f"depth must be (H, W) matching the intrinsics, got {depth.shape}")
    if not np.issubdtype(depth.dtype, np.floating):
        raise ValueError(f"depth must be float metres, got {depth.dtype} (scale integer depth)")
    bad = ~np.isfinite(depth)
    if bad.any():
        raise ValueError(
            f"depth has {int(bad.sum())} NaN/inf pixels; mark pixels without a reading with 0"
        )
    if (depth < 0).any():
        raise ValueError("depth has negative values; depth is metres along the optical axis")
    if not (depth > 0).any():
        raise ValueError("depth has no valid pixel (all zero): is the depth stream running?")
    pose = np.asarray(frame.T_world_camera, dtype=float)
    rot = pose[:3, :3]
    if not np.all(np.isfinite(pose)) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-4):
        raise ValueError("T_world_camera must be a finite rigid transform (orthonormal rotation)")
    return depth.astype(np.float64)


def _world_points(frame: RGBDFrame, depth: np.ndarray) -> np.ndarray:
    """(H, W, 3) world points [m] of every pixel (meaningless where depth == 0)."""
    k = frame.intrinsics
    h, w = depth.shape
    u = (np.arange(w, dtype=np.float64) - k.cx) / k.fx
    v = (np.arange(h, dtype=np.float64) - k.cy) / k.fy
    cam = np.empty((h, w, 3))
    cam[..., 0] = u[None, :] * depth
    cam[..., 1] = v[:, None] * depth
    cam[..., 2] = depth
    pose = np.asarray(frame.T_world_camera, dtype=float)
    return cam @ pose[:3, :3].T + pose[:3, 3]


# -- the table plane ---------------------------------------------------------------------------
def find_table_plane(frame: RGBDFrame, config: ProposalConfig | None = None) -> Plane:
    """The table's plane in `frame` (world frame); `NoTablePlaneError` when none is in view."""
    cfg = config or ProposalConfig()
    depth = _check_frame(frame)
    return _table_plane(frame, _world_points(frame, depth), depth > 0, cfg)[0]


def _table_plane(
    frame: RGBDFrame, world: np.ndarray, valid: np.ndarray, cfg: ProposalConfig
) -> tuple[Plane, np.ndarray]:
    """The table plane and its (H, W) inlier mask (one connected surface in the image)."""
    import open3d as o3d

    pose = np.asarray(frame.T_world_camera, dtype=float)
    cam = pose[:3, 3]
    know_up = not np.allclose(pose, np.eye(4))
    up = np.array([0.0, 0.0, 1.0])
    cos_tilt = np.cos(np.radians(cfg.max_plane_tilt_deg))

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(world[valid]))
    down = np.asarray(cloud.voxel_down_sample(cfg.voxel_size).points)
    min_inliers = max(3, int(cfg.min_plane_area / cfg.voxel_size**2))
    best: tuple[np.ndarray, float] | None = None
    for _ in range(MAX_PLANE_ROUNDS):
        if len(down) < min_inliers:
            break
        sub = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(down))
        o3d.utility.random.seed(cfg.ransac_seed)  # before each call: same frame, same plane
        model, inliers = sub.segment_plane(
            cfg.ransac_distance, 3, cfg.ransac_iterations, probability=RANSAC_PROBABILITY
        )
        if len(inliers) < min_inliers:
            break
        n = np.asarray(model[:3], dtype=float)
        d = float(model[3] / np.linalg.norm(n))
        n = n / np.linalg.norm(n)
        if not know_up:  # no pose: the largest plane, facing the camera
            best = (n, d) if n @ cam + d > 0 else (-n, -d)
            break
        if n @ up < 0:
            n, d = -n, -d
        if n @ up < cos_tilt or n @ cam + d <= 0:  # not horizontal, or above the camera
            down = np.delete(down, inliers, axis=0)
            continue
        best = (n, d)
        # A table may stand on this floor: search again, higher than any object on it could
        # reach (a horizontal plane lower than that is object tops, not a table).
        down = down[down @ n + d > cfg.max_height]
    if best is None:
        raise NoTablePlaneError(
            "no table in view: found no roughly horizontal plane of at least "
            f"{cfg.min_plane_area:.2f} m^2 below the camera. Point the camera at the table "
            "and check that the camera pose T_world_camera is right."
        )
    return _refine_plane(best[0], best[1], world, valid, cfg)


def _refine_plane(
    n: np.ndarray, d: float, world: np.ndarray, valid: np.ndarray, cfg: ProposalConfig
) -> tuple[Plane, np.ndarray]:
    """Least-squares refit on the full-resolution inliers: sub-millimetre offset."""
    from scipy import ndimage as ndi

    inl = valid & (np.abs(world @ n + d) < cfg.ransac_distance)
    labels, count = ndi.label(inl)
    if count > 1:  # drop small coincidental patches; objects may cut the table in pieces
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        inl = (sizes >= TABLE_PIECE * sizes.max())[labels]
    for _ in range(2):
        p = world[inl]
        p = p[:: max(1, len(p) // REFINE_POINTS)]
        c = p.mean(axis=0)
        _, vecs = np.linalg.eigh(np.cov((p - c).T))
        nn = vecs[:, 0] if vecs[:, 0] @ n > 0 else -vecs[:, 0]
        dd = -float(nn @ c)
        sigma = max(float(np.std(p @ nn + dd)), 1e-4)
        inl &= np.abs(world @ nn + dd) < REFINE_SIGMAS * sigma
        n, d = nn, dd
    return Plane((float(n[0]), float(n[1]), float(n[2])), d), inl


# -- proposals ---------------------------------------------------------------------------------
def propose(frame: RGBDFrame, config: ProposalConfig | None = None) -> Proposals:
    """Object proposals in `frame`: the table plane and one `Proposal` per object on it."""
    cfg = config or ProposalConfig()
    st = _standing(frame, cfg)
    items: list[Proposal] = []
    if st.idx.size:
        seg = _segment(st, cfg)
        for group in _groups_of(seg):
            if group.size >= cfg.min_pixels:
                items.append(_proposal(np.sort(st.idx[group]), st.world, st.height, cfg))
    items.sort(key=lambda p: (-p.score, p.box))
    return Proposals(st.plane, tuple(items))


class _Standing(NamedTuple):
    """What stands on the table in one frame (intermediate result of `propose`)."""

    plane: Plane
    world: np.ndarray  # (H, W, 3) [m] world points of every pixel
    height: np.ndarray  # (H, W) [m] above the plane (0 where depth is missing)
    idx: np.ndarray  # (N,) flat indices of the pixels standing on the table
    cluster: np.ndarray  # (N,) their image cluster (no depth step inside one)
    hmed: np.ndarray  # (N,) their 3x3-median height [m]


def _standing(frame: RGBDFrame, cfg: ProposalConfig) -> _Standing:
    from scipy import ndimage as ndi

    depth = _check_frame(frame)
    world = _world_points(frame, depth)
    valid = depth > 0
    plane, table = _table_plane(frame, world, valid, cfg)
    height = np.where(valid, plane.height(world), 0.0)

    # Noise-smoothed height: the mean of the valid neighbours in a smooth_px window finds
    # low objects; it bleeds a tall object's height onto the table around it, so a 3x3
    # median must agree.
    k = cfg.smooth_px
    num = ndi.uniform_filter(height * valid, k, mode="nearest")
    den = ndi.uniform_filter(valid.astype(np.float64), k, mode="nearest")
    smooth = num / np.maximum(den, 1e-9)
    above = valid & (smooth > cfg.min_height) & (height < cfg.max_height)
    hmed = _median3_at(height, above)
    above &= hmed > cfg.min_height
    if cfg.keepout_radius > 0:  # the robot's own base and resting arm, around world z
        above &= np.hypot(world[..., 0], world[..., 1]) > cfg.keepout_radius
    if cfg.workspace is not None:
        lo, hi = np.asarray(cfg.workspace[0]), np.asarray(cfg.workspace[1])
        above &= np.all((world >= lo) & (world <= hi), axis=-1)
    inside = _table_area(plane, world, table, above)

    # Drop clusters that reach past the table's edge (the robot arm, a person's arm), then
    # the off-table pixels of the rest.
    pix, clu = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    for cluster in _groups(_link(above, depth, cfg)):
        on = inside.ravel()[cluster]
        if 1.0 - on.mean() <= cfg.max_outside:
            pix.append(cluster[on])
            clu.append(np.full(int(on.sum()), len(clu)))
    idx = np.concatenate(pix)
    return _Standing(plane, world, height, idx, np.concatenate(clu), hmed.ravel()[idx])


def _segment(st: _Standing, cfg: ProposalConfig) -> np.ndarray:
    """A segment id per standing pixel, from the top-down height map (`_segment_top_down`)."""
    e1, e2 = _plane_basis(st.plane)
    pts = st.world.reshape(-1, 3)[st.idx]
    g = np.floor(np.stack([pts @ e1, pts @ e2], axis=1) / cfg.grid_cell).astype(np.int64)
    g -= g.min(axis=0) - MERGE_REACH  # empty margins keep every neighbour offset in range
    rows, cols = int(g[:, 0].max()) + 1 + MERGE_REACH, int(g[:, 1].max()) + 1 + MERGE_REACH
    return _segment_top_down(g[:, 0] * cols + g[:, 1], st.cluster, st.hmed, rows, cols, cfg)


def _groups(labels: np.ndarray) -> list[np.ndarray]:
    """Flat pixel indices of each label > 0, in label order."""
    flat = labels.ravel()
    idx = np.flatnonzero(flat)
    return [idx[g] for g in _groups_of(flat[idx])]


def _groups_of(values: np.ndarray) -> list[np.ndarray]:
    """Indices into `values` of each distinct value, in value order."""
    order = np.argsort(values, kind="stable")
    cuts = np.flatnonzero(np.diff(values[order])) + 1
    return np.split(order, cuts) if order.size else []


def _median3_at(a: np.ndarray, where: np.ndarray) -> np.ndarray:
    """3x3 median of `a` at the pixels of `where` (0 elsewhere), edge pixels replicated."""
    v, u = np.nonzero(where)
    pad = np.pad(a, 1, mode="edge")
    stack = np.stack([pad[v + dy, u + dx] for dy in range(3) for dx in range(3)])
    out = np.zeros_like(a)
    out[v, u] = np.partition(stack, 4, axis=0)[4]
    return out


def _table_area(
    plane: Plane, world: np.ndarray, table: np.ndarray, where: np.ndarray
) -> np.ndarray:
    """(H, W) bool: pixels of `where` whose point lies above the table top, i.e. inside the
    convex hull of the table's inliers `table` seen along the plane normal."""
    from scipy.spatial import ConvexHull

    e1, e2 = _plane_basis(plane)
    basis = np.stack([e1, e2], axis=1)
    tp = world[table]
    hull = ConvexHull(tp[:: max(1, len(tp) // REFINE_POINTS)] @ basis)
    a, b = hull.equations[:, :2], hull.equations[:, 2]
    out = np.zeros(where.shape, dtype=bool)
    out[where] = ((world[where] @ basis) @ a.T + b).max(axis=1) <= HULL_MARGIN
    return out


def _plane_basis(plane: Plane) -> tuple[np.ndarray, np.ndarray]:
    n = np.asarray(plane.normal)
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def _link(mask: np.ndarray, depth: np.ndarray, cfg: ProposalConfig) -> np.ndarray:
    """(H, W) int labels (0 = none): 8-connected pixels of `mask` with no depth step between."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    h, w = mask.shape
    ids = np.full(mask.shape, -1, dtype=np.int64)
    n = int(mask.sum())
    ids[mask] = np.arange(n)
    rows, cols = [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = (slice(0, h - dy), slice(max(0, -dx), w - max(0, dx)))
        b = (slice(dy, h), slice(max(0, dx), w - max(0, -dx) if dx < 0 else w))
        b = (slice(dy, h), slice(max(0, dx), w + min(0, dx)))
        both = mask[a] & mask[b]
        za, zb = depth[a], depth[b]
        ok = both & (np.abs(za - zb) < cfg.link_depth + cfg.link_depth_rel * za)
        rows.append(ids[a][ok])
        cols.append(ids[b][ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), dtype=np.int8), (r, c)), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    labels = np.zeros(mask.shape, dtype=np.int64)
    labels[mask] = comp + 1
    return labels


def _segment_top_down(
    cell: np.ndarray, cid: np.ndarray, hmed: np.ndarray, rows: int, cols: int, cfg: ProposalConfig
) -> np.ndarray:
    """A segment id for each pixel (`cell`: its top-down grid cell; `cid`: its image cluster;
    `hmed`: its height [m]).

    Seen from above, each object is a plateau (or a dome) and touching objects meet at a
    height step. Nodes are (image cluster, grid cell) pairs with the highest point's height;
    nodes on a wall (a step within their 3x3 neighbourhood) are set aside, the others link to
    same-cluster neighbours closer in height than `split_step`, and wall nodes then join the
    neighbouring segment closest in height. Fragments that are small or mostly enclosed by one
    neighbour (a bottle's cap inside its shoulder, a ball's steep rim, a mug's handle, even
    when a depth step cut it off in the image) are merged into the neighbour they share the
    most edge with — a small one only when it does not rise `part_rise` above that neighbour
    (a tube standing against a mug is an object of its own).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    ncell = rows * cols
    keys, node = np.unique(cid * ncell + cell, return_inverse=True)
    nn = len(keys)
    top = np.full(nn, -np.inf)  # the highest point: a cell on an edge shows the top's height
    np.maximum.at(top, node, hmed)
    cell = keys % ncell

    # Same-cluster neighbours in the 8 directions (-1: none).
    offsets = (1, cols - 1, cols, cols + 1)
    nbr = np.full((nn, 8), -1, dtype=np.int64)
    for j, step in enumerate(offsets + tuple(-o for o in offsets)):
        pos = np.minimum(np.searchsorted(keys, keys + step), nn - 1)
        nbr[:, j] = np.where(keys[pos] == keys + step, pos, -1)
    has = nbr >= 0
    nbr_top = np.where(has, top[np.maximum(nbr, 0)], np.nan)
    # A wall: a height step or the ramp that smoothing makes of it, within one cell.
    spread = np.fmax(np.nanmax(nbr_top, axis=1, initial=-np.inf), top) - np.fmin(
        np.nanmin(nbr_top, axis=1, initial=np.inf), top
    )
    core = spread < cfg.wall_range
    link = has[:, :4] & core[:, None] & core[np.maximum(nbr[:, :4], 0)]
    link &= np.abs(nbr_top[:, :4] - top[:, None]) < cfg.split_step
    a = np.repeat(np.arange(nn), 4)[link.ravel()]
    b = nbr[:, :4].ravel()[link.ravel()]
    graph = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(nn, nn))
    _, seg = connected_components(graph, directed=False)
    # Wall nodes join the neighbouring segment closest in height, growing out from the cores.
    done = core.copy()
    for _ in range(WALL_PASSES):
        todo = np.flatnonzero(~done)
        if todo.size == 0:
            break
        cand = nbr[todo]
        ok = (cand >= 0) & done[np.maximum(cand, 0)]
        dist = np.where(ok, np.abs(nbr_top[todo] - top[todo, None]), np.inf)
        best = np.argmin(dist, axis=1)
        got = np.isfinite(dist[np.arange(todo.size), best])
        pick = cand[np.arange(todo.size), best]
        seg[todo[got]] = seg[pick[got]]
        done[todo[got]] = True
    _, seg = np.unique(seg, return_inverse=True)
    nseg = int(seg.max()) + 1
    if nseg > 1:
        seg = _merge_fragments(seg, nseg, top, cell, rows, cols, cfg)
    return seg[node]


def _merge_fragments(
    seg: np.ndarray,
    nseg: int,
    top: np.ndarray,
    cell: np.ndarray,
    rows: int,
    cols: int,
    cfg: ProposalConfig,
) -> np.ndarray:
    """Merge small or enclosed segments into the neighbour they share the most edge with.

    Adjacency is read from the top-down map (each cell shows its highest node) plus, for a
    node hidden under another one in the same cell, one edge to the segment on top.
    """
    ncell = rows * cols
    order = np.lexsort((top, cell))  # per cell, the highest node last
    last = np.ones(len(order), dtype=bool)
    last[:-1] = cell[order][1:] != cell[order][:-1]
    top_node = np.full(ncell, -1)
    top_node[cell[order][last]] = order[last]
    hidden = np.ones(len(seg), dtype=bool)
    hidden[order[last]] = False
    occ = top_node >= 0
    flat_cells = np.flatnonzero(occ)
    min_nodes = cfg.min_part_area / cfg.grid_cell**2
    # Neighbours within MERGE_REACH cells: depth dropout at edges leaves holes in the map.
    r = range(-MERGE_REACH, MERGE_REACH + 1)
    steps = [dr * cols + dc for dr in r for dc in r if (dr, dc) != (0, 0)]
    max_frag = cfg.max_fragment_area / cfg.grid_cell**2
    rejected: set[tuple[int, int, int, int]] = set()
    while True:
        cellseg = np.full(ncell, -1)
        cellseg[occ] = seg[top_node[occ]]
        pa, pb = [], []
        for step in steps:
            nb = cellseg[flat_cells + step]
            pa.append(cellseg[flat_cells])
            pb.append(nb)
        pa.append(seg[hidden])
        pb.append(cellseg[cell[hidden]])
        sa, sb = np.concatenate(pa), np.concatenate(pb)
        perim = np.bincount(sa[sa != sb], minlength=nseg).astype(float)
        pair = (sa != sb) & (sb >= 0)
        pk, cnt = np.unique(sa[pair] * nseg + sb[pair], return_counts=True)
        if pk.size == 0:
            return seg
        ps, pt = pk // nseg, pk % nseg
        o = np.lexsort((-pt, cnt))  # ascending count: the last write per segment is the max
        best_cnt = np.zeros(nseg)
        best_dst = np.full(nseg, -1)
        best_cnt[ps[o]] = cnt[o]
        best_dst[ps[o]] = pt[o]
        area = np.bincount(seg, minlength=nseg)
        cs = cellseg[flat_cells]
        cell_top = top[top_node[flat_cells]]
        seg_top = _median_by(cs, cell_top, nseg)
        rises = seg_top - seg_top[np.maximum(best_dst, 0)] > cfg.part_rise
        enclosed = best_cnt > cfg.enclosed_frac * np.maximum(perim, 1)
        want = (best_dst >= 0) & (area > 0)
        want &= ((area < min_nodes) & ~rises) | enclosed
        # A fragment that makes its neighbour whole: together nearly convex, seen from above
        # (a remote's button panel, a wallet's flap, a toothbrush's head).
        frag = (best_dst >= 0) & ~want & (area > 0) & (area < max_frag)
        frag &= (area <= area[np.maximum(best_dst, 0)]) & ~rises
        for s_ in np.flatnonzero(frag):
            t_ = int(best_dst[s_])
            key = (int(s_), t_, int(area[s_]), int(area[t_]))
            if key in rejected:
                continue
            solid = _solidity(flat_cells[(cs == s_) | (cs == t_)], cols)
            if solid >= cfg.convex_union or (
                solid >= cfg.seamless_union
                and _seamless(flat_cells, cs, int(s_), t_, cell_top, cols, cfg)
            ):
                want[s_] = True
            else:
                rejected.add(key)
        if not want.any():
            return seg
        stable = want & ~want[np.maximum(best_dst, 0)]
        if stable.any():
            chosen = np.flatnonzero(stable)
        else:  # fragments that want each other: the smallest goes first
            chosen = np.array([int(np.argmin(np.where(want, area, np.inf)))])
        remap = np.arange(nseg)
        remap[chosen] = best_dst[chosen]
        seg = remap[seg]


def _median_by(groups: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """The median of `values` per group id in [0, n) (NaN for a group without values)."""
    out = np.full(n, np.nan)
    for rows in _groups_of(groups):
        if groups[rows[0]] >= 0:
            out[groups[rows[0]]] = float(np.median(values[rows]))
    return out


def _seamless(
    cells: np.ndarray,
    cellseg: np.ndarray,
    s: int,
    t: int,
    height: np.ndarray,
    cols: int,
    cfg: ProposalConfig,
) -> bool:
    """Whether segments `s` and `t` (of the top-down `cells`, `cellseg` their segments,
    `height` their tops) are one plateau cut in two by noise: their tops within `split_step`
    of each other and of the seam, and the seam running across at least `seam_across` of the
    narrower one's width. A long thin top (a toothbrush's handle, 5 cells across) can lose
    its middle to the wall test; two cans that touch meet along a cell or two only.
    """
    in_s, in_t = cellseg == s, cellseg == t
    steps = np.array([1, -1, cols, -cols])
    seam_s = np.isin(cells[in_s, None] + steps, cells[in_t]).any(axis=1)
    seam_t = np.isin(cells[in_t, None] + steps, cells[in_s]).any(axis=1)
    if seam_s.sum() < 2 or seam_t.sum() < 2:
        return False
    hs, ht = float(np.median(height[in_s])), float(np.median(height[in_t]))
    seam = np.r_[height[in_s][seam_s], height[in_t][seam_t]]
    if abs(hs - ht) >= cfg.split_step or min(hs, ht) - float(np.median(seam)) >= cfg.split_step:
        return False

    def width(sel: np.ndarray) -> float:  # [cells] across the segment's minor axis
        rc = np.column_stack([cells[sel] // cols, cells[sel] % cols]).astype(float)
        if len(rc) < 3:
            return 1.0
        return math.sqrt(12.0 * max(float(np.linalg.eigvalsh(np.cov(rc.T))[0]), 0.0)) + 1.0

    return max(seam_s.sum(), seam_t.sum()) >= cfg.seam_across * min(width(in_s), width(in_t))


def _solidity(cells: np.ndarray, cols: int) -> float:
    """The set of grid cells over the grid cells inside their convex hull (1: convex), after
    a closing (sampling holes) and an opening (stray cells) of the top-down mask.

    Both sides are counted in cells: a convex shape on the grid covers the cells its hull
    covers, at any turn. (Measuring the hull's area instead penalised thin objects lying at
    an angle — a toothbrush at 30 degrees scored 0.84 — by the staircase of their edges.)
    """
    from scipy import ndimage as ndi
    from scipy.spatial import ConvexHull, Delaunay, QhullError

    r, c = cells // cols, cells % cols
    mask = np.zeros((int(r.max() - r.min()) + 5, int(c.max() - c.min()) + 5), dtype=bool)
    mask[r - r.min() + 2, c - c.min() + 2] = True
    square = np.ones((3, 3), dtype=bool)
    mask = ndi.binary_opening(ndi.binary_closing(mask, square), square)
    pts = np.argwhere(mask).astype(float)
    if len(pts) < 3:
        return 1.0
    try:
        hull = Delaunay(pts[ConvexHull(pts).vertices])
    except QhullError:  # all on one line: convex
        return 1.0
    inside = hull.find_simplex(np.argwhere(np.ones_like(mask)).astype(float), tol=1e-9) >= 0
    return float(len(pts) / max(int(inside.sum()), 1))


def _proposal(
    idx: np.ndarray, world: np.ndarray, height: np.ndarray, cfg: ProposalConfig
) -> Proposal:
    h, w = height.shape
    v, u = np.divmod(idx, w)
    mask = np.zeros((h, w), dtype=bool)
    mask.ravel()[idx] = True
    mask.setflags(write=False)
    pts = world.reshape(-1, 3)[idx]
    pts.setflags(write=False)
    top = float(np.percentile(height.ravel()[idx], 98))
    score = (1.0 - np.exp(-idx.size / SCORE_PIXELS)) * (
        1.0 - np.exp(-max(top - cfg.min_height, 0.0) / SCORE_HEIGHT)
    )
    c = pts.mean(axis=0)
    return Proposal(
        box=(int(u.min()), int(v.min()), int(u.max()) + 1, int(v.max()) + 1),
        mask=mask,
        points=pts,
        centroid=(float(c[0]), float(c[1]), float(c[2])),
        height=top,
        score=float(score),
    )


# -- box -> points -----------------------------------------------------------------------------
def points_in_box(
    frame: RGBDFrame,
    box: Sequence[int],
    plane: Plane,
    *,
    min_height: float = MIN_HEIGHT,
    max_height: float = MAX_HEIGHT,
    largest: bool = False,
) -> np.ndarray:
    """World points (N, 3) [m] of the pixels in `box` (x1, y1, x2, y2) [px] that stand on the
    table `plane`: the table is removed like `propose` does (height above the plane on the
    noise-smoothed map between `min_height` and `max_height` [m]).

    With `largest`, only the biggest depth-connected piece is kept (a neighbour reaching into
    the box is dropped). Empty (0, 3) when nothing in the box stands on the table.
    """
    from scipy import ndimage as ndi

    depth = _check_frame(frame)
    if not isinstance(plane, Plane):
        raise TypeError(f"plane must be a Plane (from propose or find_table_plane), got {plane!r}")
    x1, y1, x2, y2 = _check_box(box, frame)
    # Work on the box plus a margin so that the smoothing sees the same neighbours.
    m = SMOOTH_PX
    ys, xs = slice(max(0, y1 - m), y2 + m), slice(max(0, x1 - m), x2 + m)
    sub_depth = depth[ys, xs]
    valid = sub_depth > 0
    world = _world_points(frame, depth)[ys, xs]
    height = np.where(valid, plane.height(world), 0.0)
    num = ndi.uniform_filter(height * valid, SMOOTH_PX, mode="nearest")
    den = ndi.uniform_filter(valid.astype(np.float64), SMOOTH_PX, mode="nearest")
    keep = valid & (num / np.maximum(den, 1e-9) > min_height) & (height < max_height)
    keep &= _median3_at(height, keep) > min_height
    inside = np.zeros_like(keep)
    inside[y1 - ys.start : y2 - ys.start, x1 - xs.start : x2 - xs.start] = True
    keep &= inside
    if largest and keep.any():
        labels = _link(keep, sub_depth, ProposalConfig())
        sizes = np.bincount(labels.ravel())
        sizes[0] = 0
        keep = labels == int(np.argmax(sizes))
    return world[keep]


def _check_box(box: Sequence[int], frame: RGBDFrame) -> Box:
    """`box` as ints clipped to the image; ValueError if it is malformed or empty."""
    try:
        x1, y1, x2, y2 = (round(float(v)) for v in box)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"box must be 4 numbers (x1, y1, x2, y2) [px], got {box!r}") from exc
    w, h = frame.intrinsics.width, frame.intrinsics.height
    x1, x2 = max(0, x1), min(w, x2)
    y1, y2 = max(0, y1), min(h, y2)
    if x2 <= x1 or y2 <= y1:
        raise ValueError(f"box {tuple(box)} is empty inside the {w} x {h} image")
    return (x1, y1, x2, y2)
