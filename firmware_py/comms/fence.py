"""The pool as the fence a ground station shows: the FENCE_* rectangle as a MAVLink fence.

Served with the mission protocol's fence type (MAV_MISSION_TYPE_FENCE): one inclusion
polygon (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, param1 = 4 vertices, param2 = group 0)
with the rectangle's corners in WGS84 about home, in the order south-west, north-west,
north-east, south-east (north is +x of the local frame). These are the pool's edges
(FENCE_X_MIN … FENCE_Y_MAX), not the line where the vehicle turns away: that depends on
its speed and heading (firmware_py/failsafe.py). With FENCE_ENABLE 0 the fence is empty.

Read only: the fence is set by the FENCE_* parameters, so an upload is refused with that
reason (``FENCE_READ_ONLY``).
"""

from __future__ import annotations

from firmware_py.comms.codec import mavlink
from firmware_py.comms.geo import Home, ned_to_global, to_e7
from firmware_py.comms.mission import MissionItem
from firmware_py.failsafe import FenceConfig

POLYGON_VERTICES = 4
FENCE_READ_ONLY = "the fence is the pool: set FENCE_X_MIN/X_MAX/Y_MIN/Y_MAX instead"


def fence_items(fence: FenceConfig, home: Home) -> tuple[MissionItem, ...]:
    """The fence's mission items (MISSION_ITEM_INT encoding, frame GLOBAL as QGC writes
    fence vertices); empty when the fence is off."""
    if not fence.enabled:
        return ()
    corners = (
        (fence.x_min_m, fence.y_min_m),
        (fence.x_max_m, fence.y_min_m),
        (fence.x_max_m, fence.y_max_m),
        (fence.x_min_m, fence.y_max_m),
    )
    items = []
    for seq, (x_m, y_m) in enumerate(corners):
        lat, lon = ned_to_global(home, x_m, y_m)
        items.append(
            MissionItem(
                seq=seq,
                frame=mavlink.MAV_FRAME_GLOBAL,
                command=mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                current=0,
                autocontinue=0,
                param1=float(POLYGON_VERTICES),  # vertices of this polygon
                param2=0.0,  # inclusion group
                param3=0.0,
                param4=0.0,
                x=to_e7(lat),
                y=to_e7(lon),
                z=0.0,
            )
        )
    return tuple(items)
