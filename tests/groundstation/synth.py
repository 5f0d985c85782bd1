"""Synthetic telemetry logs: a GCS (255/190) and a vehicle (1/1) exchanging chosen messages
at chosen times, written with the ground station's own TlogWriter."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from firmware_py.comms.geo import Home, ned_to_e7
from groundstation.link import mavlink
from groundstation.mission import Waypoint
from groundstation.tlog import TlogWriter
from tests.groundstation.fakes import Packer

T0 = 1_700_000_000.0  # UNIX time of the first record [s]
HOME = Home(47.397742, 8.545594, 488.0)
ARMED_AUTO = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED


class SynthLog:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.writer = TlogWriter(path)
        self.gcs = Packer(255, 190)
        self.vehicle = Packer(1, 1)

    def gcs_sends(self, t: float, msg: Any) -> None:
        self.writer.write(self.gcs.pack(msg), T0 + t)

    def vehicle_sends(self, t: float, msg: Any) -> None:
        self.writer.write(self.vehicle.pack(msg), T0 + t)

    def heartbeat(self, t: float, mode: int = 0, armed: bool = False) -> None:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        self.vehicle_sends(
            t, mavlink.MAVLink_heartbeat_message(12, 0, base, mode, 4 if armed else 3, 3)
        )

    def home(self, t: float, home: Home = HOME) -> None:
        lat, lon = round(home.lat_deg * 1e7), round(home.lon_deg * 1e7)
        self.vehicle_sends(
            t,
            mavlink.MAVLink_home_position_message(
                lat, lon, round(home.alt_m * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0
            ),
        )

    def upload(self, t: float, items: list[Waypoint], result: int = 0) -> None:
        """A complete upload (count, requests, items, ACK ``result``) starting at ``t``."""
        self.gcs_sends(t, mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
        for seq, it in enumerate(items):
            t += 0.02
            self.vehicle_sends(t, mavlink.MAVLink_mission_request_int_message(255, 190, seq, 0))
            self.gcs_sends(
                t,
                mavlink.MAVLink_mission_item_int_message(
                    1, 1, seq, it.frame, it.command, int(seq == 0), 1, 0, it.radius_m, 0,
                    it.yaw_deg, it.lat_e7, it.lon_e7, it.alt_m, 0,
                ),
            )  # fmt: skip
        self.vehicle_sends(t + 0.02, mavlink.MAVLink_mission_ack_message(255, 190, result, 0))

    def command_ack(self, t: float, command: int, result: int = 0) -> None:
        self.gcs_sends(
            t, mavlink.MAVLink_command_long_message(1, 1, command, 0, 0, 0, 0, 0, 0, 0, 0)
        )
        self.vehicle_sends(
            t + 0.01, mavlink.MAVLink_command_ack_message(command, result, 0, 0, 255, 190)
        )

    def position(self, t: float, north: float, east: float, boot_s: float | None = None) -> None:
        lat, lon = ned_to_e7(HOME, north, east)
        boot_ms = round((t if boot_s is None else boot_s) * 1000)
        self.vehicle_sends(
            t,
            mavlink.MAVLink_global_position_int_message(boot_ms, lat, lon, 488000, 0, 0, 0, 0, 0),
        )
        self.vehicle_sends(
            t, mavlink.MAVLink_local_position_ned_message(boot_ms, north, east, 0, 0, 0, 0)
        )

    def reached(self, t: float, seq: int) -> None:
        self.vehicle_sends(t, mavlink.MAVLink_mission_item_reached_message(seq))

    def close(self) -> Path:
        self.writer.close()
        return self.path
