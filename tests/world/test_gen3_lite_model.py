"""The MJCF arm matches the published Gen3 Lite kinematics (URDF joint chain) within 1 mm."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from world import constants as C

URDF = Path(__file__).parents[1] / "fixtures" / "gen3_lite.urdf"
CHAIN = [*C.ARM_JOINTS, "end_effector", "tool_frame_joint"]


def _rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _urdf_joints() -> dict[str, dict]:
    joints = {}
    for j in ET.parse(URDF).getroot().findall("joint"):  # not ros2_control's
        origin = j.find("origin")
        axis = j.find("axis")
        limit = j.find("limit")
        joints[j.get("name")] = {
            "type": j.get("type"),
            "xyz": np.array([float(v) for v in origin.get("xyz").split()]),
            "rpy": [float(v) for v in origin.get("rpy").split()],
            "axis": np.array([float(v) for v in axis.get("xyz").split()])
            if axis is not None
            else None,
            "limits": (float(limit.get("lower")), float(limit.get("upper")))
            if limit is not None
            else None,
        }
    return joints


def _urdf_tool_pose(joints: dict[str, dict], q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics of the URDF chain base_link -> tool_frame."""
    rot, pos = np.eye(3), np.zeros(3)
    for name in CHAIN:
        j = joints[name]
        pos = pos + rot @ j["xyz"]
        rot = rot @ _rpy_matrix(*j["rpy"])
        if j["type"] == "revolute":
            rot = rot @ _axis_angle(j["axis"], q[C.ARM_JOINTS.index(name)])
    return pos, rot


@pytest.fixture(scope="module")
def arm() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(C.ARM_XML))
    return model, mujoco.MjData(model)


def _mjcf_tool_pose(arm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    model, data = arm
    for name, value in zip(C.ARM_JOINTS, q, strict=True):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)
    site = data.site(C.TCP_SITE)
    return site.xpos.copy(), site.xmat.reshape(3, 3).copy()


def _mjcf_ranges(model: mujoco.MjModel) -> np.ndarray:
    return np.array([model.jnt_range[model.joint(n).id] for n in C.ARM_JOINTS])


def test_fk_at_zero_matches_urdf(arm) -> None:
    q = np.zeros(6)
    pos_u, rot_u = _urdf_tool_pose(_urdf_joints(), q)
    pos_m, rot_m = _mjcf_tool_pose(arm, q)
    np.testing.assert_allclose(pos_u, [0.057, -0.010, 1.00325], atol=1e-4)  # published table
    assert np.linalg.norm(pos_m - pos_u) < 1e-3
    assert np.linalg.norm(rot_m - rot_u) < 1e-3


def test_fk_random_configurations_match_urdf(arm) -> None:
    joints = _urdf_joints()
    ranges = _mjcf_ranges(arm[0])
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(50):
        q = rng.uniform(ranges[:, 0], ranges[:, 1])
        pos_u, rot_u = _urdf_tool_pose(joints, q)
        pos_m, rot_m = _mjcf_tool_pose(arm, q)
        worst = max(worst, float(np.linalg.norm(pos_m - pos_u)))
        assert np.linalg.norm(rot_m - rot_u) < 1e-3
    assert worst < 1e-3, f"TCP differs from the URDF chain by {worst * 1000:.2f} mm"


def test_limits_and_masses_match_published_numbers(arm) -> None:
    model, _ = arm
    joints = _urdf_joints()
    for name, (lo, hi) in zip(C.ARM_JOINTS, _mjcf_ranges(model), strict=True):
        u_lo, u_hi = joints[name]["limits"]
        assert lo == pytest.approx(u_lo)
        # joint_2's upper bound is the ros2_control command limit (2.36), tighter than the URDF.
        assert hi == pytest.approx(2.36 if name == "joint_2" else u_hi)
    assert model.body_subtreemass[0] == pytest.approx(5.187, abs=0.002)


def test_home_keyframe_is_bent_and_within_limits(arm) -> None:
    model, data = arm
    key = model.key(C.HOME_KEY)
    q = key.qpos[: len(C.ARM_JOINTS)]
    ranges = _mjcf_ranges(model)
    assert np.all(q >= ranges[:, 0]) and np.all(q <= ranges[:, 1])
    assert np.abs(q).max() > 0.5, "home must be a bent pose, not the singular q = 0"
    mujoco.mj_resetDataKeyframe(model, data, key.id)
    mujoco.mj_forward(model, data)
    jac = np.zeros((6, model.nv))
    mujoco.mj_jacSite(model, data, jac[:3], jac[3:], model.site(C.TCP_SITE).id)
    arm_cols = [model.joint(n).dofadr[0] for n in C.ARM_JOINTS]
    sigma = np.linalg.svd(jac[:, arm_cols], compute_uv=False)
    assert sigma.min() > 0.02, f"home is close to a singularity (sigma_min={sigma.min():.4f})"
