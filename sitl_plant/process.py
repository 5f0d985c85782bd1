"""dolphin-plant as a process: the plant stepped against a firmware over Zenoh.

Lockstep (default): publish the sensor frame for time t, wait until the firmware's
SERVO_OUTPUT_RAW stamped t arrives, step the physics one control period with those pulses,
repeat. The plant owns the clock, so runs are deterministic and as fast as the two
processes allow. A frame that goes unanswered is sent again every ``resend_s`` of wall
clock (before the firmware's first answer that is normal start-up). The firmware answers
every copy it receives, so a resend is a *dropped* frame only if one of its copies is never
answered; a firmware that was merely slow answers the resend too, and that duplicate
answer is counted late. A firmware that stays silent for ``peer_timeout_s`` ends the run
with a clear error instead of a silent hang, and so does one that never answers within
``startup_timeout_s`` of start, or a hold at t = 0 never released in that time (a launcher
that died).

Answers are stamped with the frame time modulo 2³² µs (SERVO_OUTPUT_RAW.time_usec is
uint32): every comparison goes through ``hil.answered_time_usec``, which holds across the
wrap every 71.6 simulated minutes.

Real time (``--realtime``): the plant steps on the wall clock (period / speed-up) with the
latest answer it has (latest-sample semantics), and counts answers that came late or not at
all. The servo path's latency is bounded (``answer_wait_s``): when a period ends and the
plant holds no answer to its frame, it keeps receiving until that answer comes or the
firmware has been silent for ``answer_wait_s`` of wall clock, and the pace slips
instead of the vehicle flying on stale commands (as Gazebo's ArduPilot plugin and PX4's
SITL keep the physics in step with the controller and let the real-time factor fall). A
firmware silent for longer (paused, killed) gets no wait: the plant steps on the wall
clock as before. ``answer_wait_s = 0`` is the plain wall clock, never waiting.

Everything the run saw is counted in ``FrameCounters`` and written as JSON on exit. The
command line that runs these loops as `dolphin-plant run` is sitl_plant/run_command.py.
"""

from __future__ import annotations

import csv
import json
import math
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np

from sitl_plant.hil import HilEncoder, ServoDecoder, answered_time_usec, answers_frame
from sitl_plant.plant import Plant
from sitl_plant.plant import step as plant_step
from sitl_plant.state import TruthState


class Link(Protocol):
    def send(self, key: str, payload: bytes) -> None: ...

    def recv(self, timeout_s: float) -> tuple[str, bytes] | None: ...


class PeerTimeout(RuntimeError):
    """The firmware stopped answering in lockstep (or never started, or the hold at t = 0
    was never released)."""


COPIES_TRACKED = 16  # lockstep: recent frames whose copies and answers are counted


# Real time: a run whose pace stays below this fraction of the asked speed-up did not keep
# up (the machine is too busy for it); the plant says so on exit and in its stats.
KEPT_UP_FRACTION = 0.9

# Real time: how long the plant waits for a late answer, from the firmware's last one [s of
# wall clock]. It covers a loaded machine's late answers (at x4 under load 5-10 their age
# reached 236 ms of vehicle time, 59 ms of wall, before the plant waited; docs/reliability.md,
# issue 28 item 3) and stays far below FS_SENSOR_TMO (2 s of wall), the firmware's
# stream-lost failsafe, which a plant waiting for an answer that never comes must not trip.
ANSWER_WAIT_S = 0.25


