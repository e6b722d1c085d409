"""Motion planning for the arm: joint moves, straight Cartesian segments, limit checks.

IK comes from `skills.kinematics` (mink); timing from ruckig's offline `calculate()` only —
never its waypoint API (`intermediate_positions`), which calls a cloud service
(shared/DESIGN.md). Every trajectory is sampled at a fixed step, starts and ends at rest,
and stays within the arm's published velocity and acceleration limits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mink
import numpy as np
from ruckig import InputParameter, Result, Ruckig, Trajectory
from scipy.interpolate import CubicSpline

from skills.kinematics import (
    ArmKinematics,
    JointLimits,
    UnreachableError,
    rotation_angle,
    top_down_rotation,
)
from skills.protocol import JointTrajectory

__all__ = [
    "SAMPLE_DT",
    "ArmKinematics",
    "JointLimits",
    "JointTrajectory",
    "UnreachableError",
    "check_limits",
    "concatenate",
    "plan_cartesian",
    "plan_joint_move",
    "plan_pose_move",
    "top_down_rotation",
]

SAMPLE_DT = 0.01  # [s] sampling step of planned trajectories (100 Hz, brief)
# Offline ruckig reports Working on success (stack-notes.md §2, pitfall); Finished is fine too.
RUCKIG_OK = (Result.Working, Result.Finished)
# Cartesian segments: knot spacing of the IK path along the line [m] and in rotation [rad];
# at 5 mm the spline between knots stays well inside the 2 mm line tolerance.
CARTESIAN_STEP = 0.005
CARTESIAN_ANGLE_STEP = 0.05
MIN_KNOTS = 4  # even a short segment gets a cubic, not a straight joint line
# Largest joint change allowed between two neighbouring knots [rad]: more than this for a
# 5 mm step means a singularity or a branch flip, not a straight line.
MAX_KNOT_JUMP = 0.15
# Path speeds tried when splitting each joint's acceleration limit between the curvature
# term q''·ṡ² and q'·s̈ (a 2.5 % grid of the speed cap is plenty for a time estimate).
SPEED_CANDIDATES = 40
JERK_PER_ACCELERATION = 10.0  # [1/s] jerk limit = 10 × acceleration limit (no published jerk)
SPLINE_OVERSAMPLE = 10  # evaluations per knot interval when bounding q'(s) and q''(s)
JOIN_TOLERANCE = 1e-6  # [rad], [rad/s] trajectories must meet this closely to concatenate
JOINT_PATH_CLEARANCE = 0.015  # [m] a joint move's arm geoms stay this far above the table
VIA_POSITION = np.array([0.22, 0.0, 0.40])  # [m] high over the table: the detour's via pose


def _sample_ruckig(traj: Trajectory, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (N,), positions and velocities (N, dofs) of a ruckig trajectory every `dt` [s].

    The last sample is the target, at rest, at the first multiple of `dt` at or after the
    end, so the step stays fixed (the arm just holds for the remainder).
    """
    n = max(math.ceil(traj.duration / dt - 1e-9), 0)
    times = dt * np.arange(n + 1)
    pos, vel = [], []
    for t in times:
        p, v, _ = traj.at_time(min(float(t), traj.duration))
        pos.append(p)
        vel.append(v)
    vel[-1] = [0.0] * len(vel[-1])
    return times, np.array(pos), np.array(vel)


def _ruckig(
    start: np.ndarray, goal: np.ndarray, vmax: np.ndarray, amax: np.ndarray, jmax: np.ndarray,
    lower: np.ndarray | None = None, upper: np.ndarray | None = None,
) -> Trajectory:  # fmt: skip
    """Time-optimal, synchronised rest-to-rest profile from ruckig's offline calculate()."""
    dofs = len(start)
    inp = InputParameter(dofs)
    inp.current_position = start.tolist()  # velocities and accelerations default to 0
    inp.target_position = goal.tolist()
    inp.max_velocity = vmax.tolist()
    inp.max_acceleration = amax.tolist()
    inp.max_jerk = jmax.tolist()
    if lower is not None and upper is not None:
        inp.min_position, inp.max_position = lower.tolist(), upper.tolist()
    traj = Trajectory(dofs)
    result = Ruckig(dofs).calculate(inp, traj)
    if result not in RUCKIG_OK:
        raise RuntimeError(f"ruckig could not time the move ({result}): {start} -> {goal}")
    return traj


