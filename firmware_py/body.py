"""The vehicle's body as the firmware reports it: the rule that its stations can describe one.

The body's shape — where the joints sit, the tail foil and the side fins — is not used by
the controller: the vehicle *reports* it (the ``VEH_*`` parameters, built from its frame,
firmware_py/frame.py and param_table.py, with the ``SRVn_*`` servo mapping) so that a ground
station can draw the body link by link from the pulses in SERVO_OUTPUT_RAW without knowing
which robot it is (``groundstation/body.py``). Stations are distances aft of the nose along
the straight body [m]; the reported position is the GPS antenna's (``VEH_ANT_NOSE``).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from firmware_py.frame import DOLPHIN

BODY_LENGTH_M = DOLPHIN.length_m  # the default vehicle's L (the paper's 0.758 m, Table I)


def body_shape_problem(
    length_m: float, joint_stations_m: Sequence[float], tail_le_station_m: float
) -> str:
    """Why these stations cannot describe a body ("" if they can): the body joints strictly
    increasing aft of the nose, the tail foil's leading edge between the last one and the
    tail tip."""
    st = list(joint_stations_m)
    if not st:
        return "a body needs at least one joint (VEH_N_BODY ≥ 1)"
    if not all(0.0 < a < b for a, b in itertools.pairwise(st)) or st[0] <= 0.0:
        return f"VEH_Jn_STA must increase strictly from the nose, got {st}"
    if not st[-1] < tail_le_station_m <= length_m:
        return (
            f"VEH_FLK_LE {tail_le_station_m} must lie between J{len(st)} ({st[-1]}) and the "
            f"tail tip (VEH_LENGTH {length_m})"
        )
    return ""