@dataclass
class FrameCounters:
    frames_sent: int = 0  # sensor frames published, resends included
    resends: int = 0  # frames published again because no answer came (after start-up)
    copies_lost: int = 0  # lockstep: copies (first sends and resends) never answered
    startup_resends: int = 0  # the same before the firmware's first answer
    answers: int = 0  # answers to the frame being stepped, applied
    answers_late: int = 0  # answers to an older frame (lockstep: a duplicate; real time:
    # a frame before, still applied when nothing newer has come — frames of latency)
    answers_repeated: int = 0  # real time: the frame applied already, answered again (the
    # firmware's timer ticked twice before the next frame reached it)
    answers_stale: int = 0  # real time: answers older than the one applied already, not
    # applied (the firmware answers in order, so none unless stamps are misread)
    answers_unexpected: int = 0  # answers naming a frame not yet sent
    answers_while_paused: int = 0  # answers to the first frame while held at t = 0
    missed: int = 0  # real time: steps with no answer newer than the last one applied
    startup_steps: int = 0  # real time: steps before the firmware's first answer
    bad_packets: int = 0  # undecodable bytes on the servo key
    other_system: int = 0  # answers from another system id: ignored
    link_overflowed: int = 0  # answers the receive queue dropped (the loop fell behind)

    @property
    def dropped(self) -> int:
        """Frames lost on the way after start-up: in lockstep the copies never answered (a
        resend answered as a duplicate is late, not lost), in real time the misses."""
        return self.copies_lost + self.missed


@dataclass
class RunReport:
    mode: str
    sim_s: float  # the simulation clock at the end (from --clock-start, not from 0)
    wall_s: float
    rtf: float  # simulated seconds elapsed since the clock's start per wall second
    steps: int
    wall_contacts: int
    counters: FrameCounters
    step_us_p50: float
    step_us_p99: float
    step_us_mean: float = math.nan  # the physics step alone
    # lockstep, from the release at t = 0 to the end: the wall time of the stepping and
    # the part of it spent waiting for the firmware's answers (time split of a step)
    stepping_wall_s: float = math.nan
    waiting_s: float = math.nan
    stepping_cpu_s: float = math.nan  # CPU of all the process's threads over that time [s]
    stepping_main_cpu_s: float = math.nan  # of its main thread alone (the rest: Zenoh's) [s]
    period_us_p99: float = math.nan  # real time: wall period between steps
    overruns: int = 0  # real time: steps that started more than a period late
    # real time: simulated seconds per wall second from the firmware's first answer on
    # (``rtf`` counts from the process's clock start), and whether it held the speed-up
    pace: float = math.nan
    kept_up: bool = True
    # real time: steps that waited past their period for the answer to their frame
    # (``answer_wait_s``), those whose wait ran out, and the wall time waited
    answer_waits: int = 0
    answer_waits_expired: int = 0
    answer_wait_s: float = 0.0
    answer_wait_max_s: float = 0.0
    error: str = ""
    final_truth: dict[str, float] = field(default_factory=dict)
    clock_start_s: float = 0.0  # where the simulation clock started (--clock-start)

    @property
    def elapsed_s(self) -> float:
        """Simulated time run: the clock's end less its start."""
        return self.sim_s - self.clock_start_s

    def to_json(self) -> str:
        body = asdict(self)
        body["frames_dropped"] = self.counters.dropped
        return json.dumps(body, indent=1, default=float)


class RecentSamples:
    """The last ``capacity`` samples of a duration, for percentiles; memory stays flat."""

    def __init__(self, capacity: int = 1 << 16) -> None:
        self._values = np.full(capacity, math.nan)
        self._n = 0

    def add(self, value: float) -> None:
        self._values[self._n % len(self._values)] = value
        self._n += 1

    def percentile(self, q: float) -> float:
        if self._n == 0:
            return math.nan
        return float(np.percentile(self._values[: min(self._n, len(self._values))], q))