def plan_joint_move(
    q_from: Sequence[float] | np.ndarray,
    q_to: Sequence[float] | np.ndarray,
    limits: JointLimits,
    *,
    dt: float = SAMPLE_DT,
) -> JointTrajectory:
    """Time-optimal synchronised joint move [rad] from rest to rest, sampled every `dt` [s]."""
    start, goal = np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float)
    n = len(limits.names)
    for name, q in (("q_from", start), ("q_to", goal)):
        if q.shape != (n,) or not np.all(np.isfinite(q)):
            raise ValueError(f"{name} must be {n} finite joint angles, got {q}")
        if not limits.contains(q, 1e-6):
            raise ValueError(f"{name} {np.round(q, 3)} is outside the joint limits")
    start = np.clip(start, limits.lower, limits.upper)
    goal = np.clip(goal, limits.lower, limits.upper)
    traj = _ruckig(
        start, goal, limits.velocity, limits.acceleration, limits.jerk, limits.lower, limits.upper
    )
    times, pos, vel = _sample_ruckig(traj, dt)
    pos[-1] = goal
    return JointTrajectory(times, pos, vel)


def plan_pose_move(
    kin: ArmKinematics,
    q_from: np.ndarray,
    target_pos: Sequence[float] | np.ndarray,
    target_rot: np.ndarray | None = None,
    *,
    free_yaw: bool = False,
    rng: np.random.Generator | None = None,
    dt: float = SAMPLE_DT,
) -> JointTrajectory:
    """IK for the pose (see `ArmKinematics.solve_ik`), then a joint move there.

    A joint-space move can swing the arm through the table even when both ends are clear;
    the path is checked, and when it dips too low the move goes through a via pose high
    over the table instead.
    """
    q_goal = kin.solve_ik(target_pos, target_rot, free_yaw=free_yaw, q_current=q_from, rng=rng)
    return plan_joint_path(kin, q_from, q_goal, rng=rng, dt=dt)


def path_clearance(kin: ArmKinematics, traj: JointTrajectory, stride: int = 10) -> float:
    """Smallest distance [m] between the arm and the table along a trajectory."""
    qs = np.asarray(traj.positions)
    idx = sorted({*range(0, len(qs), stride), len(qs) - 1})
    return min(kin.table_clearance(qs[i]) for i in idx)


def plan_joint_path(
    kin: ArmKinematics,
    q_from: np.ndarray,
    q_to: np.ndarray,
    *,
    rng: np.random.Generator | None = None,
    dt: float = SAMPLE_DT,
) -> JointTrajectory:
    """A joint move that keeps `JOINT_PATH_CLEARANCE` from the table (via a high pose if needed)."""
    direct = plan_joint_move(q_from, q_to, kin.limits, dt=dt)
    if path_clearance(kin, direct) >= JOINT_PATH_CLEARANCE:
        return direct
    q_via = kin.solve_ik(
        VIA_POSITION, top_down_rotation(0.0), free_yaw=True, q_current=q_from, rng=rng
    )
    legs = [
        plan_joint_move(q_from, q_via, kin.limits, dt=dt),
        plan_joint_move(q_via, q_to, kin.limits, dt=dt),
    ]
    if min(path_clearance(kin, leg) for leg in legs) < JOINT_PATH_CLEARANCE:
        raise UnreachableError(
            "no joint path keeps the arm clear of the table, even through the pose above it"
        )
    return concatenate(legs)


