"""Seeded table arrangements: which objects stand where, then settled by physics.

Kinds (the paper's test splits):
* ``sparse``: 3–5 objects with room between them.
* ``heterogeneous``: 6–9 objects of varied categories.
* ``homogeneous``: 4–7 look-alikes of one group (plus up to 2 other objects) side by side.
* ``cluttered``: 10–15 objects packed together, touching and partly hiding each other.

Every object stands inside the table and inside the arm's reach band. The same household,
kind and seed always give the same scene, bit for bit: the sampler uses only its seed, and
`lay` starts physics from a reset state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from scipy.spatial import ConvexHull

from skills.errors import PgaError
from world import constants as C

if TYPE_CHECKING:
    from world.catalog import Instance
    from world.scene import Scene

KINDS = ("sparse", "heterogeneous", "homogeneous", "cluttered")

TABLE_MARGIN = 0.015  # [m] objects keep this far from the table's edges
SETTLE_TIME = 0.8  # [s] physics time to let dropped objects come to rest
DROP_HEIGHT = 0.003  # [m] objects are released this far above the table
MAX_PENETRATION = 0.002  # [m] deepest contact allowed between two objects after settling
MAX_TILT = math.radians(15)  # an upright object that tilts further has fallen over


@dataclass(frozen=True)
class _KindSpec:
    count: tuple[int, int]  # inclusive range of objects on the table
    gap: tuple[float, float]  # [m] clearance between neighbouring footprints
    radius: tuple[float, float]  # [m] band of distances from the arm's joint-1 axis


_KINDS: dict[str, _KindSpec] = {
    "sparse": _KindSpec((3, 5), (0.05, 0.10), C.REACH_BAND),
    "heterogeneous": _KindSpec((6, 9), (0.02, 0.05), C.REACH_BAND),
    "homogeneous": _KindSpec((4, 7), (0.015, 0.04), C.REACH_BAND),
    "cluttered": _KindSpec((10, 15), (0.0, 0.002), C.REACH_BAND),
}


@dataclass(frozen=True)
class Placement:
    name: str  # instance name
    x: float  # [m] world frame
    y: float  # [m]
    yaw: float  # [rad] about world z


@dataclass(frozen=True)
class Arrangement:
    kind: str
    seed: int
    placements: tuple[Placement, ...]

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.placements]


class ArrangementError(PgaError, RuntimeError):
    """No arrangement of the requested kind fits the household or the table."""


def _choose(
    pool: Sequence[Instance], kind: str, rng: np.random.Generator, include: Sequence[str]
) -> list[Instance]:
    spec = _KINDS[kind]
    by_name = {inst.name: inst for inst in pool}
    chosen = [by_name[n] for n in include]
    n = int(rng.integers(spec.count[0], spec.count[1] + 1))
    n = max(n, len(chosen))
    rest = [inst for inst in pool if inst.name not in include]
    if kind == "homogeneous":
        groups: dict[str, list[Instance]] = {}
        for inst in pool:
            if inst.lookalike_group:
                groups.setdefault(inst.lookalike_group, []).append(inst)
        wanted = {i.lookalike_group for i in chosen if i.lookalike_group}
        candidates = sorted(g for g, members in groups.items() if len(members) >= 3)
        if wanted:
            candidates = sorted(wanted & set(candidates)) or candidates
        if not candidates:
            raise ArrangementError("household has no look-alike group with 3 or more members")
        group = candidates[int(rng.integers(len(candidates)))]
        members = [i for i in groups[group] if i.name not in include]
        k = min(len(members), max(3, n - 2 - len(chosen)))
        picks = rng.permutation(len(members))[:k]
        chosen += [members[int(i)] for i in sorted(picks)]
        others = [i for i in rest if i.lookalike_group != group]
        extra = min(len(others), max(0, n - len(chosen)), 2)
        chosen += [others[int(i)] for i in sorted(rng.permutation(len(others))[:extra])]
        return chosen
    if kind == "heterogeneous":
        # Varied categories: at most two objects of one category.
        order = [rest[int(i)] for i in rng.permutation(len(rest))]
        counts: dict[str, int] = {}
        for inst in chosen:
            counts[inst.category] = counts.get(inst.category, 0) + 1
        for inst in order:
            if len(chosen) >= n:
                break
            if counts.get(inst.category, 0) < 2:
                chosen.append(inst)
                counts[inst.category] = counts.get(inst.category, 0) + 1
        return chosen
    order = [rest[int(i)] for i in rng.permutation(len(rest))]
    return chosen + order[: max(0, n - len(chosen))]


def footprint(inst: Instance, segments: int = 16) -> np.ndarray:
    """Convex polygon (K, 2) [m] around the object's parts seen from above, body frame."""
    ang = np.linspace(0.0, 2 * math.pi, segments, endpoint=False)
    circle = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    pts = []
    for part in inst.parts:
        flat = np.zeros(9)
        mujoco.mju_quat2Mat(flat, np.asarray(part.quat, dtype=float))
        rot = flat.reshape(3, 3)
        size = part.size
        if part.shape == "box":
            local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = local * np.asarray(size[:3])
        elif part.shape in ("cylinder", "capsule"):
            r, h = size[0], size[1] + (size[0] if part.shape == "capsule" else 0.0)
            ring = np.hstack([circle * r, np.zeros((segments, 1))])
            up = np.array([0.0, 0.0, h])
            local = np.vstack([ring + up, ring - up])
        elif part.shape == "sphere":
            local = np.hstack([circle * size[0], np.zeros((segments, 1))])
        else:  # ellipsoid: its three principal ellipses
            e = np.asarray(size[:3])
            local = np.vstack([np.insert(circle, k, 0.0, axis=1) * e for k in range(3)])
        pts.append(local @ rot.T + np.asarray(part.pos))
    xy = np.vstack(pts)[:, :2]
    hull = ConvexHull(xy)
    return xy[hull.vertices]


