"""The Gen3 Lite 2F gripper's published opening curve, for the slide-finger model.

The real gripper has one actuated joint, `right_finger_bottom_joint` q in [0, 0.85] rad, that
drives a four-bar linkage; the pad gap as a function of q was measured from Kinova's meshes
(shared/ref/gen3_lite.md). Our MJCF has two coupled slide fingers instead, so the robot
interface speaks q, exactly like a Kortex bridge, and this module converts q to the slide
position and back with the published table.
"""

from __future__ import annotations

import numpy as np

Q_OPEN = 0.0  # [rad] fully open
Q_CLOSED = 0.85  # [rad] joint limit (pads overlap past contact at about 0.78)
Q_CONTACT = 0.78  # [rad] pads touch with nothing between them

# right_finger_bottom_joint q [rad] -> gap between the pads [m] (published measurement).
_Q_TABLE = np.array([0.0, 0.106, 0.212, 0.319, 0.425, 0.531, 0.637, 0.744, 0.78, 0.85])
_GAP_TABLE = np.array([111.6, 100.6, 89.0, 76.6, 64.1, 51.7, 34.2, 9.0, 0.0, 0.0]) / 1000.0

MAX_GAP = float(_GAP_TABLE[0])  # [m] 0.1116
SLIDE_MAX = MAX_GAP / 2  # [m] travel of each finger from open to touching


def gap_from_q(q: float) -> float:
    """Pad gap [m] for joint angle q [rad] (clipped to the joint range)."""
    return float(np.interp(np.clip(q, Q_OPEN, Q_CLOSED), _Q_TABLE, _GAP_TABLE))


def q_from_gap(gap: float) -> float:
    """Joint angle [rad] that opens the pads to `gap` [m]; 0 m maps to the contact angle."""
    gap = float(np.clip(gap, 0.0, MAX_GAP))
    # The table is monotonic up to contact; interpolate on the reversed arrays.
    return float(np.interp(gap, _GAP_TABLE[8::-1], _Q_TABLE[8::-1]))


def slide_from_q(q: float) -> float:
    """Each finger's slide position [m] (0 = open) for joint angle q [rad].

    A closed command (q >= contact) targets the touching position; an object between the
    pads stops them early and the position actuator squeezes it with up to its force limit.
    """
    return (MAX_GAP - gap_from_q(q)) / 2


def q_from_slide(slide: float) -> float:
    """Joint angle [rad] that corresponds to a measured finger slide position [m]."""
    return q_from_gap(MAX_GAP - 2 * float(slide))