def _line_path(
    kin: ArmKinematics, q_start: np.ndarray, target_pos: np.ndarray, target_rot: np.ndarray
) -> np.ndarray:
    """IK knots (K, 6) [rad] along the straight line, each seeded by the one before."""
    p0, r0 = kin.fk(q_start)
    length = float(np.linalg.norm(target_pos - p0))
    turn = mink.SO3.from_matrix(r0.T @ target_rot).log()  # [rad] axis-angle, tool frame
    n = max(
        math.ceil(length / CARTESIAN_STEP),
        math.ceil(float(np.linalg.norm(turn)) / CARTESIAN_ANGLE_STEP),
        MIN_KNOTS,
    )
    cfg = kin.config
    knots = [q_start]
    for i in range(1, n + 1):
        s = i / n
        pos = p0 + s * (target_pos - p0)
        rot = r0 @ mink.SO3.exp(s * turn).as_matrix()
        res = kin.descend(knots[-1], pos, rot, posture=knots[-1])
        where = (
            f"the straight line from ({p0[0]:.2f}, {p0[1]:.2f}, {p0[2]:.2f}) to "
            f"({target_pos[0]:.2f}, {target_pos[1]:.2f}, {target_pos[2]:.2f}) "
            f"is not reachable {s:.0%} of the way"
        )
        if res.position_error > cfg.position_tolerance or (
            res.orientation_error > cfg.orientation_tolerance
        ):
            raise UnreachableError(
                f"{where}: IK error {res.position_error * 1e3:.1f} mm, "
                f"{res.orientation_error:.3f} rad (joint limits or the table are in the way)"
            )
        jump = np.abs(res.q - knots[-1])
        if jump.max() > MAX_KNOT_JUMP:
            joint = kin.joint_names[int(np.argmax(jump))]
            raise UnreachableError(
                f"{where}: {joint} would jump {jump.max():.2f} rad in a "
                f"{CARTESIAN_STEP * 1e3:.0f} mm step (a singularity); choose another start pose"
            )
        if kin.table_clearance(res.q) <= 0.0:
            raise UnreachableError(f"{where}: the arm would touch the table")
        knots.append(res.q)
    return np.array(knots)


def _path_speed_limits(
    d1: np.ndarray, d2: np.ndarray, lim: JointLimits, *cartesian_sd: float
) -> tuple[float, float]:
    """Limits on ṡ [1/s] and s̈ [1/s²] of a path with max |dq/ds| = d1, |d²q/ds²| = d2.

    q̇ = q'·ṡ and q̈ = q''·ṡ² + q'·s̈, so ṡ ≤ v/d1 and d2·ṡ² + d1·s̈ ≤ a keep every joint
    within its limits. Of the (ṡ, s̈) pairs on that boundary, take the one with the shortest
    rest-to-rest time (jerk ignored in the estimate); `cartesian_sd` are further ṡ caps.
    """
    sd_cap = min(float(np.min(lim.velocity / d1)), *cartesian_sd)
    best = (math.inf, 0.0, 0.0)
    for sd in sd_cap * np.linspace(1.0 / SPEED_CANDIDATES, 1.0, SPEED_CANDIDATES):
        sdd = float(np.min((lim.acceleration - d2 * sd * sd) / d1))
        if sdd <= 0.0:
            continue
        # Time to cover s = 1: trapezoid if it reaches ṡ, else triangle.
        duration = 1.0 / sd + sd / sdd if sd * sd < sdd else 2.0 * math.sqrt(1.0 / sdd)
        if duration < best[0]:
            best = (duration, float(sd), sdd)
    if best[1] <= 0.0:
        raise RuntimeError("no speed along the path keeps the joints within their limits")
    return best[1], best[2]


