"""Seeded arrangements: physically settled, inside the table and reach band, reproducible."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from world import constants as C
from world.household import load_household
from world.sampler import KINDS, ArrangementError, check_settled, lay, sample
from world.scene import Scene


@pytest.fixture(scope="module")
def demo_scene():
    home = load_household("demo")
    with Scene(home.instances) as scene:
        yield home, scene


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_steps_2s_without_warnings_or_falls(demo_scene, kind: str) -> None:
    home, scene = demo_scene
    for seed in range(3):
        arrangement = sample(home.instances, kind, seed)
        lay(scene, arrangement)
        assert check_settled(scene, arrangement) == []
        before = sorted(scene.on_table())
        assert before == sorted(arrangement.names)
        scene.step(2.0)
        assert [w.number for w in scene.data.warning] == [0] * len(scene.data.warning)
        assert sorted(scene.on_table()) == before, "an object fell off the table"
        assert check_settled(scene, arrangement) == []


@pytest.mark.parametrize("household", ["kim", "garcia", "pretrain_a", "pretrain_b"])
def test_other_households_settle(household: str) -> None:
    home = load_household(household)
    with Scene(home.instances) as scene:
        for kind in KINDS:
            arrangement = sample(home.instances, kind, 11)
            lay(scene, arrangement)
            assert check_settled(scene, arrangement) == [], (household, kind)


def test_placements_are_on_the_table_and_in_reach(demo_scene) -> None:
    home, _ = demo_scene
    counts = {
        "sparse": (3, 5),
        "heterogeneous": (6, 9),
        "homogeneous": (4, 9),
        "cluttered": (10, 15),
    }
    for kind, seed in itertools.product(KINDS, range(20)):
        arrangement = sample(home.instances, kind, seed)
        lo, hi = counts[kind]
        assert lo <= len(arrangement.placements) <= hi, (kind, seed)
        for p in arrangement.placements:
            assert C.REACH_BAND[0] <= math.hypot(p.x, p.y) <= C.REACH_BAND[1]
            assert C.TABLE_X_RANGE[0] < p.x < C.TABLE_X_RANGE[1]
            assert C.TABLE_Y_RANGE[0] < p.y < C.TABLE_Y_RANGE[1]


def test_homogeneous_tables_are_mostly_lookalikes(demo_scene) -> None:
    home, _ = demo_scene
    for seed in range(10):
        arrangement = sample(home.instances, "homogeneous", seed)
        groups = [home.instance(n).lookalike_group for n in arrangement.names]
        top = max(groups.count(g) for g in set(groups) if g)
        assert top >= 3 and top >= len(groups) - 2, groups


def test_cluttered_objects_touch_and_hide_each_other(demo_scene) -> None:
    home, scene = demo_scene
    touching, overlapping = 0, 0
    m, d = scene.model, scene.data
    for seed in range(4):
        arrangement = sample(home.instances, "cluttered", seed)
        lay(scene, arrangement)
        geoms = {
            n: [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(n).id and m.geom_contype[g]]
            for n in arrangement.names
        }
        for a, b in itertools.combinations(arrangement.names, 2):
            gap = min(
                mujoco.mj_geomDistance(m, d, g1, g2, 0.05, None)
                for g1 in geoms[a]
                for g2 in geoms[b]
            )
            touching += gap < 0.001
        boxes = list(scene.truth_boxes().values())
        for a, b in itertools.combinations(boxes, 2):
            if min(a[2], b[2]) > max(a[0], b[0]) and min(a[3], b[3]) > max(a[1], b[1]):
                overlapping += 1
    assert touching >= 12, "cluttered tables should have objects in contact"
    assert overlapping >= 8, "cluttered objects should overlap in the camera view"


def test_same_seed_same_scene_bit_for_bit() -> None:
    home = load_household("demo")
    states = []
    for _ in range(2):
        with Scene(home.instances) as scene:
            lay(scene, sample(home.instances, "cluttered", 5))
            states.append(scene.data.qpos.copy())
            rgb = scene.render().rgb
            states.append(rgb)
    assert np.array_equal(states[0], states[2])
    assert np.array_equal(states[1], states[3])
    with Scene(home.instances) as scene:
        lay(scene, sample(home.instances, "cluttered", 6))
        assert not np.array_equal(scene.data.qpos, states[0])


def test_laying_does_not_depend_on_what_came_before(demo_scene) -> None:
    home, scene = demo_scene
    target = sample(home.instances, "heterogeneous", 3)
    lay(scene, target)
    first = scene.data.qpos.copy()
    lay(scene, sample(home.instances, "cluttered", 9))
    scene.step(0.5)
    lay(scene, target)
    assert np.array_equal(scene.data.qpos, first)


def test_bad_requests_are_refused_clearly() -> None:
    home = load_household("demo")
    with pytest.raises(ValueError, match="sparse, heterogeneous, homogeneous, cluttered"):
        sample(home.instances, "messy", 0)
    with pytest.raises(ValueError, match="not in this household"):
        sample(home.instances, "sparse", 0, include=["pill_bottle_99"])
    lonely = [i for i in home.instances if i.lookalike_group is None][:5]
    with pytest.raises(ArrangementError, match="look-alike"):
        sample(lonely, "homogeneous", 0)
    assert issubclass(ArrangementError, RuntimeError)
