"""The vehicle's body as the firmware believes it: its length L and its shape, in one place.

Look-ahead Δ is given in multiples of L (``LOS_DELTA_L``), and the fence puts the nose L/2
ahead of the position estimate. The ``VEH_LENGTH`` parameter defaults to this value and is
what the controller uses, so another vehicle is one parameter away. The plant's geometry
(``sitl_plant/geometry.py``) is the physical truth on the other side of the hardware
boundary and keeps its own numbers, as a real robot would.

The shape — where the joints sit, the fluke and the flippers — is not used by the
controller: the vehicle *reports* it (the ``VEH_*`` parameters below, with the ``SRVn_*``
servo mapping) so that a ground station can draw the body link by link from the pulses in
SERVO_OUTPUT_RAW without knowing which robot it is (``groundstation/body.py``). Stations
are distances aft of the nose along the straight body [m]; the reported position is the
body's mid-length station L/2. The defaults are the paper robot's (the same dimensions as
``sitl_plant/geometry.py``; tests/groundstation/test_body.py checks that the two agree).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

BODY_LENGTH_M = 0.758  # L, nose to fluke tip [m]; paper Table I
BODY_WIDTH_M = 0.132  # hull width W [m]; paper Table I
# J1..J7 aft of the nose [m]: the head takes the front 0.20 m, J1–J4 0.075 m apart (one servo
# and bracket), J5–J7 0.065 m apart (the tail stock)
JOINT_STATIONS_M = (0.200, 0.275, 0.350, 0.425, 0.500, 0.565, 0.630)
FLUKE_LE_STATION_M = 0.705  # fluke leading edge (mean chord) aft of the nose [m]
FLUKE_SPAN_M = 0.16  # fluke tip-to-tip span [m] (0.21 L)
FLUKE_CHORD_M = 0.05  # fluke mean chord [m]
FLIPPER_LE_STATION_M = 0.14  # flipper leading edge aft of the nose [m]
FLIPPER_SPAN_M = 0.08  # one flipper, root to tip [m]
FLIPPER_CHORD_M = 0.04  # flipper mean chord [m]


def body_shape_problem(
    length_m: float, joint_stations_m: Sequence[float], fluke_le_station_m: float
) -> str:
    """Why these stations cannot describe a body ("" if they can): the joints strictly
    increasing aft of the nose, the fluke's leading edge between J7 and the tail tip."""
    st = list(joint_stations_m)
    if not all(0.0 < a < b for a, b in itertools.pairwise(st)):
        return f"VEH_Jn_STA must increase strictly from the nose, got {st}"
    if not st[-1] < fluke_le_station_m < length_m:
        return (
            f"VEH_FLK_LE {fluke_le_station_m} must lie between J7 ({st[-1]}) and the tail "
            f"tip (VEH_LENGTH {length_m})"
        )
    return ""
