"""Arm IK, joint moves and Cartesian segments against the served Gen3 Lite description."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import mujoco
import numpy as np
import pytest

from skills.errors import PgaError
from skills.kinematics import TOOL_DOWN, ArmKinematics, rotation_angle, top_down_rotation
from skills.motion import (
    SAMPLE_DT,
    JointTrajectory,
    UnreachableError,
    check_limits,
    concatenate,
    plan_cartesian,
    plan_joint_move,
    plan_pose_move,
)
from world.description import description

N_TARGETS = 60  # brief: 60 random top-down table targets
MIN_SUCCESS = 0.90  # brief: at least 90 % reached
POS_TOL = 1e-3  # [m]
ROT_TOL = 1e-2  # [rad]
LINE_TOL = 2e-3  # [m] a Cartesian segment's TCP stays this close to the straight line
SAMPLING_TOL = 0.01  # relative slack on limits for finite differences of samples


@pytest.fixture(scope="module")
def desc() -> dict:
    return description()


@pytest.fixture(scope="module")
def kin(desc: dict) -> ArmKinematics:
    return ArmKinematics(desc)


@pytest.fixture(scope="module")
def table_probe(desc: dict):
    """An independent MuJoCo model: min distance [m] of the gripper geoms to the table."""
    model = mujoco.MjModel.from_xml_string(desc["mjcf"])
    data = mujoco.MjData(model)
    adr = [model.jnt_qposadr[model.joint(n).id] for n in desc["arm_joints"]]
    table = model.geom(desc["table_geom"]).id
    gripper = [model.geom(n).id for n in desc["gripper_geoms"]]

    def clearance(q: np.ndarray) -> float:
        data.qpos[:] = model.qpos0
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        fromto = np.zeros(6)
        return min(mujoco.mj_geomDistance(model, data, g, table, 1.0, fromto) for g in gripper)

    return clearance


def _assert_within_limits(traj: JointTrajectory, kin: ArmKinematics) -> None:
    """Limits checked here directly on the samples, not only through check_limits."""
    lim = kin.limits
    slack = 1.0 + SAMPLING_TOL
    q, qd, t = traj.positions, traj.velocities, traj.times
    assert np.all(q >= lim.lower - 1e-9) and np.all(q <= lim.upper + 1e-9)
    assert np.all(np.abs(qd) <= lim.velocity * slack)
    dt = np.diff(t)[:, None]
    fd_v = np.diff(q, axis=0) / dt
    assert np.all(np.abs(fd_v) <= lim.velocity * slack), np.abs(fd_v).max(axis=0)
    fd_a = np.diff(fd_v, axis=0) / dt[1:]
    assert np.all(np.abs(fd_a) <= lim.acceleration * slack), np.abs(fd_a).max(axis=0)
    assert np.all(np.abs(np.diff(qd, axis=0) / dt) <= lim.acceleration * slack)
    assert np.allclose(qd[0], 0.0) and np.allclose(qd[-1], 0.0), "must start and end at rest"
    assert np.allclose(np.diff(t), SAMPLE_DT), "fixed sampling step"
    assert check_limits(traj, lim) == []


# --- kinematics ---------------------------------------------------------------------------


def test_joint_limits_come_from_the_mjcf(kin: ArmKinematics, desc: dict) -> None:
    assert kin.limits.names == tuple(desc["arm_joints"])
    assert kin.limits.upper[1] == pytest.approx(2.36)  # joint_2's ros2_control limit
    assert kin.limits.velocity.tolist() == desc["velocity_limits"]
    _, rot = kin.fk(np.asarray(desc["home"]))
    assert rot[:, 2] @ [0.0, 0.0, -1.0] > 0.99  # home keeps the tool pointing down


def test_ik_reaches_random_top_down_table_targets(kin: ArmKinematics, table_probe) -> None:
    rng = np.random.default_rng(2024)
    reached = 0
    start = time.perf_counter()
    for _ in range(N_TARGETS):
        r = rng.uniform(0.20, 0.48)
        azimuth = rng.uniform(-np.pi / 2, np.pi / 2)
        target = np.array([r * np.cos(azimuth), r * np.sin(azimuth), rng.uniform(0.05, 0.20)])
        try:
            q = kin.solve_ik(target, TOOL_DOWN, free_yaw=True, q_current=kin.home)
        except UnreachableError:
            continue
        reached += 1
        pos, rot = kin.fk(q)
        assert np.linalg.norm(pos - target) < POS_TOL
        tilt = np.arccos(np.clip(-rot[2, 2], -1.0, 1.0))  # tool z from straight down
        assert tilt < ROT_TOL
        assert kin.limits.contains(q)
        assert table_probe(q) > 0.0, f"gripper inside the table for {target}"
    elapsed = time.perf_counter() - start
    print(f"IK: {reached}/{N_TARGETS} top-down targets, {elapsed / N_TARGETS * 1e3:.0f} ms each")
    assert reached >= MIN_SUCCESS * N_TARGETS


def test_ik_meets_a_fixed_orientation(kin: ArmKinematics) -> None:
    target, rot = np.array([0.30, -0.12, 0.10]), top_down_rotation(0.6)
    q = kin.solve_ik(target, rot)
    pos, got = kin.fk(q)
    assert np.linalg.norm(pos - target) < POS_TOL
    assert rotation_angle(got, rot) < ROT_TOL


def test_ik_is_reproducible_from_its_generator(kin: ArmKinematics) -> None:
    target = np.array([0.25, 0.25, 0.08])
    seeds = [np.asarray(s) for s in np.random.default_rng(3).uniform(-1.0, 1.0, (2, 6))]
    a = kin.solve_ik(target, free_yaw=True, rng=np.random.default_rng(7))
    b = kin.solve_ik(target, free_yaw=True, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    assert kin.seeds(target, seeds[0], np.random.default_rng(1))[0].tolist() == seeds[0].tolist()


@pytest.mark.parametrize(
    ("target", "reason"),
    [
        ((0.90, 0.0, 0.05), "reach"),
        ((0.35, 0.0, -0.02), "below the table"),
        ((0.62, 0.0, 0.10), "top-down grasps work"),
        ((0.35, 0.0, 0.0), "table"),
    ],
)
def test_unreachable_targets_say_why(kin: ArmKinematics, target: tuple, reason: str) -> None:
    with pytest.raises(UnreachableError, match=reason) as err:
        kin.solve_ik(target, free_yaw=True)
    assert isinstance(err.value, PgaError)
    assert "(0." in str(err.value)  # the message names the target


# --- joint moves --------------------------------------------------------------------------


def test_joint_moves_are_time_optimal_synchronised_and_within_limits(
    kin: ArmKinematics,
) -> None:
    rng = np.random.default_rng(11)
    lim = kin.limits
    goals = [kin.solve_ik([0.35, 0.1, 0.15], free_yaw=True, q_current=kin.home)]
    goals += [rng.uniform(lim.lower * 0.8, lim.upper * 0.8) for _ in range(5)]
    start = kin.home
    for goal in goals:
        tic = time.perf_counter()
        traj = plan_joint_move(start, goal, lim)
        ms = (time.perf_counter() - tic) * 1e3
        print(f"joint move {traj.duration:.2f} s planned in {ms:.1f} ms")
        _assert_within_limits(traj, kin)
        np.testing.assert_allclose(traj.positions[0], start, atol=1e-12)
        np.testing.assert_allclose(traj.positions[-1], goal, atol=1e-9)
        # Time-optimal: some joint runs at (or right under) its velocity or acceleration limit.
        acc = np.abs(np.diff(traj.velocities, axis=0) / SAMPLE_DT)
        usage = np.maximum(
            np.abs(traj.velocities).max(0) / lim.velocity, acc.max(0) / lim.acceleration
        )
        assert usage.max() > 0.95
        # Synchronised: every joint that moves arrives only at the end.
        moving = np.abs(goal - start) > 1e-3
        for i in np.flatnonzero(moving):
            away = np.abs(traj.positions[:, i] - goal[i]) > 1e-6
            assert traj.times[np.flatnonzero(away)[-1]] > traj.duration - 3 * SAMPLE_DT
        start = goal


def test_joint_move_refuses_targets_outside_the_limits(kin: ArmKinematics) -> None:
    bad = kin.home.copy()
    bad[1] = 2.5  # joint_2's upper limit is 2.36 rad
    with pytest.raises(ValueError, match="outside the joint limits"):
        plan_joint_move(kin.home, bad, kin.limits)


def test_check_limits_finds_violations(kin: ArmKinematics) -> None:
    q_goal = kin.solve_ik([0.35, 0.0, 0.15], free_yaw=True, q_current=kin.home)
    good = plan_joint_move(kin.home, q_goal, kin.limits)
    assert check_limits(good, kin.limits) == []
    rushed = JointTrajectory(good.times * 0.5, good.positions, good.velocities)
    found = " ".join(check_limits(rushed, kin.limits))
    assert "velocity (from positions)" in found and "acceleration" in found
    moving = JointTrajectory(
        good.times[5:] - good.times[5], good.positions[5:], good.velocities[5:]
    )
    assert any("start at rest" in v for v in check_limits(moving, kin.limits))
    wide = good.positions.copy()
    wide[:, 1] += 3.0
    outside = JointTrajectory(good.times, wide, good.velocities)
    assert any("joint_2 leaves its range" in v for v in check_limits(outside, kin.limits))


# --- Cartesian segments -------------------------------------------------------------------


def _tcp_track(kin: ArmKinematics, traj: JointTrajectory) -> np.ndarray:
    """TCP positions at the samples and halfway between them (Hermite interpolation)."""
    ts = np.linspace(0.0, traj.duration, 2 * len(traj.times) - 1)
    return np.array([kin.fk(traj.sample(float(t))[0])[0] for t in ts])


@pytest.mark.parametrize(
    ("offset", "what"),
    [
        ((0.0, 0.0, -0.10), "approach"),
        ((0.0, 0.0, 0.15), "lift"),
        ((-0.08, 0.05, 0.06), "retreat"),
    ],
)
def test_cartesian_segments_follow_a_straight_line(
    kin: ArmKinematics, offset: tuple, what: str
) -> None:
    q0 = kin.solve_ik([0.33, 0.08, 0.15], free_yaw=True, q_current=kin.home)
    p0, r0 = kin.fk(q0)
    goal = p0 + np.asarray(offset)
    tic = time.perf_counter()
    traj = plan_cartesian(kin, q0, goal)
    print(f"{what}: {traj.duration:.2f} s planned in {(time.perf_counter() - tic) * 1e3:.0f} ms")
    _assert_within_limits(traj, kin)
    np.testing.assert_allclose(traj.positions[0], q0)
    end_pos, end_rot = kin.fk(traj.positions[-1])
    assert np.linalg.norm(end_pos - goal) < POS_TOL
    assert rotation_angle(end_rot, r0) < ROT_TOL  # orientation is kept by default
    track = _tcp_track(kin, traj)
    direction = (goal - p0) / np.linalg.norm(goal - p0)
    rel = track - p0
    off_line = np.linalg.norm(rel - np.outer(rel @ direction, direction), axis=1)
    assert off_line.max() < LINE_TOL
    assert np.all(np.diff(rel @ direction) >= -1e-6), "the TCP never backs up along the line"
    speed = np.linalg.norm(np.diff(track, axis=0), axis=1) / (SAMPLE_DT / 2)
    assert speed.max() <= kin.max_linear_velocity * (1 + SAMPLING_TOL)


def test_cartesian_segment_can_turn_the_tool(kin: ArmKinematics) -> None:
    q0 = kin.solve_ik([0.30, 0.0, 0.12], top_down_rotation(0.0), q_current=kin.home)
    p0, _ = kin.fk(q0)
    traj = plan_cartesian(kin, q0, p0 + np.array([0.0, 0.0, 0.05]), top_down_rotation(0.8))
    _assert_within_limits(traj, kin)
    _, rot = kin.fk(traj.positions[-1])
    assert rotation_angle(rot, top_down_rotation(0.8)) < ROT_TOL


@pytest.mark.parametrize(
    ("goal", "reason"),
    [((0.90, 0.0, 0.15), "not reachable"), ((0.33, 0.0, -0.03), "below the table")],
)
def test_cartesian_segment_refuses_what_it_cannot_follow(
    kin: ArmKinematics, goal: tuple, reason: str
) -> None:
    q0 = kin.solve_ik([0.33, 0.0, 0.15], free_yaw=True, q_current=kin.home)
    with pytest.raises(UnreachableError, match=reason):
        plan_cartesian(kin, q0, goal)


def test_concatenated_pick_motion_stays_within_limits(kin: ArmKinematics) -> None:
    reach = plan_pose_move(kin, kin.home, [0.36, -0.1, 0.15], free_yaw=True)
    p, _ = kin.fk(reach.positions[-1])
    assert np.linalg.norm(p - [0.36, -0.1, 0.15]) < POS_TOL
    down = plan_cartesian(kin, reach.positions[-1], p - [0.0, 0.0, 0.10])
    up = plan_cartesian(kin, down.positions[-1], p)
    back = plan_joint_move(up.positions[-1], kin.home, kin.limits)
    pick = concatenate([reach, down, up, back])
    _assert_within_limits(pick, kin)
    total = reach.duration + down.duration + up.duration + back.duration
    assert pick.duration == pytest.approx(total)
    with pytest.raises(ValueError, match="starts"):
        concatenate([reach, back])


# --- JointTrajectory ----------------------------------------------------------------------


def _small_trajectory() -> JointTrajectory:
    t = np.array([0.0, 0.01, 0.02, 0.03])
    q = np.outer(t, np.arange(1.0, 7.0))
    return JointTrajectory(t, q, np.tile(np.arange(1.0, 7.0), (4, 1)))


def test_trajectory_round_trips_through_json() -> None:
    traj = _small_trajectory()
    back = JointTrajectory.from_dict(json.loads(json.dumps(traj.to_dict())))
    for name in ("times", "positions", "velocities"):
        np.testing.assert_array_equal(getattr(back, name), getattr(traj, name))
    assert back.duration == pytest.approx(0.03)


def test_trajectory_samples_between_points() -> None:
    traj = _small_trajectory()
    q, qd = traj.sample(0.015)  # the trajectory is linear, so Hermite is exact
    np.testing.assert_allclose(q, 0.015 * np.arange(1.0, 7.0))
    np.testing.assert_allclose(qd, np.arange(1.0, 7.0))
    np.testing.assert_array_equal(traj.sample(1.0)[0], traj.positions[-1])
    with pytest.raises(ValueError):
        traj.positions[0, 0] = 1.0  # read-only


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["times"].__setitem__(2, 0.005), "increase"),
        (lambda d: d["times"].__setitem__(0, 0.001), "start at 0"),
        (lambda d: d["positions"][1].__setitem__(3, float("nan")), "finite"),
        (lambda d: d["velocities"].pop(), "velocities must match"),
        (lambda d: d["positions"].pop(), "positions must be"),
        (lambda d: d.pop("velocities"), "lacks"),
    ],
)
def test_trajectory_rejects_bad_payloads(change, message: str) -> None:
    payload = _small_trajectory().to_dict()
    change(payload)
    with pytest.raises(ValueError, match=message):
        JointTrajectory.from_dict(payload)


def test_motion_skills_do_not_import_world() -> None:
    code = "import sys, skills.motion; print('world' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_straight_line_near_a_joint_limit_stays_within_it(kin: ArmKinematics) -> None:
    # From `pga bench agent` (demo, fetch 19): putting a mug down on the tray with the wrist
    # 2 mrad from joint 6's limit; the IK knots stay inside, but the spline through them
    # overshot by 5 µrad and the sim node refused the whole trajectory.
    q0 = np.array([0.6744329295376867, -0.6873773491159673, 0.8824593234646498,
                   1.5691180387944532, 1.5786146536578936, 2.588296914818732])  # fmt: skip
    target = np.array([0.30002376798306907, 0.3000655538630243, 0.0773773845405337])
    rot = np.array([
        [-0.3363705698424959, -0.9417198646364884, -0.004305379526516898],
        [-0.9417057190003755, 0.3363911173666876, -0.005599549872699432],
        [0.006721498777756456, 0.0021708767410467053, -0.999975054063027],
    ])  # fmt: skip
    traj = plan_cartesian(kin, q0, target, rot)
    assert np.all(traj.positions >= kin.limits.lower) and np.all(traj.positions <= kin.limits.upper)
    _assert_within_limits(traj, kin)
