"""A recorded flight (.tlog) as a sequence of the page's states, for replay and animation.

The log is read once, in order, into a ``VehicleClient`` that is fed the vehicle's messages
(``ClientCore.feed``), and a ``VehicleView`` turns that client into a ``state`` every
``1/rate_hz`` s — the live page's code path, so a replay shows what the live page showed.
The frames' clock is the vehicle's ``time_boot_ms`` (its sensor clock: in a lockstep
simulation the simulated time, so a replay at ×1 swims at the true speed), made continuous
across a vehicle restart; messages without a stamp take the last one seen. The client's
own clock — the heartbeat's age, the link's health — is the log's stamps, the ground
station's wall clock, as it was lived.

The mission and home are the report's (``analyse_tlog``: the last mission uploaded or
downloaded before the start, HOME_POSITION); the body's geometry and servo mapping come
from the PARAM_VALUEs in the log (``dolphin-gcs record`` and ``web --record`` read every
parameter first), the paper robot's defaults otherwise (``geometry_source``).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from groundstation.client import VehicleClient
from groundstation.link import MavMessage, mavlink
from groundstation.report import analyse_tlog, vehicle_of
from groundstation.tlog import read_tlog
from groundstation.web.state import HISTORY_FIELDS, History, VehicleView

MAX_FRAMES = 40_000  # a longer log is sampled more coarsely (memory stays bounded)
RESTART_S = 1.0  # a vehicle clock that steps back by more than this is a restart
GAP_FRAMES = 10  # a silence longer than this many periods is skipped, not filled


class _NoLink:
    """The replay client's transport: it never receives and drops what it would send."""

    def send(self, msg: MavMessage) -> None:
        pass

    def recv(self, timeout_s: float) -> MavMessage | None:
        return None


@dataclass
class Replay:
    """The states of a log at ``rate_hz`` and what the page needs beside them."""

    path: Path
    frames: list[dict[str, Any]]  # state messages, ``t_s`` from the log's first stamp [s]
    times_s: list[float]
    history_index: list[int]  # frame index of each history sample
    mission: dict[str, Any]  # the mission message
    notes: list[str]
    t0_vehicle_s: float  # the vehicle's clock at t_s = 0 [s] (its time_boot_ms / 1000)

    @property
    def duration_s(self) -> float:
        return self.times_s[-1] if self.times_s else 0.0

    @property
    def first_drawn_s(self) -> float:
        """The first moment with a body to draw (a log starts before the first servo output)."""
        return next((t for t, f in zip(self.times_s, self.frames, strict=True) if f["body"]), 0.0)

    def index_at(self, t_s: float) -> int:
        """The last frame at or before ``t_s``."""
        return max(0, bisect.bisect_right(self.times_s, t_s) - 1)

    def history_until(self, index: int) -> dict[str, Any]:
        """The history message of the frames up to ``index``."""
        n = bisect.bisect_right(self.history_index, index)
        kept = [self.frames[i] for i in self.history_index[:n]]
        return {"type": "history", **{f: [s.get(f) for s in kept] for f in HISTORY_FIELDS}}


def _vehicle_clock_s(msg: MavMessage) -> float | None:
    boot_ms = getattr(msg, "time_boot_ms", None)
    return None if boot_ms is None else float(boot_ms) / 1000.0


def load_replay(path: Path | str, rate_hz: float = 20.0) -> Replay:
    """Read ``path`` into frames (module docstring). Raises ValueError for a log without a
    vehicle."""
    path = Path(path)
    records = list(read_tlog(path))
    vehicle = vehicle_of(records)
    if vehicle is None:
        raise ValueError(f"{path}: no vehicle HEARTBEAT in the log")
    report = analyse_tlog(path)
    stamps = [t for r in records if r.src == vehicle and (t := _vehicle_clock_s(r.msg)) is not None]
    span = (max(stamps) - min(stamps)) if stamps else 0.0
    period = max(1.0 / rate_hz, span / MAX_FRAMES)
    vehicle_s = 0.0  # the frames' clock
    wall = [records[0].t_unix_s]  # the client's clock: the log's stamps, as the GCS lived it
    client = VehicleClient(_NoLink(), vehicle[0], vehicle[1], clock=lambda: wall[0])
    view = VehicleView(client, "replay")
    view.home = report.home
    view.bytewise = _bytewise(records, vehicle)
    history = History()
    frames: list[dict[str, Any]] = []
    history_index: list[int] = []
    t0: float | None = None
    offset = 0.0
    last_raw: float | None = None
    next_frame = 0.0
    for rec in records:
        msg = rec.msg
        if rec.src == vehicle and (raw := _vehicle_clock_s(msg)) is not None:
            if last_raw is not None and raw < last_raw - RESTART_S:
                offset += last_raw - raw  # the vehicle restarted: its clock goes on
            last_raw = raw
            if t0 is None:
                t0 = raw + offset
            vehicle_s = max(vehicle_s, raw + offset - t0)
        wall[0] = rec.t_unix_s
        view.observe(msg)
        client.feed(msg)
        if t0 is None or client.latest("HEARTBEAT") is None:
            continue
        if vehicle_s - next_frame > GAP_FRAMES * period:
            next_frame = vehicle_s
        while vehicle_s >= next_frame:
            state = view.state(next_frame)
            frames.append(state)
            if history.add(state):
                history_index.append(len(frames) - 1)
            next_frame += period
    if not frames:
        raise ValueError(f"{path}: the log has no timed telemetry from the vehicle")
    notes = list(report.notes)
    if view.geometry_source != "vehicle":
        notes.append("no VEH_* parameters in the log: the body is drawn with the defaults")
    return Replay(
        path=path,
        frames=frames,
        times_s=[float(f["t_s"]) for f in frames],
        history_index=history_index,
        mission=view.mission_message(report.mission),
        notes=notes,
        t0_vehicle_s=t0 or 0.0,
    )


def _bytewise(records: list[Any], vehicle: tuple[int, int]) -> bool:
    """How the logged vehicle encodes integer parameters (ParamProtocol.param_bytewise's
    rule): AUTOPILOT_VERSION's capability bits, else bytewise unless ArduPilot."""
    for rec in records:
        if rec.src == vehicle and rec.kind == "AUTOPILOT_VERSION":
            caps = int(rec.msg.capabilities)
            if caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE:
                return True
            if caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST:
                return False
    for rec in records:
        if rec.src == vehicle and rec.kind == "HEARTBEAT":
            return bool(rec.msg.autopilot != mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA)
    return True


def frame_at(replay: Replay, t_s: float) -> dict[str, Any]:
    """The state shown at ``t_s`` (clamped to the log)."""
    return replay.frames[replay.index_at(min(max(t_s, 0.0), replay.duration_s))]