def placed_footprint(poly: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
    """The footprint polygon turned by `yaw` and moved to (x, y)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return poly @ np.array([[c, s], [-s, c]]) + (x, y)


def separated(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Separating-axis test for two convex polygons (corner arrays), with clearance `gap`."""
    for poly in (a, b):
        for i in range(len(poly)):
            edge = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
            pa, pb = a @ axis, b @ axis
            if pa.max() + gap <= pb.min() or pb.max() + gap <= pa.min():
                return True
    return False


TRAY_KEEPOUT = 0.09  # [m] no object stands this close to the handover tray's centre


def _clear_of_tray(corners: np.ndarray) -> bool:
    hx, hy, _ = C.HANDOVER_SPOT
    pts = np.vstack([corners, corners.mean(axis=0)])
    return bool(np.all(np.hypot(pts[:, 0] - hx, pts[:, 1] - hy) > TRAY_KEEPOUT))


def _inside_table(corners: np.ndarray) -> bool:
    (x0, x1), (y0, y1) = C.TABLE_X_RANGE, C.TABLE_Y_RANGE
    m = TABLE_MARGIN
    return bool(
        np.all(corners[:, 0] >= x0 + m)
        and np.all(corners[:, 0] <= x1 - m)
        and np.all(corners[:, 1] >= y0 + m)
        and np.all(corners[:, 1] <= y1 - m)
    )


def _place(
    objects: Sequence[Instance], kind: str, rng: np.random.Generator, tries: int = 400
) -> list[Placement] | None:
    spec = _KINDS[kind]
    r0, r1 = spec.radius
    placed: list[tuple[Placement, np.ndarray]] = []
    # Cluttered tables are packed around one centre; the others spread over the band.
    centre_angle = float(rng.uniform(-0.7, 0.7))
    centre_r = float(rng.uniform(r0 + 0.08, r1 - 0.08))
    # Largest objects first: they are the hardest to fit.
    order = sorted(objects, key=lambda i: -i.half_extents[0] * i.half_extents[1])
    for inst in order:
        poly = footprint(inst)
        reach = float(np.linalg.norm(poly, axis=1).max())
        gap = float(rng.uniform(*spec.gap))
        for _ in range(tries):
            yaw = float(rng.uniform(-math.pi, math.pi))
            if kind == "cluttered" and placed:
                # Slide in towards an object already down until it (almost) touches.
                anchor, anchor_poly = placed[int(rng.integers(len(placed)))]
                ang = float(rng.uniform(-math.pi, math.pi))
                ux, uy = math.cos(ang), math.sin(ang)
                far = float(np.linalg.norm(anchor_poly - (anchor.x, anchor.y), axis=1).max())
                far += reach + gap + 0.01
                if not all(
                    separated(
                        placed_footprint(poly, anchor.x + far * ux, anchor.y + far * uy, yaw),
                        c,
                        gap,
                    )
                    for _, c in placed
                ):
                    continue
                near = 0.0
                for _ in range(12):  # bisection on the distance from the anchor
                    mid = (near + far) / 2
                    test = placed_footprint(poly, anchor.x + mid * ux, anchor.y + mid * uy, yaw)
                    if all(separated(test, c, gap) for _, c in placed):
                        far = mid
                    else:
                        near = mid
                x, y = anchor.x + far * ux, anchor.y + far * uy
            elif kind == "cluttered":
                x, y = centre_r * math.cos(centre_angle), centre_r * math.sin(centre_angle)
            else:
                r = math.sqrt(float(rng.uniform(r0**2, r1**2)))
                a = float(rng.uniform(-math.pi / 2, math.pi / 2))
                x, y = r * math.cos(a), r * math.sin(a)
            if not r0 <= math.hypot(x, y) <= r1:
                continue
            corners = placed_footprint(poly, x, y, yaw)
            if not _inside_table(corners) or not _clear_of_tray(corners):
                continue
            if all(separated(corners, c, gap) for _, c in placed):
                placed.append((Placement(inst.name, x, y, yaw), corners))
                break
        else:
            return None
    by_name = {p.name: p for p, _ in placed}
    return [by_name[inst.name] for inst in objects]


def sample(
    pool: Sequence[Instance], kind: str, seed: int, include: Sequence[str] = ()
) -> Arrangement:
    """Choose objects from `pool` (a household's instances) and where they stand.

    `include` names objects that must be on the table (e.g. the owner's object to find).
    """
    if kind not in _KINDS:
        raise ValueError(f"unknown arrangement kind {kind!r}; choose one of {', '.join(KINDS)}")
    names = {inst.name for inst in pool}
    unknown = [n for n in include if n not in names]
    if unknown:
        raise ValueError(f"objects to include are not in this household: {unknown}")
    rng = np.random.default_rng(seed)
    for _ in range(20):
        objects = _choose(pool, kind, rng, include)
        placements = _place(objects, kind, rng)
        if placements is not None:
            return Arrangement(kind, seed, tuple(placements))
    raise ArrangementError(f"could not fit a {kind} arrangement (seed {seed}) on the table")


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def quat_yaw(quat) -> float:
    """The heading [rad] of a body with orientation `quat` (w, x, y, z): where its x axis
    points in the table plane (objects stand upright or nearly so)."""
    w, x, y, z = (float(v) for v in quat)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def lay(scene: Scene, arrangement: Arrangement, settle: float = SETTLE_TIME) -> None:
    """Reset the scene, put the arrangement's objects down and let physics settle them."""
    scene.reset()
    for p in arrangement.placements:
        scene.set_object_pose(p.name, (p.x, p.y, DROP_HEIGHT), _yaw_quat(p.yaw))
    mujoco.mj_forward(scene.model, scene.data)
    scene.step(settle)


def check_settled(scene: Scene, arrangement: Arrangement) -> list[str]:
    """Problems with a laid arrangement (empty when it is physically sane)."""
    problems = []
    on_table = set(scene.on_table())
    for p in arrangement.placements:
        pos, quat = scene.object_pose(p.name)
        if p.name not in on_table:
            problems.append(f"{p.name} left the table (at {np.round(pos, 3).tolist()})")
            continue
        z_axis = np.zeros(9)
        mujoco.mju_quat2Mat(z_axis, quat)
        tilt = math.acos(float(np.clip(z_axis[8], -1.0, 1.0)))
        if tilt > MAX_TILT:
            problems.append(f"{p.name} fell over (tilted {math.degrees(tilt):.0f} deg)")
        if not C.REACH_BAND[0] - 0.03 <= math.hypot(pos[0], pos[1]) <= C.REACH_BAND[1] + 0.03:
            problems.append(f"{p.name} slid out of the reach band")
    worst = deepest_penetration(scene)
    if worst > MAX_PENETRATION:
        problems.append(f"objects interpenetrate by {worst * 1000:.1f} mm")
    return problems


def deepest_penetration(scene: Scene) -> float:
    """Deepest contact [m] between two different objects (0 when none overlap)."""
    m, d = scene.model, scene.data
    object_bodies = {m.body(n).id for n in scene.object_names}
    worst = 0.0
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
        if b1 != b2 and b1 in object_bodies and b2 in object_bodies:
            worst = max(worst, -float(c.dist))
    return worst
