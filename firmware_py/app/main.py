"""dolphin-fw — the robodolphin firmware as a process.

    dolphin-fw [--sysid 1] [--gcs udpout:127.0.0.1:14550 --gcs udpout:127.0.0.1:14551]
               [--zenoh-connect tcp/127.0.0.1:7450]
               [--state-dir DIR] [--lockstep | --realtime [--speedup X]] [--param NAME=VALUE]
               [--signing-key FILE] [--policy FILE.npz]

Talks MAVLink 2 to ground stations over UDP (every ``--gcs`` output gets the same stream:
by default 14550 for a live view or a stock GCS and 14551 for ``dolphin-gcs`` commands, as
ArduPilot's SITL does) and to the plant over Zenoh (docs/interface.md,
mavzenoh/keys.py). In lockstep (default) the control loop runs once per sensor frame on the
frame's clock; in real time at SCHED_LOOP_HZ of the frames' clock, on the newest frame
(``run_realtime``), the plant stepping on the wall clock without waiting. The
link loop (ground station, telemetry) runs at 50 Hz of wall clock in both. Parameters and
the mission persist in the state directory. SIGINT/SIGTERM stop it cleanly; --stats-json
writes the loop and frame counters on the way out. With --signing-key (a file of 32 bytes,
``dolphin-gcs keygen FILE``) the ground-station link is MAVLink 2 signed: only messages
signed with that key are obeyed, and everything sent is signed (comms/signing.py).
With --policy a learned look-ahead (a plain MLP weight file, firmware_py/learned/mlp.py) is
loaded and checked at start — a missing or malformed file is refused with the reason, exit
code 2 — and ``LOS_DELTA_MODE`` = 2 flies it.
"""

from __future__ import annotations

import argparse
import json
import math
import selectors
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from firmware_py.app.udp import DEFAULT_GCS, UdpLinks, parse_gcs_url
from firmware_py.app.vehicle import LINK_HZ, Vehicle, VehicleOptions
from firmware_py.comms.signing import load_key, timestamp_from_unix
from firmware_py.config import new_param_store
from firmware_py.frame import Frame
from firmware_py.learned.mlp import MlpPolicy, PolicyFileError, load_policy
from firmware_py.params import ParamStore
from firmware_py.persist import WriterThread
from mavzenoh import FrameLink, VehicleKeys
from mavzenoh.cli import add_zenoh_arguments, endpoints_from_args
from mavzenoh.config import is_loopback
from vehicles.options import add_vehicle_option, vehicle_from_args

# Input handled per pass of the main loop, so that a flood on either link cannot starve the
# control tick (tests/integration/test_byte_flood.py): what does not fit waits for the next
# pass — and under a flood the bounded queues drop it (the kernel's UDP buffer, the Zenoh ring).
SENSOR_INPUT_BUDGET_S = 0.003
GCS_DATAGRAMS_PER_PASS = 32
# Real time: without a due sensor frame for this many loop periods of wall clock, the loop
# ticks on the last frame anyway (a stale tick), so that a stalled stream still gets answers.
STALL_PERIODS = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dolphin-fw",
        description=(
            "robodolphin firmware: LOS/ALOS guidance, CPG and servo output for a multi-link "
            "swimmer (the vehicle's frame from its file, --vehicle), speaking MAVLink 2 to a "
            "ground station (UDP) and to the plant (Zenoh)."
        ),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--sysid", type=int, default=1, help="MAVLink system id (1–255)")
    add_vehicle_option(parser)
    parser.add_argument(
        "--gcs",
        action="append",
        metavar="URL",
        help="a ground-station link: udpout:HOST:PORT (we speak first) or udpin:HOST:PORT; "
        "repeatable, each gets the same stream and is obeyed alike "
        f"(default: {' and '.join(DEFAULT_GCS)})",
    )
    add_zenoh_arguments(parser, default_role="connect")
    parser.add_argument(
        "--state-dir",
        type=Path,
        default=Path("dolphin-fw-state"),
        help="where parameters and the mission persist",
    )
    timing = parser.add_mutually_exclusive_group()
    timing.add_argument(
        "--lockstep",
        dest="realtime",
        action="store_false",
        help="run once per sensor frame on the plant's clock (default)",
    )
    timing.add_argument(
        "--realtime",
        action="store_true",
        help="the plant steps on the wall clock without waiting; run on its newest frames, "
        "at SCHED_LOOP_HZ of their clock",
    )
    parser.set_defaults(realtime=False)
    parser.add_argument(
        "--speedup", type=float, default=1.0, help="real time: simulated seconds per wall second"
    )
    parser.add_argument(
        "--sensor-liveness",
        type=float,
        default=VehicleOptions.sensor_liveness_s,
        metavar="S",
        help="lockstep: wall seconds without a sensor frame that count as the stream lost "
        "(FS_SENSOR_TMO is then on the sensor clock)",
    )
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter at start (after the saved ones are loaded); repeatable",
    )
    parser.add_argument(
        "--signing-key",
        type=Path,
        metavar="FILE",
        help="MAVLink 2 signing key (32 bytes; `dolphin-gcs keygen FILE`): refuse every "
        "ground-station message not signed with it, sign everything sent",
    )
    parser.add_argument(
        "--policy",
        type=Path,
        metavar="FILE.npz",
        help="a learned look-ahead (MLP weight file, robodolphin_gym.export), checked at start "
        "and flown when LOS_DELTA_MODE = 2",
    )
    parser.add_argument("--stats-json", type=Path, help="write loop and frame counters on exit")
    parser.add_argument("--flight-log", type=Path, help="write one CSV row per control tick")
    parser.add_argument(
        "--allow-remote",
        action="store_true",
        help="accept endpoints off loopback (otherwise refused)",
    )
    return parser


