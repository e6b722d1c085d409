"""The scene's camera and the gripper's physics, without household objects."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from world import constants as C
from world import gripper as G
from world.scene import CameraConfig, Scene, SceneConfig


def _ik(model, data, target, q0, iters=400):
    """Damped least squares to a tool-down pose (test helper; the product uses mink)."""
    arm_q = [model.joint(n).qposadr[0] for n in C.ARM_JOINTS]
    arm_v = [model.joint(n).dofadr[0] for n in C.ARM_JOINTS]
    d = mujoco.MjData(model)
    d.qpos[:] = data.qpos
    d.qpos[arm_q] = q0
    jac = np.zeros((6, model.nv))
    for _ in range(iters):
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        rot = d.site(C.TCP_SITE).xmat.reshape(3, 3)
        err = np.concatenate([target - d.site(C.TCP_SITE).xpos, np.cross(rot[:, 2], [0, 0, -1])])
        if np.linalg.norm(err) < 1e-6:
            break
        mujoco.mj_jacSite(model, d, jac[:3], jac[3:], model.site(C.TCP_SITE).id)
        j = jac[:, arm_v]
        d.qpos[arm_q] += j.T @ np.linalg.solve(j @ j.T + 1e-4 * np.eye(6), err)
    assert np.linalg.norm(err) < 1e-4, f"test IK did not converge for {target}"
    return d.qpos[arm_q].copy()


class _Rig:
    """Scene + a free 0.3 kg bottle (r 33 mm, h 200 mm) on the table."""

    def __init__(self) -> None:
        scene = Scene([])
        body = scene.spec.worldbody.add_body(name="bottle", pos=[0.35, 0.0, 0.1002])
        body.add_freejoint()
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.033, 0.1, 0], mass=0.3,
            friction=[0.8, 0.01, 0.001], condim=4,
        )  # fmt: skip
        self.model = scene.spec.compile()
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(C.HOME_KEY).id)
        self.arm_q = [self.model.joint(n).qposadr[0] for n in C.ARM_JOINTS]
        self.arm_act = [self.model.actuator(n).id for n in C.ARM_JOINTS]
        self.grip_act = self.model.actuator(C.GRIPPER_ACTUATOR).id
        self.finger = self.model.joint(C.FINGER_JOINTS[0]).qposadr[0]

    def gap(self) -> float:
        return 2 * (G.SLIDE_MAX - float(self.data.qpos[self.finger]))

    def move(self, q_target, seconds: float, grip_q: float) -> None:
        """Smooth joint interpolation tracked by the position actuators."""
        q_start = self.data.qpos[self.arm_q].copy()
        n = int(seconds / self.model.opt.timestep)
        for i in range(n):
            a = min(1.0, (i + 1) / (0.7 * n))
            s = 3 * a * a - 2 * a**3
            self.data.ctrl[self.arm_act] = q_start + s * (np.asarray(q_target) - q_start)
            self.data.ctrl[self.grip_act] = G.slide_from_q(grip_q)
            mujoco.mj_step(self.model, self.data)

    def teleport(self, q) -> None:
        self.data.qpos[self.arm_q] = q
        self.data.ctrl[self.arm_act] = q
        mujoco.mj_forward(self.model, self.data)


@pytest.fixture
def rig() -> _Rig:
    return _Rig()


def test_gripper_gap_follows_the_published_curve(rig: _Rig) -> None:
    q_pre = _ik(rig.model, rig.data, np.array([0.30, -0.2, 0.30]), [0, 0.3, 2.0, 1.57, 1.0, 0])
    rig.teleport(q_pre)
    for q, gap_mm in [(0.0, 111.6), (0.212, 89.0), (0.425, 64.1), (0.637, 34.2)]:
        rig.move(q_pre, 1.0, q)
        assert rig.gap() * 1000 == pytest.approx(gap_mm, abs=1.5), f"q={q}"
    rig.move(q_pre, 1.0, G.Q_CLOSED)
    assert rig.gap() < 0.002, "with nothing between them the pads close"
    assert G.q_from_gap(G.gap_from_q(0.3)) == pytest.approx(0.3, abs=1e-6)
    assert G.q_from_gap(0.0) == pytest.approx(G.Q_CONTACT)


def test_closed_gripper_holds_a_bottle_lifted_20cm_for_3s(rig: _Rig) -> None:
    q_pre = _ik(rig.model, rig.data, np.array([0.35, 0, 0.30]), [0, 0.3, 2.0, 1.57, 1.0, 0])
    q_grasp = _ik(rig.model, rig.data, np.array([0.35, 0, 0.16]), q_pre)
    q_lift = _ik(rig.model, rig.data, np.array([0.35, 0, 0.36]), q_grasp)
    rig.teleport(q_pre)
    rig.move(q_grasp, 2.0, G.Q_OPEN)
    rig.move(q_grasp, 1.0, G.Q_CLOSED)
    bottle = rig.data.body("bottle")
    tcp = rig.data.site(C.TCP_SITE)
    assert 0.060 < rig.gap() < 0.067, "pads stop at the bottle's 66 mm diameter"
    z0 = float(bottle.xpos[2])
    rel0 = bottle.xpos - tcp.xpos
    rig.move(q_lift, 2.5, G.Q_CLOSED)
    assert bottle.xpos[2] - z0 >= 0.195
    rel1 = bottle.xpos - tcp.xpos
    rig.move(q_lift, 3.0, G.Q_CLOSED)
    rel2 = bottle.xpos - tcp.xpos
    assert np.linalg.norm(rel1 - rel0) < 0.005, "bottle slipped while lifting"
    assert np.linalg.norm(rel2 - rel1) < 0.002, "bottle slipped while held for 3 s"
    assert all(w.number == 0 for w in rig.data.warning)


def test_bare_table_depth_matches_its_distance() -> None:
    with Scene([]) as scene:
        frame = scene.render()
        seg_table = _table_mask(scene)
    k = frame.intrinsics
    assert (k.width, k.height) == (640, 480)
    assert k.fy == pytest.approx(240 / np.tan(np.radians(21)), rel=1e-6)
    v, u = np.nonzero(seg_table)
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, dtype=float)], 1)
    rot, t = frame.T_world_camera[:3, :3], frame.T_world_camera[:3, 3]
    # Depth z along the optical axis where the ray meets the table plane z_world = 0.
    z_expected = -t[2] / (rays @ rot.T)[:, 2]
    err = np.abs(frame.depth[v, u] - z_expected)
    assert len(u) > 100_000, "the table fills much of the view"
    assert np.percentile(err, 99) < 0.005
    assert np.median(err) < 0.002


def test_whole_table_is_in_view() -> None:
    with Scene([]) as scene:
        t = scene.camera_pose()
        k = scene.cfg.camera.intrinsics
    (x0, x1), (y0, y1) = C.TABLE_X_RANGE, C.TABLE_Y_RANGE
    for corner in [(x0, y0), (x0, y1), (x1, y0), (x1, y1)]:
        p_cam = t[:3, :3].T @ (np.array([*corner, 0.0]) - t[:3, 3])
        u, v = k.fx * p_cam[0] / p_cam[2] + k.cx, k.fy * p_cam[1] / p_cam[2] + k.cy
        assert p_cam[2] > 0 and 0 <= u < k.width and 0 <= v < k.height, (
            f"corner {corner} not in view"
        )


def test_depth_noise_is_seeded_and_bounded() -> None:
    cfg = SceneConfig(camera=CameraConfig(depth_noise=True))
    with Scene([], cfg) as scene:
        a = scene.render(np.random.default_rng(1)).depth
        b = scene.render(np.random.default_rng(1)).depth
        c = scene.render(np.random.default_rng(2)).depth
    with Scene([]) as scene:
        clean = scene.render().depth
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    both = (a > 0) & (clean > 0)
    assert np.median(np.abs(a[both] - clean[both])) < 0.004


def _table_mask(scene: Scene) -> np.ndarray:
    r = scene.renderer
    r.enable_segmentation_rendering()
    r.update_scene(scene.data, camera=C.CAMERA)
    seg = r.render()
    r.disable_segmentation_rendering()
    table = scene.model.geom(C.TABLE_GEOM).id
    mask = (seg[..., 0] == table) & (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM))
    # Skip the rim: at the edge a pixel may see the table's side.
    from scipy.ndimage import binary_erosion

    return binary_erosion(mask, iterations=3)
