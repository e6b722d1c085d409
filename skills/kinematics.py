"""Arm kinematics from the robot description: forward kinematics, joint limits and mink IK.

Built from the `robot/description` dict the robot serves (never from world/ files): the MJCF
string is compiled here, so the same code works against the sim and a real-arm bridge.
World frame: arm base at the origin, table top at z = 0 [m]. Angles in radians.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mink
import mujoco
import numpy as np

from skills.errors import PgaError

log = logging.getLogger(__name__)

# The QP solver mink hands its problems to: the only one installed (stack-notes.md §2).
QP_SOLVER = "daqp"
# The TCP reaches at most 0.760 m from the joint-1 axis (20 000 sampled configurations,
# stack-notes.md §1); measured from the shoulder (joint-2 height) the straight-up pose is the
# longest, 0.76 m. 0.77 keeps 1 cm for rounding, so the check only rejects the hopeless.
MAX_REACH = 0.77  # [m] from the shoulder centre on the joint-1 axis
# Tool frame with its z axis pointing straight down and its x axis along world +x.
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])
# A tool z axis this close to straight down (cosine) counts as a top-down grasp in messages.
TOP_DOWN_COS = 0.9


class UnreachableError(PgaError):
    """The arm cannot put its tool at the asked pose; the message says why."""


def top_down_rotation(yaw: float = 0.0) -> np.ndarray:
    """Tool rotation (3, 3) with tool z straight down and tool x at `yaw` [rad] about world z."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ TOOL_DOWN


def closest_yaw_rotation(target_rot: np.ndarray, current_rot: np.ndarray) -> np.ndarray:
    """`target_rot` turned about world z by the yaw that brings it closest to `current_rot`.

    Maximises trace(current^T · Rz(ψ) · target), i.e. minimises the geodesic angle between
    the two, in closed form.
    """
    m = target_rot @ current_rot.T
    psi = np.arctan2(m[0, 1] - m[1, 0], m[0, 0] + m[1, 1])
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ target_rot


def rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Geodesic angle [rad] between two rotation matrices."""
    cos = (np.trace(r_a.T @ r_b) - 1.0) / 2.0
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Per-joint limits of the arm, in joint order: [rad], [rad/s], [rad/s²], [rad/s³]."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.names)
        for field in ("lower", "upper", "velocity", "acceleration", "jerk"):
            value = np.asarray(getattr(self, field), dtype=float)
            if value.shape != (n,) or not np.all(np.isfinite(value)):
                raise ValueError(f"{field} must be {n} finite numbers, got {value}")
            object.__setattr__(self, field, value)
        if np.any(self.lower >= self.upper):
            raise ValueError(f"lower limits must be below upper ones: {self.lower} {self.upper}")
        if np.any(self.velocity <= 0) or np.any(self.acceleration <= 0) or np.any(self.jerk <= 0):
            raise ValueError("velocity, acceleration and jerk limits must be positive")

    def contains(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether joint angles `q` [rad] lie within the position limits (± tol)."""
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


@dataclass(frozen=True)
class IKConfig:
    """Tuning of the differential IK; defaults in one place."""

    dt: float = 0.02  # [s] IK step: the VelocityLimit caps a step at 0.032 rad (1.6 rad/s)
    max_iterations: int = 400  # per seed; top-down targets converge in 16-59 (stack notes)
    stall_iterations: int = 40  # give a seed up when its error stopped shrinking this long
    polish_patience: int = 5  # within tolerance: stop polishing after this many flat steps
    position_tolerance: float = 1e-3  # [m] success: the brief's 1 mm
    orientation_tolerance: float = 1e-2  # [rad] success: the brief's 0.01 rad
    polish_position: float = 1e-6  # [m] keep iterating to here once within tolerance, so
    polish_orientation: float = 1e-5  # [rad] dense Cartesian paths stay smooth
    position_cost: float = 1.0  # FrameTask weights; 0.5 orientation as in stack notes §2
    orientation_cost: float = 0.5
    posture_cost: float = 1e-3  # pulls towards the seed; bias at convergence ~1e-6 m
    damping: float = 1e-3  # Levenberg-Marquardt damping of the QP (stack notes §2)
    lm_damping: float = 1e-3
    collision_margin: float = 0.005  # [m] kept between arm geoms and the table (notes §2)
    collision_detection: float = 0.05  # [m] distance at which the table limit switches on
    random_seeds: int = 6  # random restarts after the fixed seeds
    rng_seed: int = 0  # default Generator seed, so a plan is reproducible


