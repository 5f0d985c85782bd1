"""What the page shows, as JSON: the vehicle's state, the body, the mission and the history.

One ``VehicleView`` watches one client: it sees every message the client receives (the
parameters among them, so the body is drawn with the geometry the vehicle reports now) and
turns the client's latest messages into the ``state`` message of docs/web.md. The live
server and the replay build their messages with the same view, so a recorded flight is
shown exactly as a live one. Numbers that are not finite become ``null`` (JSON has no NaN).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

from firmware_py.comms.geo import Home
from groundstation.body import BodyGeometry, ServoMapping, drawing, is_body_param, pwm_of
from groundstation.client import VehicleClient, decode_param, enum_name
from groundstation.client.core import _text
from groundstation.link import MavMessage, mavlink
from groundstation.mission import Waypoint, mission_xy
from groundstation.monitor import STALE_S, take_snapshot
from groundstation.plot import POOL_X_M, POOL_Y_M

SCHEMA_VERSION = 1
MESSAGES_SHOWN = 8  # STATUSTEXTs in each state message
HISTORY_HZ = 10.0  # history samples per second (of the state's clock)
HISTORY_S = 1800.0  # and how far back they go: 30 min
HISTORY_FIELDS = ("t_s", "x_m", "y_m", "xte_m", "speed_mps", "beta_deg", "heading_deg")
FENCE_PARAMS = ("FENCE_X_MIN", "FENCE_X_MAX", "FENCE_Y_MIN", "FENCE_Y_MAX")
_SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
)


def num(value: float | None, digits: int = 4) -> float | None:
    """A JSON-safe number: None for missing or non-finite values, rounded otherwise."""
    if value is None or not math.isfinite(value):
        return None
    return round(float(value), digits)


def failsafes_of(client: VehicleClient, heartbeat_age_s: float) -> list[str]:
    """The failsafes the vehicle's telemetry shows active now (docs/web.md)."""
    active = []
    if client.mode == "FAILSAFE":
        active.append("FAILSAFE mode")
    status = client.latest("SYS_STATUS")
    if status is not None:
        enabled, health = (
            int(status.onboard_control_sensors_enabled),
            int(status.onboard_control_sensors_health),
        )
        if enabled & _SENSORS & ~health:
            active.append("sensors unhealthy")
        fence = mavlink.MAV_SYS_STATUS_GEOFENCE
        if enabled & fence and not health & fence:
            active.append("fence breached")
    if heartbeat_age_s > STALE_S:
        active.append("link lost")
    return active


