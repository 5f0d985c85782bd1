"""The vehicle: the controller with its protocols, its links' codecs and two schedulers.

* The **control scheduler** ticks sensor frames, each on its own clock (``time_usec``) — in
  lockstep every frame, on that clock; in real time the newest frame once it is due at
  SCHED_LOOP_HZ of that clock (``realtime_tick_due``), its statistics on the firmware's
  wall clock × the speed-up. Its first task is the control tick, which answers the frame
  with SERVO_OUTPUT_RAW before anything else happens.
* The **link scheduler** runs on the wall clock at 50 Hz: ground-station input, protocol
  timeouts, telemetry, and the watchdogs of the sensor stream and the ground station (the
  failsafes that need a wall clock: FS_GCS_TMO; FS_SENSOR_TMO in real time). In lockstep
  FS_SENSOR_TMO is on the sensor clock — a gap in the frames' time — and the wall clock only
  has a liveness limit (``sensor_liveness_s``), so that a paused or loaded lockstep run
  flies the same trajectory. Telemetry rates are
  therefore per wall-clock second even when a lockstep run goes 50× faster than real
  time — a ground station sees a steady stream, and the run is not slowed down by
  thousands of messages per second.

Nothing here opens a socket: the process passes ``send_gcs`` and ``send_servo``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from firmware_py.app.flightlog import FlightLog
from firmware_py.app.frames import FrameKind, FrameTracker
from firmware_py.app.telemetry import LoopFigures, Telemetry
from firmware_py.comms.codec import MavMessage, discard_partial, new_mavlink, pack
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.comms.geo import Home, from_e7, global_to_ned
from firmware_py.comms.signing import (
    SigningParser,
    enable_signing,
    is_signature_rejection,
    timestamp_from_unix,
)
from firmware_py.config import new_param_store
from firmware_py.controller import Controller
from firmware_py.estimation import Estimator
from firmware_py.frame import DOLPHIN, Frame
from firmware_py.hil import HilDecoder, ServoEncoder
from firmware_py.learned.mlp import MlpPolicy
from firmware_py.messages import SensorFrame
from firmware_py.params import ParamStore
from firmware_py.persist import ImmediateStorage, Storage
from firmware_py.scheduler import Scheduler, Task
from firmware_py.tick_types import Severity

LINK_HZ = 50
SIGNING_NOTICE_S = 10.0  # at most one STATUSTEXT about rejected unsigned messages per this
# Real time: over each window of wall time, more than this fraction of control periods
# longer than 1.2 × nominal means the machine does not keep the asked speed-up; the vehicle
# says so (STATUSTEXT WARNING) instead of flying on a clock it cannot hold.
PACE_WINDOW_S = 5.0
PACE_LATE_FRACTION = 0.1
CONTROL_BUDGET_US = 5_000  # the tick measures ~0.3 ms; 5 ms leaves room on a loaded CPU
SendBytes = Callable[[bytes], None]
RecvBytes = Callable[[], Iterable[bytes]]


def perf_counter_us() -> int:
    return time.perf_counter_ns() // 1000


@dataclass(frozen=True)
class VehicleOptions:
    sysid: int = 1
    compid: int = 1
    state_dir: Path | None = None
    flight_log: Path | None = None  # one CSV row per control tick (flightlog.py)
    signing_key: bytes | None = None  # MAVLink 2 signing on the GCS link (comms/signing.py)
    # NAME → value set after the saved parameters are loaded (dolphin-fw --param), before
    # the loop rate is read
    param_overrides: tuple[tuple[str, float], ...] = ()
    sensor_liveness_s: float = 10.0  # lockstep: wall time without a frame = stream lost [s]
    signing_timestamp: int = 0  # least first signing timestamp [10 µs since 2015]; the
    # timestamp follows the wall clock (``unix_clock``) and what has been accepted


class Vehicle:
    def __init__(
        self,
        options: VehicleOptions,
        send_gcs: SendBytes,
        send_servo: SendBytes,
        recv_gcs: RecvBytes = list,
        params: ParamStore | None = None,
        estimator: Estimator | None = None,
        timer_us: Callable[[], int] = perf_counter_us,
        unix_clock: Callable[[], float] = time.time,
        trust_gcs_sender: Callable[[], None] = lambda: None,
        storage: Storage | None = None,
        frame: Frame | None = None,
        policy: MlpPolicy | None = None,
    ) -> None:
        self.options = options
        self._unix_clock = unix_clock  # the calendar, for the signing timestamp only
        self._send_gcs = send_gcs
        self._send_servo = send_servo
        self._recv_gcs = recv_gcs
        self._trust_gcs_sender = trust_gcs_sender  # after a datagram that held a valid packet
        frame = frame if frame is not None else DOLPHIN
        if params is None:
            params = new_param_store(frame, policy.kind if policy is not None else "")
        self.controller = Controller(params, estimator, policy, frame)
        # where parameters and the mission are written; the process passes a WriterThread
        # so that no save runs beside the control tick (acknowledged once on disk)
        self.storage: Storage = storage if storage is not None else ImmediateStorage()
        self.mav: Any = new_mavlink(options.sysid, options.compid)
        self.endpoint = GcsEndpoint.create(
            self.controller,
            self.send,
            state_dir=options.state_dir,
            sysid=options.sysid,
            compid=options.compid,
            say=self.controller.say,
            set_current=self.controller.set_current_waypoint,
            extra_message=self._requested_message,
            storage=self.storage,
        )
        for warning in self.endpoint.load_state():
            self.controller.say(Severity.WARNING, warning)
        self.override_errors: list[str] = []
        for name, value in options.param_overrides:
            result = self.controller.params.set(name, value)
            if not result.ok:
                self.override_errors.append(f"{name}={value!r}: {result.reason}")
        # SCHED_LOOP_HZ is read once, here: the schedulers, the frame tracker and the real-
        # time timer are sized by it; a new value waits for the next start.
        self.loop_hz = self.controller.config.loop_hz
        self.period_error = ""  # lockstep: the plant's frames come at another period
        self._loop_hz_noticed = False
        self.telemetry = Telemetry(self.controller, self.endpoint, self.send, self.figures)
        self._home_version = -1
        self._home = Home.from_params(self.controller.params.values())
        self.hil = HilDecoder(self._to_ned, options.sysid)
        self.servo_encoder = ServoEncoder(options.sysid, options.compid, frame.channels)
        loop_hz = self.loop_hz
        self.frames = FrameTracker(1_000_000 // loop_hz)
        self.control = Scheduler(
            [Task("control", loop_hz, CONTROL_BUDGET_US, self._control_task)], loop_hz, timer_us
        )
        self.link = Scheduler(
            [
                Task("gcs_in", LINK_HZ, 4_000, self._gcs_in_task),
                Task("gcs_poll", LINK_HZ, 2_000, self._gcs_poll_task),
                Task("telemetry", LINK_HZ, 4_000, self._telemetry_task),
                Task("failsafe", 10, 500, self._failsafe_task),
            ],
            LINK_HZ,
            timer_us,
        )
        self._gcs_parser: Any = SigningParser(
            None, srcSystem=options.sysid, srcComponent=options.compid
        )
        self._gcs_parser.robust_parsing = True
        if options.signing_key is not None:
            key = options.signing_key
            stamp = max(options.signing_timestamp, timestamp_from_unix(unix_clock()))
            enable_signing(self.mav, key, stamp, sign_outgoing=True)
            # One signing state for both directions (the spec's one timestamp per link):
            # what we send is never stamped before anything we have accepted.
            self._gcs_parser.signing = self.mav.signing
        self.flight_log = FlightLog(options.flight_log) if options.flight_log else None
        self._frame: SensorFrame | None = None  # the frame the next control tick uses
        self._frame_fresh = False
        self._next_tick_usec: int | None = None  # real time: the sensor time the next tick is due
        self._last_answer = b""
        self._wall_s = 0.0
        self.gcs_bad_packets = 0
        self.gcs_signature_rejected = 0  # unsigned, wrongly signed or replayed: refused
        self._signing_noticed_s = -math.inf
        # watchdogs (wall clock of the link loop)
        self._frames_arrived = False
        self._lockstep = True  # which sensor path runs (on_sensor_payload or …_realtime)
        self._last_frame_s: float | None = None
        self._sensor_lost = False
        self._gcs_lost = False
        self._pace_window: tuple[float, int, int] | None = None  # (wall s, loops, long loops)
        self.pace_warnings = 0

    # -- wiring ---------------------------------------------------------------------------
    def send(self, msg: MavMessage) -> None:
        signing = self.mav.signing
        if signing.sign_outgoing:
            # Never behind the wall clock: pymavlink grows the timestamp by one unit per
            # packet, and a ground station refuses a new stream > 60 s in its past.
            signing.timestamp = max(signing.timestamp, timestamp_from_unix(self._unix_clock()))
        self._send_gcs(pack(self.mav, msg))

    def _to_ned(self, lat_e7: int, lon_e7: int) -> tuple[float, float]:
        params = self.controller.params
        if self._home_version != params.version:  # every fix passes here: rebuild on change
            self._home = Home.from_params(params.values())
            self._home_version = params.version
        return global_to_ned(self._home, from_e7(lat_e7), from_e7(lon_e7))

    def _requested_message(self, msg_id: int) -> MavMessage | None:
        messages = self.telemetry.message(msg_id, self.boot_ms)
        return messages[0] if messages else None

    @property
    def boot_ms(self) -> int:
        last = self.frames.last_time_usec
        return (last or 0) // 1000 % (1 << 32)

    def figures(self) -> LoopFigures:
        report = self.control.report()
        period = self.control.period_us
        return LoopFigures(
            load_permille=round(1000 * report.work_us_p50 / period) if report.loops else 0,
            work_us_p99=report.work_us_p99,
            overruns=report.overruns,
            long_loops=report.long_loops,
            frames_dropped=self.frames.dropped,
            sensors_healthy=self._frame is not None,
        )

    # -- sensor side ----------------------------------------------------------------------
    def on_sensor_payload(self, payload: bytes) -> None:
        """Lockstep: every new frame runs one control loop at its own time and is answered;
        a repeated frame is answered again without a tick."""
        self._lockstep = True
        for frame in self._decode_sensors(payload):
            last_usec = self.frames.last_time_usec
            kind = self.frames.classify(frame.time_usec)
            if kind is FrameKind.RESET:
                self.controller.on_sensor_reset()
            if kind is FrameKind.NEW and last_usec is not None:
                if self.frames.counters.ticks == 1:  # the first period the plant stepped
                    self._check_period(frame.time_usec - last_usec)
                self._check_sensor_gap((frame.time_usec - last_usec) * 1e-6)
            if self.period_error:
                continue  # refused: no tick, no answer (the plant stops with its timeout)
            if kind is FrameKind.DUPLICATE:
                if self._last_answer:
                    self._send_servo(self._last_answer)
                continue
            if kind is FrameKind.OUT_OF_ORDER:
                continue
            self._frame, self._frame_fresh = frame, True
            self.control.run_loop(frame.time_usec)

    def _check_period(self, gap_us: int) -> None:
        """Lockstep: plant and firmware must agree on the control period."""
        if gap_us != self.frames.period_us:
            self.period_error = (
                f"the plant steps {gap_us / 1000:g} ms, SCHED_LOOP_HZ {self.loop_hz} Hz is "
                f"{self.frames.period_us / 1000:g} ms: refusing to run (start both at one rate)"
            )
            self.controller.say(Severity.CRITICAL, self.period_error)

    def _check_sensor_gap(self, gap_s: float) -> None:
        """Lockstep: FS_SENSOR_TMO on the sensor clock. Frames that skip more than it are a
        stream lost for that long and back now (the mission resumes per FS_SENSOR_RESUME)."""
        if gap_s > self.controller.config.failsafe.sensor_timeout_s and not self._sensor_lost:
            self.controller.on_sensor_lost(gap_s)
            self.controller.on_sensor_back()

    def on_sensor_payload_realtime(self, payload: bytes) -> None:
        """Real time: keep only the newest frame for the next tick."""
        self._lockstep = False
        for frame in self._decode_sensors(payload):
            kind = self.frames.classify(frame.time_usec)
            if kind is FrameKind.RESET:
                self.controller.on_sensor_reset()
                self._next_tick_usec = None
            if kind in (FrameKind.NEW, FrameKind.RESET):
                if self._frame_fresh:
                    self.frames.counters.skipped += 1
                self._frame, self._frame_fresh = frame, True

    def _decode_sensors(self, payload: bytes) -> list[SensorFrame]:
        before, other_before = self.hil.bad_packets, self.hil.other_system
        self.hil.tilt_compensated = self.controller.params["EKF_TILT"] == 1
        frames = self.hil.decode(payload)
        self.frames.counters.bad_packets += self.hil.bad_packets - before
        self.frames.counters.other_system += self.hil.other_system - other_before
        if frames:
            self._frames_arrived = True
            if self._sensor_lost:
                self._sensor_lost = False
                self.controller.on_sensor_back()
        return frames

    def check_realtime_pace(self, now_s: float, speedup: float) -> None:
        """Real time, on the link loop [s, wall clock]: once per ``PACE_WINDOW_S``, warn
        when more than ``PACE_LATE_FRACTION`` of the window's control periods ran long —
        the machine is too busy for this speed-up."""
        loops, late = self.control.report().loops, self.control.long_loops
        if self._pace_window is None:
            self._pace_window = (now_s, loops, late)
            return
        since_s, loops0, late0 = self._pace_window
        if now_s - since_s < PACE_WINDOW_S:
            return
        self._pace_window = (now_s, loops, late)
        ran, long_ = loops - loops0, late - late0
        if ran > 0 and long_ > PACE_LATE_FRACTION * ran:
            self.pace_warnings += 1
            self.controller.say(
                Severity.WARNING,
                f"real time x{speedup:g} not kept: {long_}/{ran} loops late",
            )

    def realtime_tick_due(self) -> bool:
        """Real time: a frame not ticked yet whose time has reached the next tick's."""
        frame, due = self._frame, self._next_tick_usec
        return frame is not None and self._frame_fresh and (due is None or frame.time_usec >= due)

    def tick_realtime(self, now_usec: int) -> None:
        """Real time: one control loop with the newest frame, on its clock — the time that
        passes in the tick (the estimator's prediction, the CPG, guidance) is the time the
        frames say passed on the vehicle, however late the tick runs. The next tick is due
        a loop period later on that clock (from this frame if the firmware fell behind: no
        backlog is caught up). A frame already ticked is ticked again with no time passing
        (a stale tick: counted, and the failsafes still answer). ``now_usec`` is the
        firmware's wall clock × the speed-up [µs]: the loop's period statistics, and so the
        pace warnings, are on it — whether the vehicle's loop kept the speed-up."""
        frame = self._frame
        if frame is None:
            return  # nothing to steer on yet
        if self._frame_fresh:
            due, period = self._next_tick_usec, self.frames.period_us
            if due is None or due + period <= frame.time_usec:
                due = frame.time_usec
            self._next_tick_usec = due + period
        else:
            self.frames.counters.stale_ticks += 1
        self.control.run_loop(now_usec)

    def _control_task(self, now_usec: int) -> None:
        frame = self._frame
        if frame is None:
            return
        self._frame_fresh = False
        answer = self.controller.tick(frame)
        self.frames.counters.ticks += 1
        self._last_answer = self.servo_encoder.encode(answer)
        self._send_servo(self._last_answer)
        if self.flight_log is not None and self.controller.last is not None:
            self.flight_log.write(self.controller.last)

    def close(self) -> None:
        self.storage.close()  # pending saves are written and acknowledged first
        if self.flight_log is not None:
            self.flight_log.close()

    # -- ground-station side --------------------------------------------------------------
    def on_gcs_datagram(self, data: bytes, now_s: float) -> bool:
        """One UDP datagram: every whole packet in it is handled; what is left of a packet
        cut short is dropped with the datagram. With a signing key, packets that are not
        signed with it (or replay an earlier one) are refused and counted. True when at
        least one packet was valid (and verified): its sender may be replied to."""
        valid = False
        try:
            messages = self._gcs_parser.parse_buffer(data) or []
        except Exception:  # pymavlink raises on some malformed input; count, never crash
            messages = [None]
        if discard_partial(self._gcs_parser):
            self.gcs_bad_packets += 1
        for msg in messages:
            if msg is None or msg.get_type() == "BAD_DATA":
                if msg is not None and is_signature_rejection(msg):
                    self._signature_rejected(now_s)
                else:
                    self.gcs_bad_packets += 1
                continue
            valid = True
            self.endpoint.handle(msg, now_s)
        return valid

    def _signature_rejected(self, now_s: float) -> None:
        self.gcs_signature_rejected += 1
        if now_s - self._signing_noticed_s >= SIGNING_NOTICE_S:
            self._signing_noticed_s = now_s
            count = self.gcs_signature_rejected
            self.controller.say(Severity.WARNING, f"signing: {count} unsigned/bad msgs refused")

    def service_link(self, now_s: float) -> None:
        """One link-scheduler loop on the wall clock [s]."""
        self._wall_s = now_s
        self.storage.poll()  # acknowledge what has been saved since
        self.link.run_loop(round(now_s * 1e6))

    def service_gcs_input(self, now_s: float) -> None:
        """Ground-station input handled as soon as it arrives, between link loops [s, the
        link's wall clock]: a mission or parameter transfer, where every message waits for
        the answer to the one before, then runs at the link's round-trip time instead of
        one message per 20 ms link loop. Telemetry and timeouts stay on the link loop."""
        self.storage.poll()
        for datagram in self._recv_gcs():
            if self.on_gcs_datagram(datagram, now_s):
                self._trust_gcs_sender()

    def _gcs_in_task(self, now_usec: int) -> None:
        self.service_gcs_input(self._wall_s)

    def _gcs_poll_task(self, now_usec: int) -> None:
        self.endpoint.poll(self._wall_s)
        wanted = self.controller.config.loop_hz
        if wanted != self.loop_hz and not self._loop_hz_noticed:
            self._loop_hz_noticed = True
            self.controller.say(
                Severity.WARNING,
                f"SCHED_LOOP_HZ {wanted} takes effect at the next start (now {self.loop_hz} Hz)",
            )

    def _telemetry_task(self, now_usec: int) -> None:
        self.telemetry.run(self._wall_s, self.boot_ms)

    def _failsafe_task(self, now_usec: int) -> None:
        """Watchdogs on the link's wall clock: the sensor stream (after its first frame;
        FS_SENSOR_TMO in real time, the liveness limit in lockstep) and the ground station
        (after its first heartbeat)."""
        now = self._wall_s
        cfg = self.controller.config.failsafe
        limit_s = cfg.sensor_timeout_s
        if self._lockstep:
            limit_s = max(limit_s, self.options.sensor_liveness_s)
        if self._frames_arrived:
            self._frames_arrived = False
            self._last_frame_s = now
        elif self._last_frame_s is not None and not self._sensor_lost:
            silent = now - self._last_frame_s
            if silent > limit_s:
                self._sensor_lost = True  # frames coming back clear it (_decode_sensors)
                self.controller.on_sensor_lost(silent)
        age = self.endpoint.gcs_heartbeat_age_s(now)
        if math.isfinite(age):
            lost = age > cfg.gcs_timeout_s
            if lost and not self._gcs_lost:
                self.controller.on_gcs_lost(age)
            elif self._gcs_lost and not lost:
                self.controller.on_gcs_back()
            self._gcs_lost = lost

    def stats(self) -> dict[str, Any]:
        control = self.control.report()
        link = self.link.report()
        return {
            "frames": vars(self.frames.counters),
            "frames_dropped": self.frames.dropped,
            "control_loop": vars(control),
            "link_loop": vars(link),
            "tasks": {
                name: {"runs": s.runs, "overruns": s.overruns, "slips": s.slips}
                for sched in (self.control, self.link)
                for name, s in sched.stats.items()
            },
            "gcs_bad_packets": self.gcs_bad_packets,
            "gcs_signature_rejected": self.gcs_signature_rejected,
            "signing": self.options.signing_key is not None,
            "failsafes": {k.name: reason for k, reason in self.controller.failsafes.items()},
            "failsafe_count": self.controller.failsafe_count,
            "failsafe_log": [
                {"time_usec": e.time_usec, "kind": e.kind.name, "reason": e.reason}
                for e in self.controller.failsafe_log
            ],
            "fence_clearances": self.controller.fence_clearances,
            "gcs_handler_errors": self.endpoint.errors,
            "servo_clamps": list(self.controller.servo_clamps),
            "clock_resets": self.controller.clock_resets,
            "mode": self.controller.modes.id.name,
            "mission_started_usec": self.controller.mission_started_usec,
            "mission_completed_usec": self.controller.mission_completed_usec,
        }