@dataclass(frozen=True)
class IKResult:
    """One IK descent: joint angles [rad], final errors [m], [rad], iterations used."""

    q: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int


# Bent seeds in front of the arm, tool down; joint_1 is replaced by the target's azimuth.
# They are IK solutions for top-down targets at r = 0.25 and 0.45 m (z = 0.1 m) on the
# elbow branch that top-down grasps use, plus its wrist-flipped twin; none is the q = 0
# wrist singularity (stack-notes.md §2, pitfall 3).
FIXED_SEEDS = (
    (0.0, -0.3, 2.1, 1.5708, 0.8, 0.0),
    (0.0, -0.9, 1.0, 1.5708, 1.2, 0.0),
    (0.0, -0.55, 1.65, -1.5708, -0.93, 0.0),
)


def _score(position_error: float, orientation_error: float) -> float:
    """One number to rank IK iterates [m]: 0.1 m per rad, so 1 cm weighs like 0.1 rad."""
    return position_error + 0.1 * orientation_error


class ArmKinematics:
    """Kinematic model of the arm built from the robot description dict.

    DoFs other than `arm_joints` (the finger slides) are frozen with a mink DofFreezingTask
    passed as an equality constraint rather than cut out of the model: the served MJCF is
    used verbatim (geom names and ids match the robot's, and a bridge's MJCF with extra DoFs
    works unchanged), and the fingers stay at their qpos0 (open, the widest, so the table
    clearance is conservative).
    """

    def __init__(self, description: Mapping[str, Any], config: IKConfig | None = None) -> None:
        self.config = config or IKConfig()
        self.model = mujoco.MjModel.from_xml_string(description["mjcf"])
        self.joint_names: tuple[str, ...] = tuple(description["arm_joints"])
        self.tcp_site: str = description["tcp_site"]
        self.table_top = float(description.get("table", {}).get("top_z", 0.0))
        self.reach_band = tuple(float(v) for v in description["reach_band"])
        cart = description["cartesian_limits"]
        self.max_linear_velocity = float(cart["linear_velocity"])  # [m/s]
        self.max_angular_velocity = float(cart["angular_velocity"])  # [rad/s]
        self.home = np.asarray(description["home"], dtype=float)

        jids = [self.model.joint(n).id for n in self.joint_names]
        self._qadr = np.array([self.model.jnt_qposadr[j] for j in jids])
        self._vadr = np.array([self.model.jnt_dofadr[j] for j in jids])
        acc = np.asarray(description["acceleration_limits"], dtype=float)
        self.limits = JointLimits(
            names=self.joint_names,
            lower=self.model.jnt_range[jids, 0].copy(),
            upper=self.model.jnt_range[jids, 1].copy(),
            velocity=np.asarray(description["velocity_limits"], dtype=float),
            acceleration=acc,
            jerk=10.0 * acc,  # no jerk limits are published; 10 × acceleration (brief)
        )
        self._data = mujoco.MjData(self.model)
        self._site_id = self.model.site(self.tcp_site).id
        self._table_id = self.model.geom(description["table_geom"]).id
        self._guard_ids = self._table_guard_geoms(description["gripper_geoms"])
        self._q0 = self.model.qpos0.copy()
        self._shoulder = self._shoulder_centre()

        cfg = self.config
        self._configuration = mink.Configuration(self.model)
        self._frame_task = mink.FrameTask(
            self.tcp_site, "site", cfg.position_cost, cfg.orientation_cost,
            lm_damping=cfg.lm_damping,
        )  # fmt: skip
        self._posture_task = mink.PostureTask(self.model, cost=cfg.posture_cost)
        self._limits: list[mink.Limit] = [
            mink.ConfigurationLimit(self.model),
            mink.VelocityLimit(
                self.model, dict(zip(self.joint_names, self.limits.velocity, strict=True))
            ),
            mink.CollisionAvoidanceLimit(
                self.model,
                geom_pairs=[(self._guard_ids, [self._table_id])],
                minimum_distance_from_collisions=cfg.collision_margin,
                collision_detection_distance=cfg.collision_detection,
            ),
        ]
        frozen = [i for i in range(self.model.nv) if i not in set(self._vadr.tolist())]
        self._constraints = [mink.DofFreezingTask(self.model, frozen)] if frozen else []

    # --- model queries -------------------------------------------------------------------

    def _table_guard_geoms(self, gripper_geoms: Sequence[str]) -> list[int]:
        """The gripper geoms plus every moving arm geom that can touch the table."""
        ids = {self.model.geom(n).id for n in gripper_geoms}
        m = self.model
        for g in range(m.ngeom):
            moving = m.body_weldid[m.geom_bodyid[g]] != 0
            t = self._table_id
            touches = m.geom_contype[g] & m.geom_conaffinity[t] or (
                m.geom_contype[t] & m.geom_conaffinity[g]
            )
            if moving and touches:
                ids.add(g)
        return sorted(ids)

    def _shoulder_centre(self) -> np.ndarray:
        """World position [m] of the joint-2 axis on the joint-1 axis at q = 0."""
        self._full(np.zeros(len(self.joint_names)))
        body = self.model.jnt_bodyid[self.model.joint(self.joint_names[1]).id]
        return np.array([0.0, 0.0, self._data.xpos[body][2]])

    def _full(self, q: np.ndarray) -> np.ndarray:
        """Full qpos for arm angles `q`, other DoFs at qpos0; runs FK into self._data."""
        qpos = self._q0.copy()
        qpos[self._qadr] = q
        self._data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self._data)
        return qpos

    def fk(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (3,) [m] and rotation (3, 3) in the world frame for arm angles `q`."""
        self._full(np.asarray(q, dtype=float))
        pos = self._data.site_xpos[self._site_id].copy()
        return pos, self._data.site_xmat[self._site_id].reshape(3, 3).copy()

    def table_clearance(self, q: np.ndarray) -> float:
        """Smallest signed distance [m] of the guarded arm geoms to the table (< 0: inside)."""
        self._full(np.asarray(q, dtype=float))
        fromto = np.zeros(6)
        cap = 1.0  # [m] distances beyond this are reported as this
        return min(
            mujoco.mj_geomDistance(self.model, self._data, g, self._table_id, cap, fromto)
            for g in self._guard_ids
        )

    # --- inverse kinematics --------------------------------------------------------------

    def descend(
        self,
        seed: np.ndarray,
        target_pos: np.ndarray,
        target_rot: np.ndarray,
        *,
        free_yaw: bool = False,
        posture: np.ndarray | None = None,
    ) -> IKResult:
        """Run differential IK from one seed; return where it ended (converged or not).

        With `free_yaw`, any turn of `target_rot` about world z is accepted: each step aims at
        the turned target closest to the current tool rotation.
        """
        cfg = self.config
        conf = self._configuration
        seed = np.clip(seed, self.limits.lower, self.limits.upper)
        self._posture_task.set_target(self._full(seed if posture is None else posture))
        conf.update(self._full(seed))
        tasks = [self._frame_task, self._posture_task]
        best = IKResult(seed, np.inf, np.inf, 0)
        since_best = 0
        goal = target_rot
        for it in range(cfg.max_iterations + 1):
            site_pos = conf.data.site_xpos[self._site_id]
            site_rot = conf.data.site_xmat[self._site_id].reshape(3, 3)
            if free_yaw:
                goal = closest_yaw_rotation(target_rot, site_rot)
            pos_err = float(np.linalg.norm(site_pos - target_pos))
            rot_err = rotation_angle(goal, site_rot)
            if _score(pos_err, rot_err) < _score(best.position_error, best.orientation_error):
                best = IKResult(conf.q[self._qadr].copy(), pos_err, rot_err, it)
                since_best = 0
            else:
                since_best += 1
            if pos_err < cfg.polish_position and rot_err < cfg.polish_orientation:
                break
            within = pos_err < cfg.position_tolerance and rot_err < cfg.orientation_tolerance
            patience = cfg.polish_patience if within else cfg.stall_iterations
            if since_best > patience:
                break
            self._frame_task.set_target(
                mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(goal), target_pos)
            )
            try:
                v = mink.solve_ik(
                    conf, tasks, cfg.dt, QP_SOLVER, damping=cfg.damping,
                    limits=self._limits, constraints=self._constraints,
                )  # fmt: skip
            except mink.NoSolutionFound:
                log.debug("IK QP infeasible at iteration %d", it)
                break
            conf.integrate_inplace(v, cfg.dt)
        return best

    def seeds(
        self, target_pos: np.ndarray, q_current: np.ndarray | None, rng: np.random.Generator
    ) -> list[np.ndarray]:
        """Seeds in the order tried: current q, home, fixed bent seeds, random ones."""
        azimuth = float(np.arctan2(target_pos[1], target_pos[0]))
        out = [] if q_current is None else [np.asarray(q_current, dtype=float)]
        out.append(self.home.copy())
        for fixed in FIXED_SEEDS:
            seed = np.array(fixed)
            seed[0] = azimuth
            out.append(seed)
        lo, hi = self.limits.lower, self.limits.upper
        out.extend(rng.uniform(lo, hi) for _ in range(self.config.random_seeds))
        unique: list[np.ndarray] = []
        for candidate in out:
            clipped = np.clip(candidate, lo, hi)
            if not any(np.allclose(clipped, u, atol=1e-6) for u in unique):
                unique.append(clipped)
        return unique

    def solve_ik(
        self,
        target_pos: Sequence[float] | np.ndarray,
        target_rot: np.ndarray | None = None,
        *,
        free_yaw: bool = False,
        q_current: np.ndarray | None = None,
        seeds: Sequence[np.ndarray] | None = None,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """Joint angles (6,) [rad] that put the TCP at `target_pos` [m] with `target_rot`.

        `target_rot` defaults to a top-down tool (`TOOL_DOWN`); `free_yaw` accepts any turn
        of it about world z (top-down grasps with any finger direction). Seeds default to
        `seeds(...)` (random ones drawn from `rng`, default `Generator(config.rng_seed)`).
        Success: position error < 1 mm and orientation error < 0.01 rad, within the joint
        limits and clear of the table. Raises UnreachableError saying why otherwise.
        """
        cfg = self.config
        pos = np.asarray(target_pos, dtype=float)
        rot = TOOL_DOWN if target_rot is None else np.asarray(target_rot, dtype=float)
        if pos.shape != (3,) or rot.shape != (3, 3) or not np.all(np.isfinite(pos)):
            raise ValueError(f"target must be a finite (3,) position and (3, 3) rotation: {pos}")
        where = f"target ({pos[0]:.2f}, {pos[1]:.2f}, {pos[2]:.2f})"
        if pos[2] < self.table_top:
            raise UnreachableError(
                f"{where} is below the table top (z = {self.table_top:.2f} m); "
                "aim at or above the table surface"
            )
        reach = float(np.linalg.norm(pos - self._shoulder))
        if reach > MAX_REACH:
            raise UnreachableError(
                f"{where} is {reach:.2f} m from the arm's shoulder, beyond its "
                f"{MAX_REACH - 0.01:.2f} m reach; bring the object closer to the arm"
            )
        rng = rng if rng is not None else np.random.default_rng(cfg.rng_seed)
        candidates = list(seeds) if seeds is not None else self.seeds(pos, q_current, rng)
        posture = None if q_current is None else np.asarray(q_current, dtype=float)
        best: IKResult | None = None
        for seed in candidates:
            res = self.descend(seed, pos, rot, free_yaw=free_yaw, posture=posture)
            ok = res.position_error < cfg.position_tolerance
            ok = ok and res.orientation_error < cfg.orientation_tolerance
            if ok and self.table_clearance(res.q) > 0 and self.limits.contains(res.q, 1e-6):
                return np.clip(res.q, self.limits.lower, self.limits.upper)
            if best is None or res.position_error < best.position_error:
                best = res
        assert best is not None, "no seeds to try"
        raise UnreachableError(self._failure_message(where, pos, rot, len(candidates), best))

    def _failure_message(
        self, where: str, pos: np.ndarray, rot: np.ndarray, n: int, best: IKResult
    ) -> str:
        msg = (
            f"no IK solution within joint limits for {where} after {n} seeds "
            f"(best error {best.position_error * 1e3:.0f} mm, "
            f"{best.orientation_error:.2f} rad)"
        )
        r = float(np.hypot(pos[0], pos[1]))
        lo, hi = self.reach_band
        if -rot[2, 2] > TOP_DOWN_COS and not lo <= r <= hi:
            msg += (
                f"; it is {r:.2f} m from the arm base, outside the {lo:.2f}-{hi:.2f} m band "
                "where top-down grasps work: move the object or grasp from the side"
            )
        elif best.position_error < 0.05 and self.table_clearance(best.q) < 0.01:
            msg += "; the gripper would hit the table: aim higher above the table"
        return msg
