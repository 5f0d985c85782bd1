"""The vehicle's state as its telemetry stream reports it: mode, armed, position, heading."""

from __future__ import annotations

import math

from firmware_py.comms.geo import Home, e7_to_ned
from groundstation.client.core import UINT16_MAX, ClientCore
from groundstation.client.errors import VehicleTimeout
from groundstation.link import mavlink

ATTITUDE_GRACE_S = 2.0  # wait_pose: how long to wait for ATTITUDE once a position is known


class TelemetryView(ClientCore):
    """Reads of the latest HEARTBEAT, ATTITUDE, GLOBAL_POSITION_INT and LOCAL_POSITION_NED."""

    def mode_name(self, custom_mode: int) -> str:
        for name, number in self.modes.items():
            if number == custom_mode:
                return name
        return f"MODE({custom_mode})"

    @property
    def mode(self) -> str | None:
        hb = self.latest("HEARTBEAT")
        return self.mode_name(int(hb.custom_mode)) if hb is not None else None

    @property
    def armed(self) -> bool | None:
        hb = self.latest("HEARTBEAT")
        if hb is None:
            return None
        return bool(hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def position_ned(self, home: Home | None) -> tuple[float, float] | None:
        """The vehicle's reported position, NED about ``home`` [m]: from GLOBAL_POSITION_INT
        when home is known, else LOCAL_POSITION_NED (whose origin must then be home)."""
        gpi = self.latest("GLOBAL_POSITION_INT")
        if home is not None and gpi is not None:
            return e7_to_ned(home, int(gpi.lat), int(gpi.lon))
        lpn = self.latest("LOCAL_POSITION_NED")
        return (float(lpn.x), float(lpn.y)) if lpn is not None else None

    def heading_rad(self) -> float | None:
        """Heading from north, clockwise [rad]: ATTITUDE.yaw, else GLOBAL_POSITION_INT.hdg."""
        att = self.latest("ATTITUDE")
        if att is not None and math.isfinite(att.yaw):
            return float(att.yaw)
        gpi = self.latest("GLOBAL_POSITION_INT")
        if gpi is not None and gpi.hdg != UINT16_MAX:
            return math.radians(gpi.hdg / 100.0)
        return None

    def wait_pose(self, home: Home | None, timeout_s: float = 5.0) -> tuple[float, float, float]:
        """(north [m], east [m], heading [rad]) once the vehicle reports them.

        The heading is ATTITUDE's yaw; GLOBAL_POSITION_INT's hdg (0.01° steps) only for a
        vehicle that sends no ATTITUDE within ``ATTITUDE_GRACE_S`` of its position. Taking
        whichever came first made a mission generated here depend on the link's timing
        (issue 14, item 11: the same seed flew two different missions)."""
        deadline = self.clock() + timeout_s
        position_since: float | None = None
        while True:
            pos, att = self.position_ned(home), self.latest("ATTITUDE")
            now = self.clock()
            if pos is not None and position_since is None:
                position_since = now
            if pos is not None and att is not None and math.isfinite(att.yaw):
                return pos[0], pos[1], float(att.yaw)
            hdg = self.heading_rad()
            waited = position_since is not None and now - position_since >= ATTITUDE_GRACE_S
            if pos is not None and hdg is not None and (waited or now >= deadline):
                return pos[0], pos[1], hdg
            remaining = deadline - now
            if remaining <= 0.0:
                raise VehicleTimeout(f"no position and heading from the vehicle in {timeout_s:g} s")
            self.pump(min(remaining, 0.2))