def frame_from_args(
    args: argparse.Namespace, parser: argparse.ArgumentParser, policy_kind: str = ""
) -> tuple[Frame, ParamStore]:
    """The vehicle's frame and its parameter table, or exit 2 naming what is wrong with the
    vehicle file (nothing has started yet)."""
    vehicle = vehicle_from_args(args, parser)
    try:
        frame = Frame.from_vehicle(vehicle)
        return frame, new_param_store(frame, policy_kind)
    except ValueError as exc:  # a [parameters] entry the table refuses, an incoherent body
        parser.error(f"--vehicle {args.vehicle}: {exc}")


def parse_param_overrides(overrides: Sequence[str]) -> tuple[list[tuple[str, float]], list[str]]:
    """NAME=VALUE settings as (NAME, value) pairs, and the errors of those that are not."""
    pairs, errors = [], []
    for item in overrides:
        name, sep, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not sep or not math.isfinite(value):
            errors.append(f"--param {item!r}: expected NAME=NUMBER")
            continue
        pairs.append((name.strip().upper(), value))
    return pairs, errors


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not 1 <= args.sysid <= 255:
        parser.error("--sysid must be 1–255")
    if not (math.isfinite(args.speedup) and args.speedup > 0):
        parser.error("--speedup must be a positive number")
    if not (math.isfinite(args.sensor_liveness) and args.sensor_liveness > 0):
        parser.error("--sensor-liveness must be a positive number of seconds")
    try:
        allow = args.allow_remote
        gcs_urls = [parse_gcs_url(url, allow_remote=allow) for url in args.gcs or DEFAULT_GCS]
        endpoints = endpoints_from_args(args, "connect", args.allow_remote)
    except ValueError as exc:
        parser.error(str(exc))
    signing_key = None
    if args.signing_key is not None:
        try:
            signing_key = load_key(args.signing_key)
        except (OSError, ValueError) as exc:
            parser.error(f"--signing-key: {exc}")
    policy: MlpPolicy | None = None
    if args.policy is not None:
        try:
            policy = load_policy(args.policy)
        except PolicyFileError as exc:
            print(f"dolphin-fw: error: --policy {exc}", file=sys.stderr)
            return 2
    for endpoint in endpoints.listen + endpoints.connect:
        if not is_loopback(endpoint):
            print(f"dolphin-fw: warning: Zenoh endpoint {endpoint} is off loopback", flush=True)

    frame, params = frame_from_args(args, parser, policy.kind if policy is not None else "")
    args.state_dir.mkdir(parents=True, exist_ok=True)
    keys = VehicleKeys(args.sysid)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())

    overrides, errors = parse_param_overrides(args.param)
    try:
        gcs = UdpLinks(gcs_urls)
    except OSError as exc:
        print(f"dolphin-fw: error: --gcs: {exc}", file=sys.stderr)
        return 2
    storage = WriterThread()  # saves off the loop's thread, acknowledged once on disk
    zlink = FrameLink(endpoints, [keys.servo], [keys.sensors])
    vehicle = Vehicle(
        VehicleOptions(
            sysid=args.sysid,
            state_dir=args.state_dir,
            flight_log=args.flight_log,
            signing_key=signing_key,
            # after the saved parameters, so that a launcher's settings win
            param_overrides=tuple(overrides),
            sensor_liveness_s=args.sensor_liveness,
            signing_timestamp=timestamp_from_unix(time.time()),
        ),
        send_gcs=gcs.send,
        send_servo=lambda payload: zlink.send(keys.servo, payload),
        recv_gcs=lambda: gcs.recv_all(GCS_DATAGRAMS_PER_PASS),
        params=params,
        trust_gcs_sender=gcs.trust_last_sender,
        storage=storage,
        frame=frame,
        policy=policy,
    )
    errors += [f"--param {error}" for error in vehicle.override_errors]
    if errors:
        for error in errors:
            print(f"dolphin-fw: {error}", file=sys.stderr)
        vehicle.close()
        zlink.close()
        gcs.close()
        return 2
    mode = f"real time ×{args.speedup:g}" if args.realtime else "lockstep"
    signed = ", signed" if signing_key is not None else ""
    print(
        f"dolphin-fw: sysid {args.sysid}, {mode}; ground stations "
        f"{', '.join(args.gcs or DEFAULT_GCS)}{signed}; "
        f"Zenoh {', '.join(endpoints.connect + endpoints.listen)}; state {args.state_dir}",
        flush=True,
    )
    inputs = InputWait(zlink, gcs, storage)
    loop_cpu_s = time.process_time()  # the CPU of every thread of the process, from here
    loop_main_cpu_s = time.thread_time()  # and of this, the main thread alone
    try:
        if args.realtime:
            run_realtime(vehicle, zlink, stop, args.speedup, inputs)
        else:
            run_lockstep(vehicle, zlink, stop, inputs)
        if vehicle.period_error:
            print(f"dolphin-fw: error: {vehicle.period_error}", file=sys.stderr, flush=True)
        if vehicle.pace_warnings:
            loop = vehicle.control.report()
            print(
                f"dolphin-fw: warning: real time ×{args.speedup:g} not kept: "
                f"{loop.long_loops} of {loop.loops} control periods ran long (the machine is "
                "too busy for this speed-up: lower --speedup, or run in lockstep)",
                file=sys.stderr,
                flush=True,
            )
    finally:
        inputs.close()
        stats = vehicle.stats()
        stats["zenoh"] = zlink.counters()  # "overflowed": sensor payloads the ring dropped
        stats["gcs_link"] = {"received": gcs.received, "sent": gcs.sent, "errors": gcs.send_errors}
        stats["loop_cpu_s"] = time.process_time() - loop_cpu_s  # after start-up [s]
        stats["loop_main_cpu_s"] = time.thread_time() - loop_main_cpu_s  # (Zenoh's: not)
        stats["gcs_links"] = gcs.counters()
        stats["pace_warnings"] = vehicle.pace_warnings  # real time: windows not kept
        if args.stats_json is not None:
            args.stats_json.write_text(json.dumps(stats, indent=1, default=float))
        vehicle.close()
        zlink.close()
        gcs.close()
    print(f"dolphin-fw: stopped; frames {stats['frames']}", flush=True)
    return 2 if vehicle.period_error else 0


