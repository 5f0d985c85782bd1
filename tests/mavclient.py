"""A minimal ground station for the integration tests, written with pymavlink only.

It shares no code with the firmware on purpose: a test that passes through it shows that a
plain MAVLink client can fly the vehicle. Every wait is bounded by wall clock.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from typing import Any

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil

mavlink = mavutil.mavlink
WGS84_A = 6378137.0
WGS84_E2 = (2.0 - 1.0 / 298.257223563) / 298.257223563


class Timeout(AssertionError):
    pass


class GroundStation:
    def __init__(self, port: int) -> None:
        self.conn: Any = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}", source_system=255, source_component=190
        )
        self.target_system = 1
        self.target_component = 1
        self.seen: list[Any] = []  # every message received, in order
        self._last_hb = 0.0

    def close(self) -> None:
        self.conn.close()

    def heartbeat(self) -> None:
        now = time.monotonic()
        if now - self._last_hb >= 0.5:
            self.conn.mav.heartbeat_send(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE
            )
            self._last_hb = now

    def recv(self, timeout_s: float) -> Any:
        self.heartbeat()
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if msg is not None and msg.get_type() != "BAD_DATA":
            self.seen.append(msg)
            return msg
        return None

    def wait(
        self, kind: str, timeout_s: float, cond: Callable[[Any], bool] = lambda m: True
    ) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(min(0.1, max(deadline - time.monotonic(), 0.001)))
            if msg is not None and msg.get_type() == kind and cond(msg):
                return msg
        raise Timeout(f"no {kind} within {timeout_s} s")

    def wait_vehicle(self, timeout_s: float = 30.0) -> Any:
        hb = self.wait("HEARTBEAT", timeout_s, lambda m: m.type == mavlink.MAV_TYPE_SUBMARINE)
        self.target_system = hb.get_srcSystem()
        self.target_component = hb.get_srcComponent()
        return hb

    def command(self, command: int, *params: float, timeout_s: float = 5.0) -> int:
        p = [*params, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][:7]
        for _attempt in range(3):
            self.conn.mav.command_long_send(
                self.target_system, self.target_component, command, 0, *p
            )
            try:
                ack = self.wait("COMMAND_ACK", timeout_s / 3, lambda m: m.command == command)
                return int(ack.result)
            except Timeout:
                continue
        raise Timeout(f"command {command} not acknowledged")

    def upload(self, latlon_e7: list[tuple[int, int]], radius_m: float, timeout_s: float = 30.0):
        """The mission protocol: MISSION_COUNT, answer each request, return the ACK type."""
        n = len(latlon_e7)
        self.conn.mav.mission_count_send(self.target_system, self.target_component, n, 0)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(0.2)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
                lat, lon = latlon_e7[msg.seq]
                self.conn.mav.mission_item_int_send(
                    self.target_system, self.target_component, msg.seq,
                    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT,
                    1 if msg.seq == 0 else 0, 1, 0.0, radius_m, 0.0, math.nan, lat, lon, 0.0, 0,
                )  # fmt: skip
            elif kind == "MISSION_ACK":
                return int(msg.type)
        raise Timeout("mission upload did not finish")


def ned_to_latlon_e7(
    home: tuple[float, float, float], north_m: float, east_m: float
) -> tuple[int, int]:
    lat0, lon0, alt0 = home
    phi = math.radians(lat0)
    k = 1.0 - WGS84_E2 * math.sin(phi) ** 2
    r_n = WGS84_A * (1.0 - WGS84_E2) / k**1.5
    r_e = WGS84_A / math.sqrt(k)
    lat = lat0 + math.degrees(north_m / (r_n + alt0))
    lon = lon0 + math.degrees(east_m / ((r_e + alt0) * math.cos(phi)))
    return round(lat * 1e7), round(lon * 1e7)


def sine_waypoints(
    x0: float, y0: float, heading: float, amplitude=0.5, periods=3, length=10.0, n=31
) -> list[tuple[float, float]]:
    """Eq. 16 of the paper, written here again on purpose (independent of the firmware)."""
    out = []
    for i in range(n):
        s = i * length / (n - 1)
        a = amplitude * math.sin(2 * math.pi * periods * s / length)
        out.append(
            (
                s * math.cos(heading) - a * math.sin(heading) + x0,
                s * math.sin(heading) + a * math.cos(heading) + y0,
            )
        )
    return out