def plan_cartesian(
    kin: ArmKinematics,
    q_start: Sequence[float] | np.ndarray,
    target_pos: Sequence[float] | np.ndarray,
    target_rot: np.ndarray | None = None,
    *,
    dt: float = SAMPLE_DT,
) -> JointTrajectory:
    """Move the TCP along a straight line to `target_pos` [m] (approach, retreat, lift).

    The tool rotation goes from its start to `target_rot` (default: kept) by slerp. The
    joint path comes from IK on poses every 5 mm, each seeded by the previous solution, and
    is timed by a 1-D ruckig profile of the path parameter s ∈ [0, 1] whose limits keep
    every joint within its velocity and acceleration limit and the TCP within the
    Cartesian speed limits. Raises UnreachableError when the line cannot be followed.
    """
    q0 = np.asarray(q_start, dtype=float)
    goal = np.asarray(target_pos, dtype=float)
    lim = kin.limits
    if q0.shape != (len(lim.names),) or not lim.contains(q0, 1e-6):
        raise ValueError(f"q_start {q0} must be {len(lim.names)} angles within the limits")
    q0 = np.clip(q0, lim.lower, lim.upper)
    p0, r0 = kin.fk(q0)
    rot = r0 if target_rot is None else np.asarray(target_rot, dtype=float)
    length = float(np.linalg.norm(goal - p0))
    turn = rotation_angle(r0, rot)
    if length < 1e-6 and turn < 1e-6:
        return JointTrajectory(np.zeros(1), q0[None, :], np.zeros((1, len(q0))))
    if goal[2] < kin.table_top:
        raise UnreachableError(
            f"target ({goal[0]:.2f}, {goal[1]:.2f}, {goal[2]:.2f}) is below the table top"
        )

    knots = _line_path(kin, q0, goal, rot)
    s_knots = np.linspace(0.0, 1.0, len(knots))
    path = CubicSpline(s_knots, knots, axis=0)
    s_dense = np.linspace(0.0, 1.0, SPLINE_OVERSAMPLE * (len(knots) - 1) + 1)
    d1 = np.abs(path(s_dense, 1)).max(axis=0) + 1e-12  # max |dq/ds| [rad]
    d2 = np.abs(path(s_dense, 2)).max(axis=0) + 1e-12  # max |d²q/ds²| [rad]
    sd_max, sdd_max = _path_speed_limits(
        d1, d2, lim, kin.max_linear_velocity / max(length, 1e-9),
        kin.max_angular_velocity / max(turn, 1e-9),
    )  # fmt: skip
    timing = _ruckig(
        np.zeros(1), np.ones(1), np.array([sd_max]), np.array([sdd_max]),
        np.array([JERK_PER_ACCELERATION * sdd_max]),
    )  # fmt: skip
    times, s, sd = _sample_ruckig(timing, dt)
    s = np.clip(s[:, 0], 0.0, 1.0)
    # The knots are within the limits, but a cubic through knots that sit at a limit can
    # overshoot it by microradians between them, and the robot refuses such a trajectory.
    positions = np.clip(path(s), lim.lower, lim.upper)
    velocities = path(s, 1) * sd[:, :1]
    positions[0], positions[-1] = knots[0], knots[-1]
    return JointTrajectory(times, positions, velocities)


def concatenate(trajectories: Sequence[JointTrajectory]) -> JointTrajectory:
    """Play trajectories one after the other; each must start where the previous ended."""
    if not trajectories:
        raise ValueError("nothing to concatenate")
    times, pos, vel = (
        [trajectories[0].times],
        [trajectories[0].positions],
        [trajectories[0].velocities],
    )
    end = trajectories[0].duration
    for k, traj in enumerate(trajectories[1:], start=1):
        gap = max(
            float(np.max(np.abs(traj.positions[0] - pos[-1][-1]))),
            float(np.max(np.abs(traj.velocities[0] - vel[-1][-1]))),
        )
        if gap > JOIN_TOLERANCE:
            raise ValueError(
                f"trajectory {k} starts {gap:.2e} rad (or rad/s) away from where trajectory "
                f"{k - 1} ends; plan each piece from the previous one's last sample"
            )
        times.append(traj.times[1:] + end)
        pos.append(traj.positions[1:])
        vel.append(traj.velocities[1:])
        end += traj.duration
    return JointTrajectory(np.concatenate(times), np.concatenate(pos), np.concatenate(vel))


def check_limits(traj: JointTrajectory, limits: JointLimits, *, rel_tol: float = 0.01) -> list[str]:
    """Violations of `limits` by `traj` (empty when it is safe to run); see
    `JointTrajectory.limit_violations` for what is checked."""
    return traj.limit_violations(
        limits.lower, limits.upper, limits.velocity, limits.acceleration,
        names=limits.names, rel_tol=rel_tol,
    )  # fmt: skip
