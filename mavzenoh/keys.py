"""The Zenoh key expressions, one per direction, namespaced per vehicle.

    robodolphin/<sysid>/plant/sensors   plant → firmware: HIL_SENSOR (+ HIL_GPS) frames
    robodolphin/<sysid>/fw/servo        firmware → plant: SERVO_OUTPUT_RAW answers
    robodolphin/<sysid>/plant/truth     plant → loggers: HIL_STATE_QUATERNION ground truth

Each payload is one or more raw MAVLink 2 packets back to back. Vehicles with different
system ids never match each other's keys, so several can share one Zenoh network.
``robodolphin/*/plant/truth`` subscribes to every vehicle's truth.
"""

from __future__ import annotations

from dataclasses import dataclass

ROOT = "robodolphin"


@dataclass(frozen=True)
class VehicleKeys:
    sysid: int

    def __post_init__(self) -> None:
        if not 1 <= self.sysid <= 255:
            raise ValueError(f"MAVLink system id must be 1–255, got {self.sysid}")

    @property
    def space(self) -> str:
        """Every key of this vehicle (for access control: ``--zenoh-acl``)."""
        return f"{ROOT}/{self.sysid}/**"

    @property
    def sensors(self) -> str:
        return f"{ROOT}/{self.sysid}/plant/sensors"

    @property
    def servo(self) -> str:
        return f"{ROOT}/{self.sysid}/fw/servo"

    @property
    def truth(self) -> str:
        return f"{ROOT}/{self.sysid}/plant/truth"
