"""Joint numbering shared by mapping, CPG and servo output (DESIGN.md, docs/interface.md).

Joints head to fluke: J1 yaw, J2 pitch, J3 yaw, J4 yaw, J5 pitch, J6 pitch, J7 pitch; J8/J9
left/right flipper. Servo channel n drives joint n. Arrays indexed by joint hold joint n at
index n − 1.
"""

from __future__ import annotations

N_BODY_JOINTS = 7
N_JOINTS = 9  # body joints + two flippers = servo channels 1–9

YAW_JOINTS = (1, 3, 4)  # driven by eq. (14) offsets
FLUKE_JOINTS = (5, 6, 7)  # driven by eq. (15) amplitudes
FLIPPER_JOINTS = (8, 9)


def index(joint: int) -> int:
    """Array index of joint n (1-based joint numbers, as in the paper)."""
    return joint - 1
