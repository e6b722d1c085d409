"""The robot interface: key expressions and payload types shared by the robot node and its clients.

numpy only: no torch, no mujoco, no zenoh at import. The sim node (`world.node`) and any
real-robot bridge import this module and nothing else from `skills`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from skills.errors import PgaError

DEFAULT_ROBOT = "sim"
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


class Keys:
    """Key expressions under `pga/<robot>/` (shared/DESIGN.md, "The robot interface")."""

    def __init__(self, robot: str = DEFAULT_ROBOT) -> None:
        if not robot or any(c in robot for c in "/*$?#@ "):
            raise ValueError(f"invalid robot name {robot!r}: use letters, digits, - or _")
        self.robot = robot
        base = f"pga/{robot}"
        self.description = f"{base}/robot/description"
        self.state = f"{base}/robot/state"
        self.camera = f"{base}/robot/camera"
        self.trajectory = f"{base}/robot/trajectory"
        self.gripper = f"{base}/robot/gripper"
        self.stop = f"{base}/robot/stop"
        self.sim_objects = f"{base}/sim/objects"
        self.sim_place = f"{base}/sim/place"
        self.sim_reset = f"{base}/sim/reset"
        self.alive = f"{base}/alive/robot"  # liveliness token of the robot node
        self.agent_say = f"{base}/agent/say"
        self.agent_events = f"{base}/agent/events"
        self.agent_memory = f"{base}/agent/memory"
        self.agent_alive = f"{base}/alive/agent"


def zenoh_config(
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    mode: str = "peer",
) -> dict:
    """A Zenoh session config as a JSON-able dict: explicit endpoints, no scouting.

    Multicast and gossip scouting are off, so a session talks only to the endpoints named
    here: by default nothing leaves the loopback interface (shared/ref/stack-notes.md, 3).
    Pass it to `zenoh.Config.from_json5(json.dumps(cfg))`.
    """
    for endpoint in [*(listen or []), *(connect or [])]:
        check_endpoint(endpoint)
    cfg: dict = {
        "mode": mode,
        "listen": {"endpoints": list(listen or [])},
        "connect": {"endpoints": list(connect or [])},
        "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    }
    return cfg


ENDPOINT_PROTOCOLS = ("tcp", "udp", "tls", "quic", "ws", "unixsock-stream")


class BadEndpointError(PgaError, ValueError):
    """An endpoint that is not `PROTOCOL/ADDRESS:PORT`."""


def check_endpoint(endpoint: str) -> str:
    """`endpoint` if it reads as a Zenoh endpoint (`tcp/127.0.0.1:7447`), else a
    BadEndpointError that says what one looks like — before Zenoh gets to refuse it."""
    proto, sep, address = str(endpoint).partition("/")
    if proto == "unixsock-stream" and address:
        return endpoint
    host, colon, port = address.split("#")[0].split("?")[0].rpartition(":")  # #iface=lo etc.
    good = sep and proto in ENDPOINT_PROTOCOLS and colon and host and port.isdigit()
    if not good or not 0 < int(port) < 65536:
        raise BadEndpointError(
            f"{str(endpoint)[:80]!r} is not an endpoint: write PROTOCOL/ADDRESS:PORT, "
            "e.g. tcp/127.0.0.1:7447"
        )
    return endpoint


def ok(**fields: object) -> dict:
    """A successful command reply."""
    return {"ok": True, **fields}


def error(message: str, **fields: object) -> dict:
    """A failed command reply; `message` says what went wrong and what to do."""
    return {"ok": False, "error": message, **fields}


@dataclass(frozen=True)
class RobotState:
    """What `robot/state` publishes: joints [rad, rad/s], gripper, tool pose, flags."""

    q: tuple[float, ...]
    qd: tuple[float, ...]
    gripper_q: float  # [rad] right_finger_bottom_joint angle (0 open, ~0.78 pads touch)
    gripper_gap: float  # [m] between the pads
    tcp_pos: tuple[float, float, float]  # [m] world frame
    tcp_quat: tuple[float, float, float, float]  # wxyz
    moving: bool
    holding: bool
    time: float  # [s] robot clock

    def to_dict(self) -> dict:
        return {
            "q": list(self.q),
            "qd": list(self.qd),
            "gripper_q": self.gripper_q,
            "gripper_gap": self.gripper_gap,
            "tcp_pos": list(self.tcp_pos),
            "tcp_quat": list(self.tcp_quat),
            "moving": self.moving,
            "holding": self.holding,
            "time": self.time,
        }

    @classmethod
    def from_dict(cls, d: dict) -> RobotState:
        return cls(
            q=tuple(float(v) for v in d["q"]),
            qd=tuple(float(v) for v in d["qd"]),
            gripper_q=float(d["gripper_q"]),
            gripper_gap=float(d["gripper_gap"]),
            tcp_pos=_triple(d["tcp_pos"]),
            tcp_quat=_quad(d["tcp_quat"]),
            moving=bool(d["moving"]),
            holding=bool(d["holding"]),
            time=float(d["time"]),
        )


def _triple(v: object) -> tuple[float, float, float]:
    a = [float(x) for x in v]  # type: ignore[attr-defined]
    if len(a) != 3:
        raise ValueError(f"expected 3 numbers, got {len(a)}")
    return (a[0], a[1], a[2])


def _quad(v: object) -> tuple[float, float, float, float]:
    a = [float(x) for x in v]  # type: ignore[attr-defined]
    if len(a) != 4:
        raise ValueError(f"expected 4 numbers, got {len(a)}")
    return (a[0], a[1], a[2], a[3])


GRIPPER_COMMANDS = ("open", "close", "move")
DEPTH_PNG_SCALE = 1000.0  # 16-bit depth PNG units per metre (1 mm)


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
            raise ValueError(
                f"rgb must be ({h}, {w}, 3) uint8, got {self.rgb.shape} {self.rgb.dtype}"
            )
        if self.depth.shape != (h, w):
            raise ValueError(f"depth must be ({h}, {w}), got {self.depth.shape}")
        if self.T_world_camera.shape != (4, 4):
            raise ValueError("T_world_camera must be 4x4")

    def points_camera(self, mask: np.ndarray | None = None) -> np.ndarray:
        """Back-project valid depth pixels (optionally inside `mask`) to camera points (N, 3)."""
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


def encode_frame(frame: RGBDFrame) -> tuple[bytes, bytes, dict]:
    """RGB PNG, 16-bit depth PNG [mm] and the JSON metadata of a frame (for `robot/camera`)."""
    import io

    from PIL import Image

    rgb_buf, depth_buf = io.BytesIO(), io.BytesIO()
    Image.fromarray(frame.rgb).save(rgb_buf, format="PNG", compress_level=1)
    depth_mm = np.clip(np.round(frame.depth * DEPTH_PNG_SCALE), 0, 65535).astype(np.uint16)
    Image.fromarray(depth_mm).save(depth_buf, format="PNG", compress_level=1)
    meta = {
        "intrinsics": frame.intrinsics.to_dict(),
        "T_world_camera": frame.T_world_camera.tolist(),
        "stamp": frame.stamp,
        "depth_scale": DEPTH_PNG_SCALE,
    }
    return rgb_buf.getvalue(), depth_buf.getvalue(), meta


def decode_frame(rgb_png: bytes, depth_png: bytes, meta: dict) -> RGBDFrame:
    """Inverse of `encode_frame`; raises ValueError on anything malformed."""
    import io

    from PIL import Image, UnidentifiedImageError

    try:
        intr = Intrinsics.from_dict(meta["intrinsics"])
        scale = float(meta.get("depth_scale", DEPTH_PNG_SCALE))
        stamp = float(meta.get("stamp", 0.0))
        pose = np.asarray(meta["T_world_camera"], dtype=np.float64)
        if not 0 < intr.width * intr.height <= MAX_FRAME_PIXELS:
            raise ValueError(f"a camera of {intr.width} x {intr.height} pixels")
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"a depth scale of {scale}")
        # the headers first: a PNG of a few KB can declare 13,000 x 13,000 pixels (1.6 GB
        # decoded) or 100,000 x 100,000 (PIL's bomb error)
        rgb_img, depth_img = Image.open(io.BytesIO(rgb_png)), Image.open(io.BytesIO(depth_png))
        for what, img in (("colour", rgb_img), ("depth", depth_img)):
            if img.size != (intr.width, intr.height):
                raise ValueError(f"the {what} image is {img.size[0]} x {img.size[1]}, the "
                                 f"intrinsics say {intr.width} x {intr.height}")  # fmt: skip
        rgb = np.asarray(rgb_img.convert("RGB"))
        depth = np.asarray(depth_img, dtype=np.float32) / scale
    except (UnidentifiedImageError, OSError, KeyError, TypeError, AttributeError, ValueError,
            OverflowError, Image.DecompressionBombError) as exc:  # fmt: skip
        raise ValueError(f"malformed camera frame: {exc}") from None
    return RGBDFrame(rgb.copy(), depth, intr, pose, stamp)


MAX_FRAME_PIXELS = 4096 * 4096  # a camera frame larger than this is not one of ours
MAX_TRAJECTORY_S = 600.0  # [s] the longest trajectory the arm takes (a pick is seconds)


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """A time-sampled arm trajectory: the payload of `robot/trajectory`.

    times: (N,) [s], strictly increasing from 0. positions: (N, J) [rad] and velocities:
    (N, J) [rad/s], one column per arm joint in the description's `arm_joints` order
    (J = 6 for the Gen3 Lite). The arrays are copied and made read-only.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray

    def __post_init__(self) -> None:
        for name in ("times", "positions", "velocities"):
            try:
                value = np.array(getattr(self, name), dtype=np.float64)
            except (OverflowError, TypeError) as exc:  # an integer of 400 digits, a string
                raise ValueError(f"trajectory {name} must be numbers ({exc})") from None
            if not np.all(np.isfinite(value)):
                raise ValueError(f"trajectory {name} must be finite numbers (no NaN or inf)")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        t, q, qd = self.times, self.positions, self.velocities
        if t.ndim != 1 or t.size == 0:
            raise ValueError(f"times must be a non-empty (N,) array, got shape {t.shape}")
        if q.ndim != 2 or q.shape[0] != t.size or q.shape[1] == 0:
            raise ValueError(f"positions must be ({t.size}, J), got shape {q.shape}")
        if qd.shape != q.shape:
            raise ValueError(f"velocities must match positions {q.shape}, got {qd.shape}")
        if t[0] != 0.0:
            raise ValueError(f"times must start at 0 s, got {t[0]}")
        if np.any(np.diff(t) <= 0.0):
            k = int(np.argmax(np.diff(t) <= 0.0))
            raise ValueError(f"times must increase strictly: t[{k + 1}] = {t[k + 1]} <= {t[k]}")
        if t[-1] > MAX_TRAJECTORY_S:  # 1e308 s would keep the arm "executing" for ever
            raise ValueError(f"a trajectory of {t[-1]:.4g} s; at most {MAX_TRAJECTORY_S:.0f} s")

    @property
    def duration(self) -> float:
        """Time of the last sample [s]."""
        return float(self.times[-1])

    @property
    def n_joints(self) -> int:
        return int(self.positions.shape[1])

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions [rad] and velocities [rad/s] at time `t` [s].

        Cubic Hermite interpolation between samples (it honours both the positions and the
        velocities); before 0 the first sample, after `duration` the last one.
        """
        times = self.times
        if t <= 0.0 or times.size == 1:
            return self.positions[0].copy(), self.velocities[0].copy()
        if t >= times[-1]:
            return self.positions[-1].copy(), self.velocities[-1].copy()
        k = int(np.searchsorted(times, t, side="right")) - 1
        h = times[k + 1] - times[k]
        u = (t - times[k]) / h
        p0, p1 = self.positions[k], self.positions[k + 1]
        m0, m1 = self.velocities[k] * h, self.velocities[k + 1] * h
        u2, u3 = u * u, u * u * u
        q = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0
        q = q + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1
        dq = (6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0
        dq = dq + (-6 * u2 + 6 * u) * p1 + (3 * u2 - 2 * u) * m1
        return q, dq / h

    def limit_violations(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        max_velocity: np.ndarray,
        max_acceleration: np.ndarray,
        *,
        names: tuple[str, ...] | None = None,
        rel_tol: float = 0.01,
        require_rest: bool = True,
    ) -> list[str]:
        """What in this trajectory breaks the given per-joint limits; empty when it is safe.

        Limits in [rad], [rad/s], [rad/s²], one per joint. Velocities are checked as reported
        and as finite differences of the positions, accelerations as finite differences of
        the velocities and second differences of the positions, all with a relative
        tolerance `rel_tol` for sampling. The reported velocities must agree with the
        positions (within 5 % of the limit), and with `require_rest` the trajectory starts
        and ends at rest. One message per joint and check (the worst sample).
        """
        j = self.n_joints
        limit_arrays = [
            np.asarray(v, dtype=float) for v in (lower, upper, max_velocity, max_acceleration)
        ]
        if any(v.shape != (j,) for v in limit_arrays):
            return [f"limits are not given for the trajectory's {j} joints"]
        lo, hi, vmax, amax = limit_arrays
        names = names or tuple(f"joint {i + 1}" for i in range(j))
        t, q, qd = self.times, self.positions, self.velocities
        out: list[str] = []

        def worst(
            values: np.ndarray, limit: np.ndarray, what: str, unit: str, at: np.ndarray
        ) -> None:
            for i in range(j):
                k = int(np.argmax(np.abs(values[:, i])))
                if abs(values[k, i]) > limit[i]:
                    out.append(
                        f"{names[i]} {what} {values[k, i]:.3f} {unit} at t = {at[k]:.2f} s "
                        f"exceeds its limit {limit[i]:.3f} {unit}"
                    )

        for i in range(j):
            if q[:, i].min() < lo[i] - 1e-6 or q[:, i].max() > hi[i] + 1e-6:
                out.append(
                    f"{names[i]} leaves its range [{lo[i]:.2f}, {hi[i]:.2f}] rad "
                    f"(min {q[:, i].min():.3f}, max {q[:, i].max():.3f})"
                )
        slack = 1.0 + rel_tol
        worst(qd, vmax * slack, "velocity", "rad/s", t)
        if t.size >= 2:
            h = np.diff(t)[:, None]
            fd_v = np.diff(q, axis=0) / h
            worst(fd_v, vmax * slack, "velocity (from positions)", "rad/s", t[:-1])
            worst(np.diff(qd, axis=0) / h, amax * slack, "acceleration", "rad/s²", t[:-1])
            mismatch = fd_v - 0.5 * (qd[1:] + qd[:-1])
            worst(mismatch, 0.05 * vmax, "velocity mismatch with positions", "rad/s", t[:-1])
        if t.size >= 3:
            h0, h1 = np.diff(t)[:-1, None], np.diff(t)[1:, None]
            fd_a = 2.0 * (fd_v[1:] - fd_v[:-1]) / (h0 + h1)
            worst(fd_a, amax * slack, "acceleration (from positions)", "rad/s²", t[1:-1])
        if require_rest:
            for label, v in (("start", qd[0]), ("end", qd[-1])):
                if np.max(np.abs(v)) > 1e-6:
                    out.append(f"trajectory does not {label} at rest: velocities {np.round(v, 4)}")
        return out

    def to_dict(self) -> dict[str, list]:
        """JSON-friendly form: plain lists of floats."""
        return {
            "times": self.times.tolist(),
            "positions": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
        }

    @classmethod
    def from_dict(cls, d: dict) -> JointTrajectory:
        try:
            return cls(
                times=np.asarray(d["times"], dtype=float),
                positions=np.asarray(d["positions"], dtype=float),
                velocities=np.asarray(d["velocities"], dtype=float),
            )
        except KeyError as e:
            raise ValueError(
                f"trajectory payload lacks {e}; it needs times, positions, velocities"
            ) from e
