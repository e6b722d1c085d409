"""The robot description served on `robot/description` (like ROS's robot_description).

The arm + gripper MJCF with the static workspace it is mounted in (the table), and the
limits a motion planner needs. Clients build their kinematic model from this and never read
world/ files; a real Gen3 Lite bridge serves the same document for the real cell.
"""

from __future__ import annotations

import mujoco

from world import constants as C

# Published limits (shared/ref/gen3_lite.md): URDF velocities, MoveIt accelerations.
VELOCITY_LIMITS = (1.6, 1.6, 1.6, 1.6, 1.6, 3.2)  # [rad/s]
ACCELERATION_LIMITS = (0.86, 0.43, 0.34, 0.86, 8.6, 8.6)  # [rad/s^2]
CARTESIAN_LIMITS = {"linear_velocity": 0.3, "angular_velocity": 0.85}  # [m/s], [rad/s]


def description_xml() -> str:
    """Arm MJCF plus the table as a static collision box (no objects, no camera)."""
    spec = mujoco.MjSpec.from_file(str(C.ARM_XML))
    sx, sy = C.TABLE_SIZE_XY
    cx, cy = C.TABLE_CENTER_XY
    spec.worldbody.add_geom(
        name=C.TABLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[sx / 2, sy / 2, C.TABLE_THICKNESS / 2],
        pos=[cx, cy, -C.TABLE_THICKNESS / 2],
        rgba=[0.7, 0.6, 0.48, 1],
    )
    return spec.to_xml()


def description() -> dict:
    """The `robot/description` payload (JSON-serialisable)."""
    from world.gripper import MAX_GAP, Q_CLOSED, Q_CONTACT, Q_OPEN

    return {
        "name": "gen3_lite",
        "mjcf": description_xml(),
        "arm_joints": list(C.ARM_JOINTS),
        "tcp_site": C.TCP_SITE,
        "table_geom": C.TABLE_GEOM,
        "gripper_geoms": list(C.GRIPPER_GEOMS),
        "velocity_limits": list(VELOCITY_LIMITS),
        "acceleration_limits": list(ACCELERATION_LIMITS),
        "cartesian_limits": dict(CARTESIAN_LIMITS),
        "gripper": {
            "q_open": Q_OPEN,
            "q_closed": Q_CLOSED,
            "q_contact": Q_CONTACT,
            "max_gap": MAX_GAP,
        },
        "home": [
            float(v) for v in mujoco.MjModel.from_xml_path(str(C.ARM_XML)).key(C.HOME_KEY).qpos[:6]
        ],
        "table": {
            "center": [*C.TABLE_CENTER_XY, 0.0],
            "size": [*C.TABLE_SIZE_XY],
            "top_z": 0.0,
        },
        "reach_band": list(C.REACH_BAND),
        "show_spot": list(C.SHOW_SPOT),
        "handover_spot": list(C.HANDOVER_SPOT),
    }