class TruthLog:
    """Full-precision ground truth, one CSV row per control period."""

    HEADER = (
        "time_usec", "x_m", "y_m", "psi_rad", "u_mps", "v_mps", "r_radps", "wall_contacts",
        "depth_m",  # at the pressure port (Plant.depth); 0 for the planar models
    )  # fmt: skip

    def __init__(self, path: Path | None) -> None:
        self._file: IO[str] | None = None
        self._writer: Any = None
        if path is not None:
            self._file = open(path, "w", newline="")  # noqa: SIM115 - closed by close()
            self._writer = csv.writer(self._file)
            self._writer.writerow(self.HEADER)

    def write(self, t: TruthState, depth_m: float = 0.0) -> None:
        if self._writer is not None:
            self._writer.writerow(
                (t.time_usec, repr(t.x_m), repr(t.y_m), repr(t.psi_rad), repr(t.u_mps),
                 repr(t.v_mps), repr(t.r_radps), t.wall_contacts, repr(depth_m))
            )  # fmt: skip

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def read_truth_log(path: Path) -> np.ndarray:
    """Rows of (time_usec, x, y, psi, u, v, r, wall_contacts, depth) as float64."""
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@dataclass(frozen=True)
class RunOptions:
    duration_s: float = 0.0  # stop after this much simulated time (from the clock's start,
    # see --clock-start); 0 = until stopped
    resend_s: float = 0.2  # lockstep: wall time before an unanswered frame is sent again
    peer_timeout_s: float = 10.0  # lockstep: wall time of silence that ends the run
    startup_timeout_s: float = 60.0  # lockstep: wall time allowed for the first answer, and
    # for the hold at t = 0 (--start-paused) to be released
    speedup: float = 1.0  # real time: simulated seconds per wall second
    truth_every: int = 1  # publish HIL_STATE_QUATERNION every n-th step
    # real time: past a period's end, wait for the answer to the frame while the firmware
    # has been silent less than this [s of wall]; 0 = never wait (the plain wall clock, the
    # behaviour before issue 28 item 3)
    answer_wait_s: float = ANSWER_WAIT_S


@dataclass
class Waits:
    """Real time: the waits for late answers (``_wait_for_answer``)."""

    count: int = 0
    expired: int = 0  # the firmware stayed silent for the bound
    total_s: float = 0.0
    max_s: float = 0.0


@dataclass
class HeldAnswer:
    """Real time: the answer the plant steps with."""

    pwm: np.ndarray
    frame_usec: int = -1  # the frame it answers (unwrapped); -1 before the first answer
    came_s: float = -math.inf  # wall clock when it came


