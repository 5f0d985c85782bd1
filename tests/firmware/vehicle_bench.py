"""A ``Vehicle`` on in-memory links, with its wall clock and its sensor clock driven by hand.

Sensor frames are HIL_GPS + HIL_SENSOR packed with pymavlink here (not with the plant's
encoder), ground-station messages are packed by a pymavlink GCS, and everything the vehicle
sends is parsed back, so the tests see the vehicle as the plant and a ground station do.
"""

from __future__ import annotations

import math
from typing import Any

from firmware_py.app.vehicle import LINK_HZ, Vehicle, VehicleOptions
from firmware_py.comms.codec import mavlink, new_mavlink, text_field
from firmware_py.comms.geo import Home, ned_to_global, to_e7
from firmware_py.config import new_param_store
from firmware_py.persist import Storage

FRAME_US = 20_000  # the plant's control period
MAG_GAUSS = 0.3  # horizontal field: heading ψ ⇒ body mag (H cos ψ, −H sin ψ)


class VehicleBench:
    def __init__(
        self,
        options: VehicleOptions | None = None,
        unix_s0: float = 1.75e9,
        storage: Storage | None = None,
        **params: float,
    ) -> None:
        store = new_param_store()
        params.setdefault("EST_TYPE", 0)  # the frames are exact: direct feedback
        for name, value in params.items():
            assert store.set(name, value).ok, name
        self.wall_s = 0.0
        self.gcs_out: list[bytes] = []
        self.servo_out: list[bytes] = []
        self.inbox: list[bytes] = []
        self.vehicle = Vehicle(
            options if options is not None else VehicleOptions(),
            send_gcs=self.gcs_out.append,
            send_servo=self.servo_out.append,
            recv_gcs=self._drain,
            params=store,
            unix_clock=lambda: unix_s0 + self.wall_s,  # the calendar, kept with wall_s
            storage=storage,
        )
        self.controller = self.vehicle.controller
        self.home = Home.from_params(store.values())
        self.plant_tx: Any = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.gcs_tx: Any = new_mavlink(255, 190)
        self.gcs_rx: Any = new_mavlink(255, 190)
        self.gcs_rx.robust_parsing = True
        self.servo_rx: Any = new_mavlink(255, 190)
        self.t_us = 0
        self.pressure_hpa = 1013.0  # HIL_SENSOR's abs_pressure (its bit is set)
        self.accel = (0.0, 0.0, -9.8)  # and the accelerometer's specific force [m/s²]
        self.received: list[Any] = []  # everything the vehicle sent the GCS, parsed
        self.raw: list[bytes] = []  # and as it was sent

    def _drain(self) -> list[bytes]:
        out, self.inbox[:] = list(self.inbox), []
        return out

    # -- the plant's side -------------------------------------------------------------------
    def payload(self, t_us: int, x_m: float, y_m: float, psi_rad: float) -> bytes:
        lat, lon = ned_to_global(self.home, x_m, y_m)
        gps = self.plant_tx.hil_gps_encode(
            t_us, 3, to_e7(lat), to_e7(lon), 488000, 10, 65535, 65535, 0, 0, 0, 65535, 10
        )
        sensor = self.plant_tx.hil_sensor_encode(
            t_us, *self.accel, 0.0, 0.0, 0.0,
            MAG_GAUSS * math.cos(psi_rad), -MAG_GAUSS * math.sin(psi_rad), 0.4,
            self.pressure_hpa, 0.0, 0.0, 20.0, 0x1FFF,
        )  # fmt: skip
        return bytes(gps.pack(self.plant_tx)) + bytes(sensor.pack(self.plant_tx))

    def frames(self, seconds: float, x_m: float = 5.0, y_m: float = 1.0, psi: float = 0.0) -> None:
        """Lockstep frames for ``seconds`` of sensor clock, the wall clock keeping pace (one
        link loop per frame)."""
        for _ in range(round(seconds * 1e6 / FRAME_US)):
            self.vehicle.on_sensor_payload(self.payload(self.t_us, x_m, y_m, psi))
            self.t_us += FRAME_US
            self.link(1.0 / LINK_HZ)

    def last_pwm(self) -> tuple[int, ...]:
        (msg,) = self.servo_rx.parse_buffer(self.servo_out[-1])
        return tuple(getattr(msg, f"servo{n}_raw") for n in range(1, 10))

    # -- the wall clock and the ground station -----------------------------------------------
    def link(self, seconds: float) -> None:
        """Link loops for ``seconds`` of wall clock."""
        for _ in range(max(1, round(seconds * LINK_HZ))):
            self.wall_s += 1.0 / LINK_HZ
            self.vehicle.service_link(self.wall_s)
        self._parse_downlink()

    def send(self, msg: Any, tx: Any | None = None) -> bytes:
        data = bytes(msg.pack(tx if tx is not None else self.gcs_tx))
        self.inbox.append(data)
        return data

    def heartbeat(self) -> None:
        self.send(
            mavlink.MAVLink_heartbeat_message(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
            )
        )

    def _parse_downlink(self) -> None:
        self.raw += self.gcs_out
        for data in self.gcs_out:
            self.received += [
                m for m in self.gcs_rx.parse_buffer(data) or [] if m.get_type() != "BAD_DATA"
            ]
        self.gcs_out.clear()

    def texts(self) -> list[str]:
        self._parse_downlink()
        return [text_field(m.text) for m in self.received if m.get_type() == "STATUSTEXT"]

    def last(self, kind: str) -> Any:
        self._parse_downlink()
        return next(m for m in reversed(self.received) if m.get_type() == kind)