def drain_sensors(
    zlink: FrameLink, handle: Callable[[bytes], None], budget_s: float = SENSOR_INPUT_BUDGET_S
) -> None:
    """Hand the waiting sensor payloads to ``handle``, for at most ``budget_s`` of wall time
    (at least one payload)."""
    deadline = time.monotonic() + budget_s
    while (item := zlink.recv_nowait()) is not None:
        handle(item[1])
        if time.monotonic() >= deadline:
            return


def next_deadline(deadline: float, period: float, now: float) -> float:
    """The next period boundary after ``now``: a late loop does not try to catch up a
    backlog (it would only run several loops back to back)."""
    deadline += period
    return deadline if deadline > now else now + period


class InputWait:
    """Sleep until a deadline or until input arrives, whichever is first: a sensor frame
    over Zenoh or a datagram from the ground station (one ``select`` on both, as an MCU's
    main loop sleeps until its next timer or receive interrupt)."""

    def __init__(self, zlink: FrameLink, gcs: UdpLinks, storage: WriterThread) -> None:
        self._zlink = zlink
        self._gcs_fds = gcs.filenos()
        self._storage_fd = storage.wakeup_fd()  # a save finished: its ACK is due
        # select(2), not epoll: epoll's timeout is in whole milliseconds (Python rounds it
        # up), which would make every timed wake-up of a 20 ms loop up to 1 ms late.
        self._selector = selectors.SelectSelector()
        self._selector.register(zlink.wakeup_fd(), selectors.EVENT_READ)
        for fd in self._gcs_fds:
            self._selector.register(fd, selectors.EVENT_READ)
        self._selector.register(self._storage_fd, selectors.EVENT_READ)

    def wait(self, timeout_s: float) -> bool:
        """Return after at most ``timeout_s`` [s], at once if frames are waiting; True when
        the ground station has sent something (or a save it waits for has finished). Drain
        the frames afterwards."""
        self._zlink.clear_wakeup()
        if len(self._zlink.queue):
            return False
        events = self._selector.select(max(0.0, timeout_s))
        return any(key.fd in self._gcs_fds or key.fd == self._storage_fd for key, _ in events)

    def close(self) -> None:
        self._selector.close()