class VehicleView:
    """The page's view of one vehicle: parameters seen, body model, the state message."""

    def __init__(self, client: VehicleClient, source: str) -> None:
        self.client = client
        self.source = source  # "live" or "replay"
        self.params: dict[str, float] = {}
        self.geometry = BodyGeometry()
        self.servos = ServoMapping()
        self.geometry_source = "defaults"  # until the vehicle reports its VEH_* parameters
        self.home: Home | None = None
        # how integer PARAM_VALUEs are encoded (ParamProtocol.param_bytewise); None: unknown,
        # and parameters are not read from the stream until it is known
        self.bytewise: bool | None = None

    # -- what arrives ----------------------------------------------------------------------
    def observe(self, msg: MavMessage) -> None:
        """See a received message before the client dispatches it (PARAM_VALUE only)."""
        if msg.get_type() != "PARAM_VALUE" or self.bytewise is None:
            return
        if not self.client.is_vehicle(msg):
            return
        name = _text(msg.param_id)
        self.params[name] = float(
            decode_param(float(msg.param_value), int(msg.param_type), self.bytewise)
        )
        if is_body_param(name):
            self._rebuild_body()

    def set_params(self, values: dict[str, float]) -> None:
        self.params.update(values)
        self._rebuild_body()

    def _rebuild_body(self) -> None:
        try:
            self.geometry = BodyGeometry.from_params(self.params)
        except ValueError:
            return  # half-way through a change of stations: keep the last coherent body
        self.servos = ServoMapping.from_params(self.params)
        reported = any(name.startswith("VEH_J") for name in self.params)
        self.geometry_source = "vehicle" if reported else "defaults"

    # -- what is sent ----------------------------------------------------------------------
    def pool(self) -> dict[str, list[float]]:
        """The pool's walls, NED [m]: the vehicle's fence, else the paper's pool."""
        p = self.params
        if all(name in p for name in FENCE_PARAMS):
            return {
                "x_m": [p["FENCE_X_MIN"], p["FENCE_X_MAX"]],
                "y_m": [p["FENCE_Y_MIN"], p["FENCE_Y_MAX"]],
            }
        return {"x_m": list(POOL_X_M), "y_m": list(POOL_Y_M)}

    def mission_message(self, items: Sequence[Waypoint]) -> dict[str, Any]:
        xy: list[list[float]] = mission_xy(items, self.home).tolist() if self.home else []
        return {
            "type": "mission",
            "count": len(items),
            "items": [
                {"seq": i, "x_m": num(float(x)), "y_m": num(float(y))}
                for i, (x, y) in enumerate(xy)
            ],
            "pool": self.pool(),
        }

    def state(self, t_s: float) -> dict[str, Any]:
        """The ``state`` message now (``t_s``: this view's clock, see docs/web.md)."""
        c = self.client
        snap = take_snapshot(c, self.home, c.clock())
        named = snap.named
        servo = c.latest("SERVO_OUTPUT_RAW")
        pwm = pwm_of(servo) if servo is not None else None
        joints = self.servos.joint_deg(pwm) if pwm is not None else None
        att = c.latest("ATTITUDE")
        psi = float(att.yaw) if att is not None else None
        if psi is None and snap.heading_deg is not None:
            psi = math.radians(snap.heading_deg)
        body = None
        if joints is not None and snap.north_m is not None and psi is not None:
            body = drawing(joints, self.geometry, snap.north_m, snap.east_m or 0.0, psi)
        total = snap.mission_total
        no_mission = total is None or total == 65535 or snap.mission_state == "NO_MISSION"
        age = snap.heartbeat_age_s
        link_total = snap.received + snap.lost
        return {
            "type": "state",
            "source": self.source,
            "t_s": num(t_s, 3),
            "sysid": snap.system,
            "mode": snap.mode,
            "armed": snap.armed,
            "status": snap.status,
            "heartbeat_age_s": num(age, 2),
            "link_ok": age <= STALE_S,
            "x_m": num(snap.north_m),
            "y_m": num(snap.east_m),
            "lat_deg": num(snap.lat_deg, 7),
            "lon_deg": num(snap.lon_deg, 7),
            "heading_deg": num(snap.heading_deg, 2),
            "course_deg": num(named.get("CRS_D"), 2),
            "heading_error_deg": num(named.get("HDG_ERR"), 2),
            "xte_m": num(named.get("XTE")),
            "beta_deg": num(named.get("BETA"), 2),
            "speed_mps": num(snap.speed_mps),
            "mission_current": snap.mission_seq if not no_mission else None,
            "mission_count": 0 if no_mission and total is not None else total,
            "mission_state": snap.mission_state,
            "pwm_us": pwm,
            "joint_deg": [round(a, 2) for a in joints] if joints is not None else None,
            "body": body,
            "geometry_source": self.geometry_source,
            "failsafes": failsafes_of(c, age),
            "link": {
                "received": snap.received,
                "lost": snap.lost,
                "loss_pct": num(100.0 * snap.lost / link_total if link_total else 0.0, 2),
            },
            "loop": {
                "p99_us": num(named.get("LOOP_P99"), 0),
                "overruns": num(named.get("OVERRUNS"), 0),
                "frames_dropped": num(named.get("FRM_DROP"), 0),
                "load_pct": num(snap.load_pct, 1),
            },
            "messages": [
                {
                    "severity": s.severity,
                    "level": enum_name("MAV_SEVERITY", s.severity).removeprefix("MAV_SEVERITY_"),
                    "text": s.text,
                }
                for s in list(c.statustexts)[-MESSAGES_SHOWN:]
            ],
        }


class History:
    """The series the page plots, sampled at ``HISTORY_HZ`` of the state clock and kept for
    ``HISTORY_S`` (bounded: a long session costs no more memory than 30 minutes)."""

    def __init__(self, hz: float = HISTORY_HZ, keep_s: float = HISTORY_S) -> None:
        self.period_s = 1.0 / hz
        n = max(1, round(keep_s * hz))
        self.series: dict[str, deque[float | None]] = {f: deque(maxlen=n) for f in HISTORY_FIELDS}
        self._last_t = -math.inf

    def add(self, state: dict[str, Any]) -> bool:
        """Keep the state's sample if one period has passed since the last (True if kept)."""
        t = state.get("t_s")
        if t is None or state.get("x_m") is None or t < self._last_t + self.period_s:
            return False
        self._last_t = t
        for name, values in self.series.items():
            values.append(state.get(name))
        return True

    def message(self) -> dict[str, Any]:
        return {"type": "history", **{name: list(v) for name, v in self.series.items()}}
