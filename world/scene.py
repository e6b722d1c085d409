"""The simulated home scene: the Gen3 Lite at an 80 x 60 cm table, an RGB-D camera, objects.

`Scene` owns one compiled MuJoCo model with every object of a household as a free body.
Objects that are not on the table rest in a storage area on the floor, out of the camera's
view, so laying a new arrangement only moves bodies and never recompiles the model.
Rendering needs `MUJOCO_GL=egl` on a machine without a display.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from skills.protocol import Intrinsics, RGBDFrame
from world import constants as C

if TYPE_CHECKING:
    from world.catalog import Instance

log = logging.getLogger(__name__)

FLOOR_Z = -0.75  # [m] the floor, below the table top
STORAGE_ORIGIN = (-1.6, -1.2)  # [m] first storage slot on the floor, behind the camera
STORAGE_PITCH = 0.3  # [m] spacing of storage slots
STORAGE_COLUMNS = 8


@dataclass(frozen=True)
class CameraConfig:
    """A RealSense-D435-like RGB-D camera on the robot's side of the table."""

    width: int = 640  # [px]
    height: int = 480  # [px]
    fovy: float = 42.0  # [deg] vertical field of view (D435 colour: 42 deg)
    pos: tuple[float, float, float] = (-0.30, 0.0, 0.95)  # [m] world frame
    lookat: tuple[float, float, float] = (0.27, 0.0, 0.0)  # [m] a point on the table
    depth_noise: bool = False  # add D435-like depth noise and edge dropout
    depth_range: tuple[float, float] = (0.2, 3.0)  # [m] valid sensor range

    @property
    def intrinsics(self) -> Intrinsics:
        f = (self.height / 2) / math.tan(math.radians(self.fovy) / 2)
        return Intrinsics(self.width, self.height, f, f, self.width / 2, self.height / 2)

    def xyaxes(self) -> tuple[float, ...]:
        """MuJoCo camera axes: x right, y up, looking along -z."""
        forward = np.subtract(self.lookat, self.pos)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return (*right.tolist(), *up.tolist())


@dataclass(frozen=True)
class SceneConfig:
    camera: CameraConfig = field(default_factory=CameraConfig)
    shadows: bool = False  # soft shadows look nicer but cost 2-4x the render time on CPU


def _add_environment(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    """Floor, table, lights, camera and the show / handover markers."""
    spec.visual.global_.offwidth = max(cfg.camera.width, 640)
    spec.visual.global_.offheight = max(cfg.camera.height, 480)
    spec.visual.quality.shadowsize = 2048
    spec.visual.headlight.ambient = [0.4, 0.4, 0.4]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.stat.center = [0.25, 0.0, 0.0]
    spec.stat.extent = 1.0

    floor_tex = spec.add_texture(
        name="floor_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.42, 0.40, 0.38],
        rgb2=[0.36, 0.34, 0.33],
        width=256,
        height=256,
    )
    spec.add_material(name="floor_mat", texrepeat=[6, 6], reflectance=0.0).textures[
        mujoco.mjtTextureRole.mjTEXROLE_RGB
    ] = floor_tex.name
    table_tex = spec.add_texture(
        name="table_tex",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT,
        mark=mujoco.mjtMark.mjMARK_RANDOM,
        random=0.02,
        rgb1=[0.70, 0.60, 0.48],
        markrgb=[0.62, 0.52, 0.40],
        width=512,
        height=512,
    )
    spec.add_material(name="table_mat", texrepeat=[2, 2], reflectance=0.0).textures[
        mujoco.mjtTextureRole.mjTEXROLE_RGB
    ] = table_tex.name

    world = spec.worldbody
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[6, 6, 0.1],
        pos=[0, 0, FLOOR_Z],
        material="floor_mat",
    )
    sx, sy = C.TABLE_SIZE_XY
    cx, cy = C.TABLE_CENTER_XY
    world.add_geom(
        name=C.TABLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[sx / 2, sy / 2, C.TABLE_THICKNESS / 2],
        pos=[cx, cy, -C.TABLE_THICKNESS / 2],
        material="table_mat",
        friction=[0.8, 0.005, 0.0001],
    )
    leg_h = -FLOOR_Z - C.TABLE_THICKNESS
    for i, (lx, ly) in enumerate(
        [(cx - sx / 2 + 0.04, cy - sy / 2 + 0.04), (cx - sx / 2 + 0.04, cy + sy / 2 - 0.04),
         (cx + sx / 2 - 0.04, cy - sy / 2 + 0.04), (cx + sx / 2 - 0.04, cy + sy / 2 - 0.04)]
    ):  # fmt: skip
        world.add_geom(
            name=f"table_leg_{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.025, 0.025, leg_h / 2],
            pos=[lx, ly, FLOOR_Z + leg_h / 2],
            rgba=[0.45, 0.36, 0.28, 1],
        )
    # Markers are flat decals, visual only: the table plane stays a plane for perception.
    world.add_geom(
        name="show_spot",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.05, 0.0004, 0],
        pos=[*C.SHOW_SPOT, 0.0004],
        rgba=[0.85, 0.80, 0.70, 1],
        contype=0,
        conaffinity=0,
        group=1,
    )
    hx, hy, _ = C.HANDOVER_SPOT
    world.add_geom(
        name="handover_tray",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.07, 0.07, 0.0004],
        pos=[hx, hy, 0.0004],
        rgba=[0.55, 0.62, 0.70, 1],
        contype=0,
        conaffinity=0,
        group=1,
    )

    # Light from above (shadows optional) and from the camera's side at a low angle, so that the
    # upright faces the camera sees (labels on bottles, mugs, cans) are lit as well as the tops.
    world.add_light(
        name="sun", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, pos=[0.3, -0.3, 2.5],
        dir=[-0.1, 0.15, -1.0], diffuse=[0.5, 0.5, 0.48], specular=[0.1, 0.1, 0.1],
        castshadow=cfg.shadows,
    )  # fmt: skip
    world.add_light(
        name="front", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, pos=[-1.0, 0.0, 1.0],
        dir=[1.0, 0.2, -0.5], diffuse=[0.45, 0.45, 0.45], specular=[0, 0, 0], castshadow=False,
    )  # fmt: skip

    cam = cfg.camera
    camera = world.add_camera(name=C.CAMERA, pos=list(cam.pos), fovy=cam.fovy)
    camera.alt.type = mujoco.mjtOrientation.mjORIENTATION_XYAXES
    camera.alt.xyaxes = list(cam.xyaxes())


