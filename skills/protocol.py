"""The robot interface: key expressions and payload types shared by the robot node and its clients.

numpy only: no torch, no mujoco, no zenoh at import. The sim node (`world.node`) and any
real-robot bridge import this module and nothing else from `skills`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera intrinsics [px]; OpenCV convention (x right, y down, z forward)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0 or self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"invalid intrinsics: {self}")

    @property
    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_dict(self) -> dict[str, float | int]:
        return {
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Intrinsics:
        return cls(
            width=int(d["width"]),
            height=int(d["height"]),
            fx=float(d["fx"]),
            fy=float(d["fy"]),
            cx=float(d["cx"]),
            cy=float(d["cy"]),
        )


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One camera frame: colour, metric depth and where the camera was.

    rgb: (H, W, 3) uint8. depth: (H, W) float32 [m] along the optical axis, 0 where the
    sensor has no reading. T_world_camera: (4, 4) pose of the camera in the world frame,
    OpenCV axes (x right, y down, z forward).
    """

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: Intrinsics
    T_world_camera: np.ndarray
    stamp: float = 0.0  # [s] robot clock

    def __post_init__(self) -> None:
        h, w = self.intrinsics.height, self.intrinsics.width
        if self.rgb.shape != (h, w, 3) or self.rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be ({h}, {w}, 3) uint8, got {self.rgb.shape} {self.rgb.dtype}")
        if self.depth.shape != (h, w):
            raise ValueError(f"depth must be ({h}, {w}), got {self.depth.shape}")
        if self.T_world_camera.shape != (4, 4):
            raise ValueError("T_world_camera must be 4x4")

    def points_camera(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Back-project valid depth pixels (optionally inside `mask`) to camera-frame points (N, 3)."""
        valid = self.depth > 0
        if mask is not None:
            valid &= mask
        v, u = np.nonzero(valid)
        z = self.depth[v, u].astype(np.float64)
        k = self.intrinsics
        return np.stack([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z], axis=1)

    def points_world(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Valid depth pixels as world-frame points (N, 3) [m]."""
        p = self.points_camera(mask)
        rot, t = self.T_world_camera[:3, :3], self.T_world_camera[:3, 3]
        return p @ rot.T + t
