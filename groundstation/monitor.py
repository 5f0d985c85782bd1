"""The live view of ``dolphin-gcs monitor``: one snapshot of the vehicle, as plain text.

Everything comes from what the client has received: HEARTBEAT (mode, armed, status),
LOCAL_POSITION_NED / GLOBAL_POSITION_INT (position, speed), ATTITUDE (heading),
NAMED_VALUE_FLOAT (guidance state XTE, CRS_D, HDG_ERR, BETA and loop statistics LOOP_P99,
OVERRUNS, FRM_DROP, LONG_LOOP — robodolphin's names, see firmware_py/app/telemetry.py),
MISSION_CURRENT (progress), SYS_STATUS (load) and the sequence numbers (link quality).
Depth as ArduSub reports it (issue 25): GLOBAL_POSITION_INT's ``relative_alt``, negative below
the surface, shown as a depth (+ down); VFR_HUD's ``climb``; ATTITUDE's roll and pitch;
SCALED_PRESSURE2, the external pressure sensor.
Fields the vehicle does not send are shown as "—".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_py.comms.geo import Home
from groundstation.client import VehicleClient, enum_name

STALE_S = 3.0  # a heartbeat older than this: the link is shown as lost


@dataclass(frozen=True)
class Snapshot:
    system: int | None
    mode: str | None
    armed: bool | None
    status: str | None  # MAV_STATE without the prefix
    heartbeat_age_s: float  # inf before the first
    north_m: float | None
    east_m: float | None
    lat_deg: float | None
    lon_deg: float | None
    heading_deg: float | None
    speed_mps: float | None
    named: dict[str, float]
    mission_seq: int | None
    mission_total: int | None
    mission_state: str | None
    load_pct: float | None
    received: int
    lost: int
    repeated: int
    last_text: str | None
    depth_m: float | None = None  # −relative_alt [m]: + below the surface
    climb_mps: float | None = None  # VFR_HUD climb [m/s], + up
    roll_deg: float | None = None
    pitch_deg: float | None = None
    pressure_hpa: float | None = None  # SCALED_PRESSURE2 press_abs

    @property
    def complete(self) -> bool:
        """True once the usual streams have all arrived (what ``--once`` waits for)."""
        return (
            self.mode is not None
            and self.north_m is not None
            and self.heading_deg is not None
            and self.mission_state is not None
            and "LOOP_P99" in self.named
        )


def take_snapshot(client: VehicleClient, home: Home | None, now_s: float) -> Snapshot:
    hb = client.latest("HEARTBEAT")
    pos = client.position_ned(home)
    gpi = client.latest("GLOBAL_POSITION_INT")
    lpn = client.latest("LOCAL_POSITION_NED")
    hdg = client.heading_rad()
    cur = client.latest("MISSION_CURRENT")
    sys_status = client.latest("SYS_STATUS")
    hud = client.latest("VFR_HUD")
    att = client.latest("ATTITUDE")
    pressure = client.latest("SCALED_PRESSURE2")
    speed = None
    if lpn is not None:
        speed = math.hypot(float(lpn.vx), float(lpn.vy))
    elif gpi is not None:
        speed = math.hypot(gpi.vx, gpi.vy) / 100.0
    state = None
    if cur is not None:
        state = enum_name("MISSION_STATE", int(getattr(cur, "mission_state", 0)))
        state = state.removeprefix("MISSION_STATE_")
    age = math.inf
    if hb is not None and client.last_heartbeat_s is not None:
        age = now_s - client.last_heartbeat_s
    return Snapshot(
        system=client.target_system,
        mode=client.mode,
        armed=client.armed,
        status=enum_name("MAV_STATE", int(hb.system_status)).removeprefix("MAV_STATE_")
        if hb is not None
        else None,
        heartbeat_age_s=age,
        north_m=pos[0] if pos else None,
        east_m=pos[1] if pos else None,
        lat_deg=gpi.lat / 1e7 if gpi is not None else None,
        lon_deg=gpi.lon / 1e7 if gpi is not None else None,
        heading_deg=math.degrees(hdg) % 360.0 if hdg is not None else None,
        speed_mps=speed,
        named=dict(client.named_values),
        mission_seq=int(cur.seq) if cur is not None else None,
        mission_total=int(cur.total) if cur is not None else None,
        mission_state=state,
        load_pct=sys_status.load / 10.0 if sys_status is not None else None,
        received=client.link.received,
        lost=client.link.lost,
        repeated=client.link.repeated,
        last_text=client.statustexts[-1].text if client.statustexts else None,
        depth_m=-gpi.relative_alt / 1000.0 if gpi is not None else None,
        climb_mps=float(hud.climb) if hud is not None else None,
        roll_deg=math.degrees(float(att.roll)) if att is not None else None,
        pitch_deg=math.degrees(float(att.pitch)) if att is not None else None,
        pressure_hpa=float(pressure.press_abs) if pressure is not None else None,
    )


def _num(value: float | None, fmt: str, unit: str = "") -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:{fmt}}{unit}"


def format_snapshot(s: Snapshot, title: str = "") -> str:
    """The snapshot as a block of text lines."""
    n = s.named
    armed = "—" if s.armed is None else ("yes" if s.armed else "no")
    link_state = "LOST" if s.heartbeat_age_s > STALE_S else "ok"
    total = s.received + s.lost
    loss = 100.0 * s.lost / total if total else 0.0
    if s.mission_total is None:
        mission = "—"
    elif s.mission_total == 65535 or s.mission_state == "NO_MISSION":
        mission = "no mission"
    else:
        mission = f"item {s.mission_seq}/{s.mission_total}  {s.mission_state}"
    latlon = ""
    if s.lat_deg is not None and s.lon_deg is not None:
        latlon = f"  ({s.lat_deg:.7f}, {s.lon_deg:.7f})"
    lines = [
        title or f"dolphin-gcs monitor — system {s.system}",
        f"mode      {s.mode or '—'}   armed {armed}   status {s.status or '—'}   "
        f"heartbeat {_num(s.heartbeat_age_s, '.1f', ' s')} ago ({link_state})",
        f"position  north {_num(s.north_m, '.2f', ' m')}  east {_num(s.east_m, '.2f', ' m')}"
        + latlon,
        f"heading   {_num(s.heading_deg, '.1f', '°')}   speed {_num(s.speed_mps, '.2f', ' m/s')}",
        f"depth     {_num(s.depth_m, '.2f', ' m')}   climb {_num(s.climb_mps, '+.2f', ' m/s')}"
        f"   roll {_num(s.roll_deg, '+.1f', '°')}   pitch {_num(s.pitch_deg, '+.1f', '°')}"
        f"   pressure {_num(s.pressure_hpa, '.1f', ' hPa')}",
        f"guidance  XTE {_num(n.get('XTE'), '+.3f', ' m')}"
        f"   course {_num(n.get('CRS_D'), '.1f', '°')}"
        f"   heading error {_num(n.get('HDG_ERR'), '+.1f', '°')}"
        f"   β̂ {_num(n.get('BETA'), '+.1f', '°')}",
        f"mission   {mission}",
        f"link      {s.received} received, {s.lost} lost ({loss:.1f} %)"
        + (f", {s.repeated} with a repeated sequence number" if s.repeated else ""),
        f"loop      p99 {_num(n.get('LOOP_P99'), '.0f', ' µs')}   overruns "
        f"{_num(n.get('OVERRUNS'), '.0f')}   long loops {_num(n.get('LONG_LOOP'), '.0f')}   "
        f"frames dropped {_num(n.get('FRM_DROP'), '.0f')}   load {_num(s.load_pct, '.1f', ' %')}",
        f"message   {s.last_text or '—'}",
    ]
    return "\n".join(lines)