class PlantRunner:
    def __init__(
        self,
        plant: Plant,
        link: Link,
        sensors_key: str,
        truth_key: str,
        encoder: HilEncoder,
        options: RunOptions,
        truth_log: TruthLog | None = None,
        stop: Callable[[], bool] = lambda: False,
        clock: Callable[[], float] = time.monotonic,
        paused: threading.Event | None = None,
    ) -> None:
        self.plant = plant
        self.link = link
        self.keys = (sensors_key, truth_key)
        self.encoder = encoder
        # the vehicle we simulate, its servos on their channels
        self.decoder = ServoDecoder(encoder.mav.srcSystem, plant.config.servo.channels)
        self.options = options
        self.truth_log = truth_log if truth_log is not None else TruthLog(None)
        self.stop = stop
        self.clock = clock
        self.paused = paused  # lockstep: while set, hold at the first frame (t = 0)
        self.counters = FrameCounters()
        self._start_s = plant.state.t_s  # where the clock starts (--clock-start)
        self._step_us = RecentSamples()
        self._step_s_total = 0.0
        self._waiting_s = 0.0  # lockstep: in recv for an answer, after the release
        self._started = False  # the firmware has answered at least once
        # lockstep, after start-up: frame time → [copies sent, answers received]
        self._copies: dict[int, list[int]] = {}

    # -- shared pieces --------------------------------------------------------------------
    def _publish(self, payload: bytes, step: int) -> None:
        truth, depth = self.plant.truth(), self.plant.depth()
        self.truth_log.write(truth, depth.depth_m)
        self.link.send(self.keys[0], payload)
        self.counters.frames_sent += 1
        if step % self.options.truth_every == 0:
            self.link.send(self.keys[1], self.encoder.truth(truth, depth))

    def _sent_copy(self, frame_usec: int) -> None:
        """Lockstep: one more copy of ``frame_usec`` is out; frames that leave the window
        count the copies that were never answered."""
        if not self._started:
            return
        copies = self._copies.setdefault(frame_usec, [0, 0])
        copies[0] += 1
        while len(self._copies) > COPIES_TRACKED:
            oldest = next(iter(self._copies))
            sent, answered = self._copies.pop(oldest)
            self.counters.copies_lost += max(0, sent - answered)

    def _count_unanswered_copies(self) -> None:
        """At the end: every frame but the newest has had all its answers (the firmware
        answers in order); the newest one's may still be on the way."""
        frames = list(self._copies)
        for frame_usec in frames[:-1]:
            sent, answered = self._copies.pop(frame_usec)
            self.counters.copies_lost += max(0, sent - answered)

    def _answered_copy(self, frame_usec: int) -> None:
        copies = self._copies.get(frame_usec)
        if copies is not None:
            copies[1] += 1

    def _answers(self, payload: bytes) -> list[Any]:
        before, other_before = self.decoder.bad_packets, self.decoder.other_system
        answers = self.decoder.decode(payload)
        self.counters.bad_packets += self.decoder.bad_packets - before
        self.counters.other_system += self.decoder.other_system - other_before
        return answers

    def _done(self) -> bool:
        duration = self.options.duration_s
        elapsed = self.plant.state.t_s - self._start_s
        return self.stop() or (duration > 0 and elapsed >= duration - 1e-9)

    def _step(self, pwm: np.ndarray) -> None:
        t0 = time.perf_counter()
        config = self.plant.config
        self.plant.state = plant_step(self.plant.state, pwm, config.control_period_s, config)
        took = time.perf_counter() - t0
        self._step_us.add(took * 1e6)
        self._step_s_total += took

    def _report(
        self, mode: str, wall_s: float, steps: int, error: str = "", **extra: Any
    ) -> RunReport:
        elapsed_s = self.plant.state.t_s - self._start_s  # not the clock: --clock-start
        truth = self.plant.truth()
        self.counters.link_overflowed = int(getattr(self.link, "overflowed", 0))
        return RunReport(
            mode=mode,
            sim_s=self.plant.state.t_s,
            clock_start_s=self._start_s,
            wall_s=wall_s,
            rtf=elapsed_s / wall_s if wall_s > 0 else math.nan,
            steps=steps,
            wall_contacts=truth.wall_contacts,
            counters=self.counters,
            step_us_p50=self._step_us.percentile(50),
            step_us_p99=self._step_us.percentile(99),
            step_us_mean=self._step_s_total / steps * 1e6 if steps else math.nan,
            error=error,
            final_truth={"x_m": truth.x_m, "y_m": truth.y_m, "psi_rad": truth.psi_rad},
            **extra,
        )

    # -- lockstep -------------------------------------------------------------------------
    def run_lockstep(self) -> RunReport:
        start = self.clock()
        released = released_cpu = released_main_cpu = math.nan
        steps = 0
        error = ""
        try:
            while not self._done():
                sample = self.plant.sample()
                payload = self.encoder.sensors(sample)
                pwm = self._exchange(payload, sample.time_usec, steps)
                if pwm is not None and steps == 0:
                    pwm = self._hold(payload, sample.time_usec, pwm)
                    released, released_cpu = self.clock(), time.process_time()
                    released_main_cpu = time.thread_time()
                if pwm is None:
                    break  # stopped while waiting
                self._step(pwm)
                steps += 1
        except PeerTimeout as exc:
            error = str(exc)
        self._count_unanswered_copies()
        end = self.clock()
        return self._report(
            "lockstep", end - start, steps, error,
            stepping_wall_s=end - released, waiting_s=self._waiting_s,
            stepping_cpu_s=time.process_time() - released_cpu,
            stepping_main_cpu_s=time.thread_time() - released_main_cpu,
        )  # fmt: skip

    def _hold(self, payload: bytes, frame_usec: int, pwm: np.ndarray) -> np.ndarray | None:
        """Start paused: keep offering the first frame (so the firmware knows the stream is
        alive) until ``paused`` is cleared, and step with the latest answer to it. Nothing
        here is a dropped frame: the clock has not started. A hold not released within
        ``startup_timeout_s`` ends the run (whoever was to release it is gone)."""
        last_sent = held_since = self.clock()
        while self.paused is not None and self.paused.is_set():
            if self.stop():
                return None
            if self.clock() - held_since > self.options.startup_timeout_s:
                raise PeerTimeout(
                    f"the hold at t = 0 was not released within "
                    f"{self.options.startup_timeout_s:g} s of wall clock: is the launcher "
                    "(dolphin-sitl) still running?"
                )
            item = self.link.recv(self.options.resend_s)
            if item is not None:
                for answer in self._answers(item[1]):
                    if answers_frame(answer.time_usec, frame_usec):
                        self.counters.answers_while_paused += 1
                        pwm = answer.pwm_us
            if self.clock() - last_sent >= self.options.resend_s:
                self.link.send(self.keys[0], payload)
                self.counters.frames_sent += 1
                self.counters.startup_resends += 1
                last_sent = self.clock()
        return pwm

    def _exchange(self, payload: bytes, frame_usec: int, step: int) -> np.ndarray | None:
        """Publish one frame and wait for its answer, resending on silence."""
        self._publish(payload, step)
        self._sent_copy(frame_usec)
        last_sent = silent_since = self.clock()
        while True:
            waited_from = self.clock()
            item = self.link.recv(self.options.resend_s)
            now = self.clock()
            if step > 0:  # the first frame waits through start-up and the hold
                self._waiting_s += now - waited_from
            if item is not None:
                for answer in self._answers(item[1]):
                    named_usec = answered_time_usec(answer.time_usec, frame_usec)
                    if named_usec == frame_usec:
                        self.counters.answers += 1
                        if not self._started:
                            self._started = True
                            self._sent_copy(frame_usec)
                        self._answered_copy(frame_usec)
                        pwm: np.ndarray = answer.pwm_us
                        return pwm
                    if named_usec < frame_usec:
                        self.counters.answers_late += 1  # e.g. the answer to a resend
                        self._answered_copy(named_usec)
                    else:
                        self.counters.answers_unexpected += 1
            if self.stop():
                return None
            if self._started and now - silent_since > self.options.peer_timeout_s:
                raise PeerTimeout(
                    f"the firmware did not answer the frame at t = {frame_usec * 1e-6:.3f} s "
                    f"for {self.options.peer_timeout_s:g} s of wall clock: is dolphin-fw running?"
                )
            if not self._started and now - silent_since > self.options.startup_timeout_s:
                raise PeerTimeout(
                    f"no answer from the firmware within {self.options.startup_timeout_s:g} s "
                    "of wall clock after start: did dolphin-fw start (same --sysid, Zenoh "
                    "endpoint)?"
                )
            if now - last_sent >= self.options.resend_s:
                self.link.send(self.keys[0], payload)
                self.counters.frames_sent += 1
                if self._started:
                    self.counters.resends += 1
                    self._sent_copy(frame_usec)
                else:
                    self.counters.startup_resends += 1
                last_sent = now
        return None

    # -- real time ------------------------------------------------------------------------
    def run_realtime(self) -> RunReport:
        """Step on the wall clock with the latest answer. Steps before the firmware's
        first answer are start-up (``startup_steps``: a firmware still importing or
        connecting), neither answered nor missed. ``pace`` in the report is the simulated
        time per wall second reached, ``kept_up`` whether it held the asked speed-up
        (``KEPT_UP_FRACTION``). The clock does not wait for the first answer: the firmware
        needs fresh frames from its first tick on, or its estimator starts on a stale one.
        After it, a period that ends with no answer to its frame waits for it
        (``_wait_for_answer``); the step after a wait starts the pace again from then, it
        does not catch up."""
        period_s = self.plant.config.control_period_s / self.options.speedup
        start = self.clock()
        next_step = start
        # 0 µs: every servo holds until the firmware speaks
        held = HeldAnswer(np.zeros(self.plant.config.n_joints))
        steps = overruns = 0
        periods = RecentSamples()
        last_start: float | None = None
        waits = Waits()
        while not self._done():
            now = self.clock()
            if now - next_step > period_s:
                overruns += 1
                next_step = now  # do not try to catch up a backlog
            if last_start is not None:
                periods.add((now - last_start) * 1e6)
            last_start = now
            sample = self.plant.sample()
            self._publish(self.encoder.sensors(sample), steps)
            next_step += period_s
            fresh = False  # an answer newer than the one applied last came this period
            while (remaining := next_step - self.clock()) > 0:
                item = self.link.recv(remaining)
                if item is not None:
                    fresh |= self._take_answers(item[1], sample.time_usec, held)
            if 0 <= held.frame_usec < sample.time_usec and self._answering(held):
                fresh |= self._wait_for_answer(sample.time_usec, held, waits)
                next_step = self.clock()  # the pace slips: no catching up after a wait
            if held.frame_usec < 0:
                self.counters.startup_steps += 1
            elif not fresh:
                self.counters.missed += 1
            self._step(held.pwm)
            steps += 1
        wall_s = self.clock() - start
        pace = (self.plant.state.t_s - self._start_s) / wall_s if wall_s > 0 else math.nan
        return self._report(
            "realtime",
            wall_s,
            steps,
            period_us_p99=periods.percentile(99),
            overruns=overruns,
            pace=pace,
            kept_up=pace >= KEPT_UP_FRACTION * self.options.speedup,
            answer_waits=waits.count,
            answer_waits_expired=waits.expired,
            answer_wait_s=waits.total_s,
            answer_wait_max_s=waits.max_s,
        )

    def _take_answers(self, payload: bytes, frame_usec: int, held: HeldAnswer) -> bool:
        """Real time: apply the newest answer in ``payload`` (the frame being stepped is
        ``frame_usec``); whether one newer than ``held`` came."""
        fresh = False
        for answer in self._answers(payload):
            stamp = answered_time_usec(answer.time_usec, frame_usec)
            if stamp > frame_usec:
                self.counters.answers_unexpected += 1
            elif stamp > held.frame_usec:
                fresh = True
                held.frame_usec, held.pwm = stamp, answer.pwm_us  # latest sample wins
                held.came_s = self.clock()
                if stamp == frame_usec:
                    self.counters.answers += 1
                else:
                    self.counters.answers_late += 1  # for a frame before
            elif stamp == held.frame_usec:
                self.counters.answers_repeated += 1  # its timer ticked again first
            else:
                self.counters.answers_stale += 1  # older than what we hold
        return fresh

    def _answering(self, held: HeldAnswer) -> bool:
        """Real time: has the firmware answered within ``answer_wait_s`` (never with 0)?"""
        return self.clock() - held.came_s < self.options.answer_wait_s and not self.stop()

    def _wait_for_answer(self, frame_usec: int, held: HeldAnswer, waits: Waits) -> bool:
        """Real time, past the period's end: the answer held is older than ``frame_usec``,
        the frame being stepped. Receive until its answer comes, or the firmware has been
        silent ``answer_wait_s`` (from its last answer, so one paused or killed costs one
        wait and then none: the plant steps on the wall clock and the stalls are detected
        as before); whether an answer newer than ``held`` came."""
        until = held.came_s + self.options.answer_wait_s
        began = self.clock()
        fresh = False
        while held.frame_usec < frame_usec and (remaining := until - self.clock()) > 0:
            item = self.link.recv(remaining)
            if item is not None:
                fresh |= self._take_answers(item[1], frame_usec, held)
        waited = self.clock() - began
        waits.count += 1
        waits.expired += held.frame_usec < frame_usec
        waits.total_s += waited
        waits.max_s = max(waits.max_s, waited)
        return fresh