def run_lockstep(
    vehicle: Vehicle, zlink: FrameLink, stop: threading.Event, inputs: InputWait
) -> None:
    period = 1.0 / LINK_HZ
    next_link = time.monotonic()
    while not stop.is_set() and not vehicle.period_error:
        gcs_waiting = inputs.wait(next_link - time.monotonic())
        drain_sensors(zlink, vehicle.on_sensor_payload)
        now = time.monotonic()
        if gcs_waiting:
            vehicle.service_gcs_input(now)
        if now >= next_link:
            vehicle.service_link(now)
            next_link = next_deadline(next_link, period, now)


def run_realtime(
    vehicle: Vehicle, zlink: FrameLink, stop: threading.Event, speedup: float, inputs: InputWait
) -> None:
    """The control loop paced by the sensor frames and run on their clock, as an autopilot's
    main loop waits for its IMU sample and ArduPilot's SITL takes its clock from the
    simulator's packets: a frame that is due (``Vehicle.realtime_tick_due``) is ticked as
    soon as it arrives, with the newest frame when several wait (the firmware was late: the
    older ones are counted skipped). A wall-clock timer of the firmware's own would tick at
    its own phase — up to a period after the frame, a period of the vehicle's time at any
    speed-up — and integrate time the plant may not have simulated (docs/reliability.md,
    issue 28 item 3). Frames that stop coming (the stream stalls or is lost) do not stop the
    loop: after ``STALL_PERIODS`` loop periods of wall clock without a due frame it ticks
    on the last one, no time passing on the vehicle, so that the failsafes still answer."""
    period = 1.0 / vehicle.loop_hz / speedup  # SCHED_LOOP_HZ, read once at start [wall s]
    link_period = 1.0 / LINK_HZ
    start = next_link = time.monotonic()
    stall_at = start + STALL_PERIODS * period
    while not stop.is_set():
        gcs_waiting = inputs.wait(min(stall_at, next_link) - time.monotonic())
        drain_sensors(zlink, vehicle.on_sensor_payload_realtime)
        now = time.monotonic()
        if vehicle.realtime_tick_due() or now >= stall_at:
            vehicle.tick_realtime(round((now - start) * speedup * 1e6))
            stall_at = now + STALL_PERIODS * period
        if gcs_waiting:
            vehicle.service_gcs_input(now)
        if now >= next_link:
            vehicle.service_link(now)
            vehicle.check_realtime_pace(now, speedup)
            next_link = next_deadline(next_link, link_period, now)


if __name__ == "__main__":
    sys.exit(main())
