"""Tracking figures of a run from a .tlog: the mission, the positions, RMSE and MAE.

What a telemetry log holds, and so what this report can say:

* the **mission**: the items a GCS uploaded (MISSION_ITEM_INT as sent, kept once the vehicle
  answered MISSION_ACK ACCEPTED) or downloaded (MISSION_ITEM_INT from the vehicle) — the last
  one known before the mission started (``dolphin-gcs record`` downloads it when it starts,
  so its logs are self-contained);
* the **positions the vehicle reported** — GLOBAL_POSITION_INT (converted about home), else
  LOCAL_POSITION_NED. These are the vehicle's *estimate*, not the truth: a SITL run's true
  tracking error comes from the plant's truth log (``dolphin-sitl run``), and the report
  says so;
* the **window**: from mission start (COMMAND_ACK ACCEPTED of MAV_CMD_MISSION_START or of a
  DO_SET_MODE to AUTO, or a HEARTBEAT entering AUTO) until MISSION_ITEM_REACHED of the last
  item (``completed``), or until the vehicle left AUTO or the log ended (not completed).

Tracking error = distance from each reported position to the nearest point of the mission
polyline (DESIGN.md's definition, ``groundstation.metrics.distance_to_polyline``); RMSE and
MAE are over the position samples in the window. Samples arrive at the vehicle's telemetry
rate (per wall-clock second), so they are evenly spaced in time only in real-time runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from firmware_py.comms.geo import Home, e7_to_ned
from groundstation.client import DOLPHIN_MODES, item_from_message
from groundstation.link import mavlink
from groundstation.metrics import distance_to_polyline
from groundstation.mission import Waypoint, mission_xy
from groundstation.tlog import TlogRecord, read_tlog

FloatArray = npt.NDArray[np.float64]

ESTIMATE_NOTE = (
    "positions are the vehicle's reported (estimated) positions from telemetry, not the "
    "truth; a simulation's true tracking error comes from the plant's truth log"
)
_KINDS = (
    "HEARTBEAT",
    "MISSION_COUNT",
    "MISSION_ITEM_INT",
    "MISSION_ITEM",
    "MISSION_ACK",
    "COMMAND_LONG",
    "COMMAND_ACK",
    "MISSION_ITEM_REACHED",
    "MISSION_CURRENT",
    "GLOBAL_POSITION_INT",
    "LOCAL_POSITION_NED",
    "HOME_POSITION",
)


@dataclass(frozen=True)
class RunReport:
    """What ``analyse_tlog`` found. Arrays are NED about ``home`` [m] and seconds."""

    log: str
    mission: list[Waypoint]
    mission_source: str  # "uploaded", "downloaded", "given" or "none"
    home: Home | None
    home_source: str  # "HOME_POSITION", "given", "waypoint 0" (home unknown) or "none"
    path_xy: FloatArray  # (n, 2) the mission polyline
    position_source: str  # "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED" or "none"
    started: bool
    start_event: str
    completed: bool
    end_event: str
    t_s: FloatArray  # time of each sample in the window since the first one [s]
    xy: FloatArray  # (m, 2) positions in the window
    error_m: FloatArray  # (m,) tracking error of each
    all_xy: FloatArray  # every reported position in the log (for plots)
    duration_s: float  # the window on the vehicle's clock (time_boot_ms) [s]
    wall_s: float  # the window on the log's clock [s]
    notes: list[str] = field(default_factory=list)

    @property
    def samples(self) -> int:
        return int(self.error_m.size)

    @property
    def rmse_m(self) -> float:
        return float(np.sqrt(np.mean(self.error_m**2))) if self.samples else math.nan

    @property
    def mae_m(self) -> float:
        return float(np.mean(self.error_m)) if self.samples else math.nan

    @property
    def max_m(self) -> float:
        return float(np.max(self.error_m)) if self.samples else math.nan

    def to_dict(self) -> dict[str, Any]:
        """The figures as JSON-ready values (NaN → None)."""

        def num(v: float) -> float | None:
            return None if math.isnan(v) else round(v, 6)

        home = self.home
        return {
            "log": self.log,
            "rmse_m": num(self.rmse_m),
            "mae_m": num(self.mae_m),
            "max_m": num(self.max_m),
            "samples": self.samples,
            "completed": self.completed,
            "started": self.started,
            "duration_s": num(self.duration_s),
            "wall_s": num(self.wall_s),
            "start_event": self.start_event,
            "end_event": self.end_event,
            "mission_items": len(self.mission),
            "mission_source": self.mission_source,
            "home": None if home is None else [home.lat_deg, home.lon_deg, home.alt_m],
            "home_source": self.home_source,
            "position_source": self.position_source,
            "error_of": "reported (estimated) position",
            "notes": list(self.notes),
        }


@dataclass
class _Transfer:
    count: int
    items: dict[int, Waypoint] = field(default_factory=dict)

    def complete(self) -> list[Waypoint] | None:
        if len(self.items) < self.count:
            return None
        return [self.items[i] for i in range(self.count)]


@dataclass
class _Scan:
    vehicle: tuple[int, int] | None = None
    missions: list[tuple[float, list[Waypoint], str]] = field(default_factory=list)
    starts: list[tuple[float, str]] = field(default_factory=list)
    leaves_auto: list[float] = field(default_factory=list)
    reached: list[tuple[float, int]] = field(default_factory=list)
    complete_states: list[float] = field(default_factory=list)
    homes: list[Home] = field(default_factory=list)
    gpi: list[tuple[float, float, int, int]] = field(default_factory=list)  # t, boot_s, lat, lon
    lpn: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, boot, x, y


def vehicle_of(records: Sequence[TlogRecord]) -> tuple[int, int] | None:
    """(system, component) of the first vehicle HEARTBEAT in the log (not a GCS's)."""
    for rec in records:
        msg = rec.msg
        if (
            rec.kind == "HEARTBEAT"
            and msg.type != mavlink.MAV_TYPE_GCS
            and msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID
        ):
            return rec.src
    return None


def _scan(records: Sequence[TlogRecord], auto_mode: int) -> _Scan:
    scan = _Scan(vehicle=vehicle_of(records))
    if scan.vehicle is None:
        return scan
    vsys = scan.vehicle[0]
    upload: _Transfer | None = None
    download: _Transfer | None = None
    in_auto: bool | None = None
    requested: dict[int, float] = {}  # the GCS's last COMMAND_LONG param2 by command
    for rec in records:
        msg, kind, t = rec.msg, rec.kind, rec.t_unix_s
        from_vehicle = rec.src[0] == vsys
        to_vehicle = int(getattr(msg, "target_system", -1)) in (0, vsys)
        if int(getattr(msg, "mission_type", 0) or 0) != mavlink.MAV_MISSION_TYPE_MISSION:
            continue
        if kind == "MISSION_COUNT":
            if from_vehicle:
                download = _Transfer(int(msg.count))
                if download.count == 0:
                    scan.missions.append((t, [], "downloaded"))
            elif to_vehicle:
                upload = _Transfer(int(msg.count))
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            transfer = download if from_vehicle else upload if to_vehicle else None
            if transfer is not None and 0 <= int(msg.seq) < transfer.count:
                transfer.items[int(msg.seq)] = item_from_message(msg)
                if from_vehicle and (items := transfer.complete()) is not None:
                    scan.missions.append((t, items, "downloaded"))
                    download = None
        elif kind == "MISSION_ACK" and from_vehicle and upload is not None:
            if int(msg.type) == mavlink.MAV_MISSION_ACCEPTED:
                items = upload.complete()
                if items is not None:
                    scan.missions.append((t, items, "uploaded"))
            upload = None
        elif kind == "COMMAND_LONG" and not from_vehicle and to_vehicle:
            requested[int(msg.command)] = float(msg.param2)
        elif kind == "COMMAND_ACK" and from_vehicle:
            command = int(msg.command)
            if int(msg.result) != mavlink.MAV_RESULT_ACCEPTED:
                continue
            if command == mavlink.MAV_CMD_MISSION_START:
                scan.starts.append((t, "MAV_CMD_MISSION_START accepted"))
                in_auto = True  # so the HEARTBEAT in AUTO that follows is the same start
            elif command == mavlink.MAV_CMD_DO_SET_MODE and requested.get(command) == auto_mode:
                if not in_auto:
                    scan.starts.append((t, "DO_SET_MODE AUTO accepted"))
                in_auto = True
        elif kind == "HEARTBEAT" and rec.src == scan.vehicle:
            auto = int(msg.custom_mode) == auto_mode and bool(
                msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            )
            if auto and not in_auto:
                scan.starts.append((t, "HEARTBEAT in AUTO"))
            elif in_auto and not auto:
                scan.leaves_auto.append(t)
            in_auto = auto
        elif from_vehicle and kind == "MISSION_ITEM_REACHED":
            scan.reached.append((t, int(msg.seq)))
        elif from_vehicle and kind == "MISSION_CURRENT":
            if int(getattr(msg, "mission_state", 0)) == mavlink.MISSION_STATE_COMPLETE:
                scan.complete_states.append(t)
        elif from_vehicle and kind == "HOME_POSITION":
            scan.homes.append(Home.from_e7(int(msg.latitude), int(msg.longitude), msg.altitude))
        elif from_vehicle and kind == "GLOBAL_POSITION_INT":
            scan.gpi.append((t, msg.time_boot_ms / 1000.0, int(msg.lat), int(msg.lon)))
        elif from_vehicle and kind == "LOCAL_POSITION_NED":
            scan.lpn.append((t, msg.time_boot_ms / 1000.0, float(msg.x), float(msg.y)))
    return scan


Event = tuple[float, str]  # (log time [s], what happened)


def _merge_starts(starts: list[Event], within_s: float = 2.0) -> list[Event]:
    """A MISSION_START ack and the HEARTBEAT in AUTO that follows are one start."""
    merged: list[Event] = []
    for t, label in sorted(starts):
        if merged and t - merged[-1][0] <= within_s:
            continue
        merged.append((t, label))
    return merged


def analyse_tlog(
    path: Path | str,
    *,
    mission: Sequence[Waypoint] | None = None,
    home: Home | None = None,
    auto_mode: int = DOLPHIN_MODES["AUTO"],
) -> RunReport:
    """Read ``path`` and compute the tracking figures of its (last) mission run.

    mission : the path to compare with, instead of the one found in the log.
    home : the NED origin, instead of the log's HOME_POSITION.
    auto_mode : the custom_mode of the vehicle's mission mode (AUTO = 3 on robodolphin).
    """
    records = list(read_tlog(path, _KINDS))
    scan = _scan(records, auto_mode)
    notes = [ESTIMATE_NOTE]
    starts = _merge_starts(scan.starts)
    start_t, start_event = starts[-1] if starts else (math.nan, "")

    # the mission: given, else the last known before the start, else the first after it
    mission_source = "given"
    items: list[Waypoint] = list(mission) if mission is not None else []
    if mission is None:
        before = [m for m in scan.missions if not m[0] > start_t]
        after = [m for m in scan.missions if m[0] > start_t]
        chosen = before[-1] if before else (after[0] if after else None)
        if chosen is None:
            mission_source = "none"
            notes.append("no mission in the log (pass one with --mission)")
        else:
            items, mission_source = chosen[1], chosen[2]

    home_source = "given"
    if home is None:
        if scan.homes:
            home, home_source = scan.homes[-1], "HOME_POSITION"
        elif items and items[0].is_global:
            home = Home.from_e7(items[0].lat_e7, items[0].lon_e7)
            home_source = "waypoint 0"
            notes.append("no HOME_POSITION in the log: NED origin at waypoint 0, pool not placed")
        else:
            home_source = "none"
    path_xy = mission_xy(items, home) if home is not None else np.empty((0, 2))

    # positions: global (about home) when possible, else local
    if scan.gpi and home is not None:
        position_source = "GLOBAL_POSITION_INT"
        rows = [(t, b, *e7_to_ned(home, lat, lon)) for t, b, lat, lon in scan.gpi]
    elif scan.lpn:
        position_source = "LOCAL_POSITION_NED"
        rows = list(scan.lpn)
        if home_source != "HOME_POSITION":
            notes.append("LOCAL_POSITION_NED assumed to be about the mission's home")
    else:
        position_source, rows = "none", []
    pos = np.array(rows, dtype=np.float64).reshape(-1, 4)
    all_xy = pos[:, 2:4]

    # the window
    completed, end_event = False, ""
    end_t = math.nan
    if starts:
        last_seq = len(items) - 1
        finals = [t for t, seq in scan.reached if t >= start_t and seq == last_seq]
        finals += [t for t in scan.complete_states if t >= start_t]
        leaves = [t for t in scan.leaves_auto if t > start_t]
        if finals:
            completed, end_t = True, min(finals)
            end_event = "last MISSION_ITEM_REACHED" if last_seq >= 0 else "mission complete"
            if leaves and min(leaves) < end_t:
                completed, end_t, end_event = False, min(leaves), "left AUTO"
        elif leaves:
            end_t, end_event = min(leaves), "left AUTO"
        elif len(pos):
            end_t, end_event = float(pos[-1, 0]), "end of log"
    else:
        notes.append("no mission start in the log: no tracking figures")
    window = (pos[:, 0] >= start_t) & (pos[:, 0] <= end_t) if starts else np.zeros(len(pos), bool)
    sel = pos[window]
    error: FloatArray = np.empty(0)
    if len(path_xy) >= 2 and len(sel):
        error = np.asarray(distance_to_polyline(path_xy, sel[:, 2:4]), dtype=np.float64)
    elif starts and len(path_xy) < 2:
        notes.append("the mission has fewer than two positions: no path to compare with")
    boot = sel[:, 1]
    if len(boot) and np.all(np.diff(boot) >= 0):
        t_s = boot - boot[0]
        duration = float(boot[-1] - boot[0])
    else:
        t_s = sel[:, 0] - sel[0, 0] if len(sel) else np.empty(0)
        duration = float(t_s[-1]) if len(t_s) else math.nan
    return RunReport(
        log=str(path),
        mission=items,
        mission_source=mission_source,
        home=home,
        home_source=home_source,
        path_xy=path_xy,
        position_source=position_source,
        started=bool(starts),
        start_event=start_event,
        completed=completed,
        end_event=end_event,
        t_s=np.asarray(t_s, dtype=np.float64),
        xy=sel[:, 2:4],
        error_m=error,
        all_xy=all_xy,
        duration_s=duration,
        wall_s=float(end_t - start_t) if starts and math.isfinite(end_t) else math.nan,
        notes=notes,
    )


def format_report(report: RunReport) -> str:
    """The report as a few lines of text."""
    r = report

    def fmt(v: float, unit: str) -> str:
        return "—" if math.isnan(v) else f"{v:.3f} {unit}"

    lines = [
        f"log        {r.log}",
        f"mission    {len(r.mission)} items ({r.mission_source})",
        "home       "
        + (f"{r.home.lat_deg:.7f}, {r.home.lon_deg:.7f}" if r.home else "unknown")
        + f" ({r.home_source})",
        f"positions  {r.position_source}, {r.samples} samples in the window",
        f"start      {r.start_event or '—'}",
        f"end        {r.end_event or '—'}",
        f"completed  {'yes' if r.completed else 'no'}",
        f"duration   {fmt(r.duration_s, 's')} (vehicle clock), {fmt(r.wall_s, 's')} (log clock)",
        f"RMSE       {fmt(r.rmse_m, 'm')}",
        f"MAE        {fmt(r.mae_m, 'm')}",
        f"max        {fmt(r.max_m, 'm')}",
    ]
    lines += [f"note       {n}" for n in r.notes]
    return "\n".join(lines)