def storage_pose(slot: int) -> tuple[float, float, float]:
    """Where object number `slot` waits on the floor when it is not on the table [m]."""
    row, col = divmod(slot, STORAGE_COLUMNS)
    x0, y0 = STORAGE_ORIGIN
    return (x0 - row * STORAGE_PITCH, y0 + col * STORAGE_PITCH, FLOOR_Z)


def build_spec(instances: Sequence[Instance], cfg: SceneConfig | None = None) -> mujoco.MjSpec:
    """The whole scene as an MjSpec: arm + environment + one free body per instance."""
    cfg = cfg or SceneConfig()
    spec = mujoco.MjSpec.from_file(str(C.ARM_XML))
    _add_environment(spec, cfg)
    names = [inst.name for inst in instances]
    if len(set(names)) != len(names):
        raise ValueError(
            f"duplicate instances in scene: {sorted(n for n in names if names.count(n) > 1)}"
        )
    if instances:
        from world.objects import add_object  # the catalog's geometry lives there

    for slot, inst in enumerate(instances):
        add_object(spec, spec.worldbody, inst, inst.name, pos=storage_pose(slot))
    return spec


class Scene:
    """A compiled scene with its renderer. Use as a context manager (the GL context is freed)."""

    def __init__(self, instances: Sequence[Instance], cfg: SceneConfig | None = None) -> None:
        self.cfg = cfg or SceneConfig()
        self.instances = {inst.name: inst for inst in instances}
        self.spec = build_spec(instances, self.cfg)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        self._renderer: mujoco.Renderer | None = None
        self._body_ids = {name: self.model.body(name).id for name in self.instances}
        self._slots = {name: i for i, name in enumerate(self.instances)}
        self._geom_object = self._geom_to_object_index()
        self.reset()

    # -- lifecycle ---------------------------------------------------------------------------
    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def reset(self) -> None:
        """Arm at `home`, gripper open, every object in storage."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(C.HOME_KEY).id)
        for name in self.instances:
            self.park(name)
        mujoco.mj_forward(self.model, self.data)

    # -- objects -----------------------------------------------------------------------------
    @property
    def object_names(self) -> list[str]:
        return list(self.instances)

    def _qpos_adr(self, name: str) -> int:
        body = self.model.body(name)
        return int(self.model.jnt_qposadr[body.jntadr[0]])

    def _qvel_adr(self, name: str) -> int:
        body = self.model.body(name)
        return int(self.model.jnt_dofadr[body.jntadr[0]])

    def set_object_pose(
        self, name: str, pos: Sequence[float], quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0)
    ) -> None:
        """Teleport an object (world frame, [m], wxyz quaternion) and zero its velocity."""
        a, v = self._qpos_adr(name), self._qvel_adr(name)
        self.data.qpos[a : a + 3] = pos
        self.data.qpos[a + 3 : a + 7] = np.asarray(quat) / np.linalg.norm(quat)
        self.data.qvel[v : v + 6] = 0.0

    def object_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        a = self._qpos_adr(name)
        return self.data.qpos[a : a + 3].copy(), self.data.qpos[a + 3 : a + 7].copy()

    def park(self, name: str) -> None:
        self.set_object_pose(name, storage_pose(self._slots[name]))

    def on_table(self) -> list[str]:
        """Objects whose body origin is above the table top and inside its edges."""
        (x0, x1), (y0, y1) = C.TABLE_X_RANGE, C.TABLE_Y_RANGE
        names = []
        for name in self.instances:
            p, _ = self.object_pose(name)
            if x0 <= p[0] <= x1 and y0 <= p[1] <= y1 and p[2] > -0.05:
                names.append(name)
        return names

    def step(self, seconds: float) -> None:
        n = max(1, round(seconds / self.model.opt.timestep))
        mujoco.mj_step(self.model, self.data, nstep=n)

    # -- camera ------------------------------------------------------------------------------
    @property
    def renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            if "MUJOCO_GL" not in os.environ:
                log.warning("MUJOCO_GL is not set; offscreen rendering needs MUJOCO_GL=egl")
            cam = self.cfg.camera
            self._renderer = mujoco.Renderer(self.model, cam.height, cam.width)
        return self._renderer

    def camera_pose(self) -> np.ndarray:
        """T_world_camera (4x4), OpenCV axes (x right, y down, z forward)."""
        cam = self.data.camera(C.CAMERA)
        t = np.eye(4)
        t[:3, :3] = cam.xmat.reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        t[:3, 3] = cam.xpos
        return t

    def render(self, rng: np.random.Generator | None = None) -> RGBDFrame:
        """Colour + metric depth from the table camera. `rng` drives depth noise when enabled."""
        r = self.renderer
        r.update_scene(self.data, camera=C.CAMERA)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(self.data, camera=C.CAMERA)
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        lo, hi = self.cfg.camera.depth_range
        depth[(depth < lo) | (depth > hi)] = 0.0
        if self.cfg.camera.depth_noise:
            depth = add_depth_noise(depth, rng or np.random.default_rng(0))
        return RGBDFrame(rgb, depth, self.cfg.camera.intrinsics, self.camera_pose(), self.data.time)

    def _geom_to_object_index(self) -> np.ndarray:
        """geom id -> index into object_names, or -1 (arm, table, floor)."""
        out = np.full(self.model.ngeom, -1, dtype=np.int32)
        index = {bid: i for i, bid in enumerate(self._body_ids.values())}
        for g in range(self.model.ngeom):
            out[g] = index.get(int(self.model.geom_bodyid[g]), -1)
        return out

    def segmentation(self) -> np.ndarray:
        """(H, W) int32: index into `object_names` of the object seen at each pixel, -1 elsewhere.

        Simulation truth, for scoring and for the sampler's checks only.
        """
        r = self.renderer
        r.enable_segmentation_rendering()
        r.update_scene(self.data, camera=C.CAMERA)
        seg = r.render()
        r.disable_segmentation_rendering()
        ids, types = seg[..., 0], seg[..., 1]
        is_geom = (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        out = np.full(ids.shape, -1, dtype=np.int32)
        out[is_geom] = self._geom_object[ids[is_geom]]
        return out

    def truth_boxes(self, min_pixels: int = 30) -> dict[str, tuple[int, int, int, int]]:
        """Simulation truth: visible 2D box (x1, y1, x2, y2) [px] of each object in view."""
        seg = self.segmentation()
        boxes = {}
        for i, name in enumerate(self.instances):
            v, u = np.nonzero(seg == i)
            if len(u) >= min_pixels:
                boxes[name] = (int(u.min()), int(v.min()), int(u.max()) + 1, int(v.max()) + 1)
        return boxes


def add_depth_noise(depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """D435-like depth: noise growing with z^2, 1 mm quantisation, dropout at depth edges."""
    out = depth.copy()
    valid = out > 0
    sigma = 0.0008 + 0.0020 * out**2  # [m]; ~2.8 mm at 1 m, in line with the D435's <2 % at 2 m
    out[valid] += rng.normal(0.0, 1.0, size=int(valid.sum())).astype(np.float32) * sigma[valid]
    out = np.round(out * 1000.0) / 1000.0
    gy, gx = np.gradient(depth)
    edge = np.hypot(gx, gy) > 0.02
    drop = edge & (rng.random(depth.shape) < 0.5)
    out[drop] = 0.0
    return out.astype(np.float32)
