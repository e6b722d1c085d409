"""Names and fixed numbers of the simulated home, in one place (metres, radians, kg).

World frame: origin at the centre of the arm's mounting plate, on the table top; +x points
across the table towards the person, +z up. The table top is the plane z = 0.
"""

from __future__ import annotations

from pathlib import Path

ASSETS_DIR = Path(__file__).parent / "assets"
HOUSEHOLDS_DIR = Path(__file__).parent / "households"
ARM_XML = ASSETS_DIR / "gen3_lite.xml"

# MuJoCo names (menagerie conventions).
ARM_JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
FINGER_JOINTS = ("right_finger_joint", "left_finger_joint")
GRIPPER_ACTUATOR = "gripper"
TCP_SITE = "tcp"
FLANGE_SITE = "flange"
HOME_KEY = "home"
CAMERA = "camera"
TABLE_GEOM = "table"
GRIPPER_GEOMS = (
    "right_pad",
    "left_pad",
    "right_finger_link",
    "left_finger_link",
    "grip_body_collision",
)

# Table: 80 cm wide (y) x 60 cm deep (x); the arm stands 5 cm in from the near edge.
TABLE_SIZE_XY = (0.60, 0.80)  # [m] depth along x, width along y
TABLE_CENTER_XY = (0.25, 0.0)  # [m]
TABLE_THICKNESS = 0.04  # [m]
TABLE_X_RANGE = (
    TABLE_CENTER_XY[0] - TABLE_SIZE_XY[0] / 2,
    TABLE_CENTER_XY[0] + TABLE_SIZE_XY[0] / 2,
)
TABLE_Y_RANGE = (-TABLE_SIZE_XY[1] / 2, TABLE_SIZE_XY[1] / 2)

# Where the arm can pick from above: horizontal distance from the joint-1 axis [m].
# Measured top-down reach of the Gen3 Lite at table height is about 0.15-0.525 m
# (shared/ref/gen3_lite.md); keep a margin on both sides.
REACH_BAND = (0.20, 0.48)

# Spots on the table [m], world frame.
SHOW_SPOT = (0.33, 0.0)  # front-centre, where a person puts down an object to show it
HANDOVER_SPOT = (0.30, 0.30, 0.0)  # a tray on the left, inside the top-down reach (r = 0.42 m)
