"""The plant's lockstep and real-time loops (sitl_plant/process.py) against a scripted
firmware on a simulated wall clock (issue 14, items 6–8 and 13): resend, duplicate, late
answer, the 32-bit wrap of SERVO_OUTPUT_RAW.time_usec, out-of-order answers, peer death.

The fake firmware answers every copy of a sensor frame it receives, as dolphin-fw does (a
duplicate is answered again), after a delay its rule gives; nothing here sleeps."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from sitl_plant.hil import UINT32_WRAP, HilEncoder
from sitl_plant.plant import Plant, PlantState
from sitl_plant.process import PlantRunner, RunOptions, RunReport

PERIOD_US = 20_000
WALL_LIMIT_S = 5_000.0  # a loop still waiting after this much fake wall clock has hung

# rule(frame time [µs], copy number of that frame (0 = first)) → answers to send, each
# (delay after receipt [s], the frame time it names); [] loses the copy
Rule = Callable[[int, int], list[tuple[float, int]]]


def prompt(t_us: int, copy: int) -> list[tuple[float, int]]:
    return [(0.001, t_us)]


def pulse_for(t_us: int) -> int:
    """The pulse [µs] on channel 1 that names the frame answered (to see what was applied)."""
    return 1100 + (t_us // PERIOD_US) % 800


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class ScriptedFirmware:
    """The plant's ``Link``: what the plant sends is the firmware's input, ``recv`` its
    answers, delivered at their time on the fake clock."""

    def __init__(self, clock: FakeClock, rule: Rule = prompt) -> None:
        self.clock = clock
        self.rule = rule
        self.rx: Any = mavlink.MAVLink(None)
        self.tx: Any = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.copies: dict[int, int] = {}
        self.pending: list[tuple[float, int, bytes]] = []  # (deliver at, order, payload)
        self.sent = 0

    def send(self, key: str, payload: bytes) -> None:
        if not key.endswith("sensors"):
            return
        for msg in self.rx.parse_buffer(payload) or []:
            if msg.get_type() != "HIL_SENSOR":
                continue
            t_us = int(msg.time_usec)
            copy = self.copies.get(t_us, 0)
            self.copies[t_us] = copy + 1
            for delay, stamp in self.rule(t_us, copy):
                self.sent += 1
                # in the order received, as one thread answers them
                at = max([self.clock.t + delay] + [p[0] for p in self.pending])
                self.pending.append((at, self.sent, self.answer(stamp)))

    def answer(self, t_us: int) -> bytes:
        pwm = [pulse_for(t_us)] + [1500] * 8
        msg = self.tx.servo_output_raw_encode(t_us % UINT32_WRAP, 0, *pwm[:8], pwm[8])
        return bytes(msg.pack(self.tx))

    def recv(self, timeout_s: float) -> tuple[str, bytes] | None:
        if self.clock.t > WALL_LIMIT_S:
            raise AssertionError("the loop waited without end")
        end = self.clock.t + max(0.0, timeout_s)
        if self.pending and self.pending[0][0] <= end:
            at, _, payload = self.pending.pop(0)
            self.clock.t = max(self.clock.t, at)
            return "robodolphin/1/fw/servo", payload
        self.clock.t = end
        return None


class RecordingRunner(PlantRunner):
    """Records the pulse on channel 1 of every step (the frame whose answer was applied)."""

    applied: list[int]

    def _step(self, pwm: np.ndarray) -> None:
        self.applied.append(int(pwm[0]))
        super()._step(pwm)


def run(
    rule: Rule = prompt,
    duration_s: float = 1.0,
    realtime: bool = False,
    start_usec: int = 0,
    paused: threading.Event | None = None,
    **options: Any,
) -> tuple[RunReport, RecordingRunner]:
    clock = FakeClock()
    start = PlantState.initial()
    if start_usec:
        start = PlantState(start_usec, start.eta, start.nu, start.theta_rad)
    runner = RecordingRunner(
        Plant(initial=start), ScriptedFirmware(clock, rule), "robodolphin/1/plant/sensors",
        "robodolphin/1/plant/truth", HilEncoder(1),
        RunOptions(duration_s=duration_s, **options),  # from the clock's start
        clock=clock, paused=paused,
    )  # fmt: skip
    runner.applied = []
    report = runner.run_realtime() if realtime else runner.run_lockstep()
    return report, runner


# -- lockstep -------------------------------------------------------------------------------
def test_lockstep_applies_each_frames_own_answer_and_counts_nothing_lost() -> None:
    report, runner = run()
    c = report.counters
    assert report.steps == 50 and c.answers == 50 and report.error == ""
    assert c.resends == c.answers_late == c.dropped == 0
    assert runner.applied == [pulse_for(k * PERIOD_US) for k in range(50)]


def test_a_lost_frame_is_resent_and_counted_dropped() -> None:
    def lose_once(t_us: int, copy: int) -> list[tuple[float, int]]:
        return [] if t_us == 500_000 and copy == 0 else prompt(t_us, copy)

    report, runner = run(lose_once)
    c = report.counters
    assert c.resends == 1 and c.dropped == 1 and c.answers_late == 0
    assert runner.applied == run()[1].applied  # the same run, only later


def test_a_paused_firmware_answers_the_resend_as_a_duplicate_counted_late_not_dropped() -> None:
    # Item 7: a firmware pause longer than resend_s made the plant resend; the firmware
    # answered both copies, and the resend was counted as a dropped frame.
    def pause(t_us: int, copy: int) -> list[tuple[float, int]]:
        return [(0.5, t_us)] if t_us == 500_000 and copy == 0 else prompt(t_us, copy)

    report, runner = run(pause)
    c = report.counters
    assert c.resends >= 1 and c.answers_late == c.resends
    assert c.dropped == 0
    assert runner.applied == run()[1].applied


def test_resend_interval_is_an_option() -> None:
    def pause(t_us: int, copy: int) -> list[tuple[float, int]]:
        return [(0.5, t_us)] if t_us == 500_000 and copy == 0 else prompt(t_us, copy)

    report, _ = run(pause, resend_s=1.0)
    assert report.counters.resends == 0 and report.counters.answers_late == 0


def test_answers_naming_an_older_or_a_future_frame_are_counted_not_applied() -> None:
    def odd(t_us: int, copy: int) -> list[tuple[float, int]]:
        if t_us == 300_000:  # an old answer and one for a frame not yet sent come first
            return [(0.001, t_us - 2 * PERIOD_US), (0.002, t_us + PERIOD_US), (0.003, t_us)]
        return prompt(t_us, copy)

    report, runner = run(odd)
    c = report.counters
    assert c.answers_late == 1 and c.answers_unexpected == 1 and c.dropped == 0
    assert runner.applied == run()[1].applied


def test_lockstep_across_the_32_bit_wrap_of_the_answer_stamp() -> None:
    start = UINT32_WRAP - 500_000 - UINT32_WRAP % PERIOD_US  # 0.5 s before the wrap
    report, runner = run(duration_s=1.0, start_usec=start)
    assert report.steps == 50 and report.counters.answers == 50 and report.counters.dropped == 0
    assert runner.applied == [pulse_for(start + k * PERIOD_US) for k in range(50)]


@pytest.mark.parametrize("realtime", [False, True])
def test_rtf_is_the_simulated_time_run_per_wall_second_wherever_the_clock_starts(
    realtime: bool,
) -> None:
    # Issue 28 item 6d: with --clock-start the reported rtf divided the absolute clock
    # (here 1000 s) by the wall time, ×1000 too fast.
    start = 1_000_000_000  # the clock starts at 1000 s
    late, _ = run(duration_s=1.0, realtime=realtime, start_usec=start)
    assert late.clock_start_s == 1000.0 and late.sim_s == pytest.approx(1001.0)
    assert late.elapsed_s == pytest.approx(1.0)
    assert late.rtf == pytest.approx(late.elapsed_s / late.wall_s)
    assert late.rtf == pytest.approx(run(duration_s=1.0, realtime=realtime)[0].rtf)


def test_a_firmware_that_dies_mid_run_ends_it_with_a_peer_timeout() -> None:
    def dies(t_us: int, copy: int) -> list[tuple[float, int]]:
        return [] if t_us >= 400_000 else prompt(t_us, copy)

    report, _ = run(dies, peer_timeout_s=10.0)
    assert report.steps == 20 and "did not answer" in report.error


def test_a_firmware_that_never_answers_ends_the_run_after_the_start_up_timeout() -> None:
    # Item 8: before the first answer the plant used to wait for ever.
    report, _ = run(lambda t_us, copy: [], startup_timeout_s=30.0)
    assert report.steps == 0 and "start" in report.error
    assert report.wall_s == pytest.approx(30.0, abs=0.5)


def test_a_hold_never_released_ends_the_run_after_the_start_up_timeout() -> None:
    # Item 8: a launcher that died before releasing the hold left the plant waiting.
    paused = threading.Event()
    paused.set()
    report, _ = run(paused=paused, startup_timeout_s=30.0)
    assert report.steps == 0 and "released" in report.error


# -- real time ------------------------------------------------------------------------------
def test_realtime_applies_the_latest_answer_and_counts_late_ones() -> None:
    def slow_then_overtaken(t_us: int, copy: int) -> list[tuple[float, int]]:
        if t_us == 300_000:
            return [(0.035, t_us)]  # arrives after the answer to the next frame: too old
        return prompt(t_us, copy)

    # the plain wall clock (--answer-wait-ms 0); with the wait, below, the step waits
    report, runner = run(slow_then_overtaken, realtime=True, answer_wait_s=0.0)
    c = report.counters
    assert c.answers_late == 1 and c.answers_stale == 0 and c.missed == 1 and c.dropped == 1
    assert pulse_for(300_000) not in runner.applied


def test_realtime_keeps_applying_answers_across_the_32_bit_wrap() -> None:
    # Item 6: stamps compared with a plain ">" froze the servos after 71.6 simulated
    # minutes: every answer after the wrap looked older than the last one applied.
    start = UINT32_WRAP - 500_000 - UINT32_WRAP % PERIOD_US
    report, runner = run(duration_s=1.0, realtime=True, start_usec=start)
    c = report.counters
    assert c.missed == 0 and c.answers_late == c.answers_stale == c.answers_unexpected == 0
    after_wrap = [p for k, p in enumerate(runner.applied) if start + k * PERIOD_US > UINT32_WRAP]
    assert len(after_wrap) > 20 and len(set(after_wrap)) == len(after_wrap)


def test_realtime_counts_the_steps_before_the_firmwares_first_answer_as_start_up() -> None:
    # Issue 18: a firmware still starting up (imports, Zenoh) when the plant's real-time
    # clock started cost the first second or two of steps, counted neither answered nor
    # missed; now they are counted as what they are.
    def silent_for_a_while(t_us: int, copy: int) -> list[tuple[float, int]]:
        return [] if t_us < 500_000 else prompt(t_us, copy)

    report, _ = run(silent_for_a_while, duration_s=1.0, realtime=True)
    c = report.counters
    assert report.steps == 50 and c.startup_steps == 25
    assert c.answers == 25 and c.missed == c.answers_late == c.answers_stale == 0
    assert report.kept_up and report.pace == pytest.approx(1.0, rel=0.01)


# -- real time: waiting for a late answer (issue 28, item 3) -------------------------------
def late_at(*frames_us: int, delay_s: float = 0.065) -> Rule:
    """Prompt answers, but those to ``frames_us`` come ``delay_s`` after receipt (more than
    three 20 ms periods); the firmware answers in order, so the next frame's waits too."""

    def rule(t_us: int, copy: int) -> list[tuple[float, int]]:
        return [(delay_s, t_us)] if t_us in frames_us else prompt(t_us, copy)

    return rule


def test_realtime_waits_for_a_late_answer_and_applies_it_to_its_own_frame() -> None:
    # Issue 28, item 3: on a busy machine the plant stepped on with answers frames old, and
    # the delay destabilised the steering loop. The frame at 300 ms is answered at 365 ms
    # of wall: its step (the period ends at 320 ms) waits 45 ms for it and steps with it;
    # the pace slips by the wait and does not catch up (no overrun), and every step has
    # its own frame's answer, as in lockstep.
    report, runner = run(late_at(300_000), realtime=True, answer_wait_s=0.25)
    assert report.answer_waits == 1 and report.answer_waits_expired == 0
    assert report.answer_wait_s == pytest.approx(0.045, abs=1e-9)
    assert runner.applied == [pulse_for(k * PERIOD_US) for k in range(50)]
    c = report.counters
    assert c.answers == 50 and c.missed == c.answers_late == c.answers_stale == 0
    assert report.overruns == 0 and report.wall_s == pytest.approx(1.045, abs=1e-9)
    assert report.kept_up  # 1.0 s in 1.045 s


def test_realtime_steps_on_after_one_wait_for_a_silent_firmware_and_waits_again_once_back() -> None:
    # A firmware paused or killed must still be seen stalled (the vehicle coasts, the
    # failsafes on the firmware's side answer): the plant waits once, until the firmware
    # has been silent 250 ms of wall, and then steps on the wall clock, every step missed;
    # once it answers again, a late answer is waited for again.
    def silent_from_400_to_1000_ms(t_us: int, copy: int) -> list[tuple[float, int]]:
        if 400_000 <= t_us < 1_000_000:
            return []
        return late_at(1_400_000)(t_us, copy)

    report, runner = run(silent_from_400_to_1000_ms, duration_s=2.0, realtime=True)
    assert report.steps == 100 and report.error == ""
    assert report.answer_waits == 2 and report.answer_waits_expired == 1
    # from the end of 400 ms's period (420 ms) to 250 ms after the last answer (380 ms's,
    # at 381 ms), then 45 ms for 1400 ms's
    assert report.answer_wait_max_s == pytest.approx(0.211, abs=1e-9)
    assert report.answer_wait_s == pytest.approx(0.211 + 0.045, abs=1e-9)
    assert report.counters.missed == 30  # 400…980 ms
    assert runner.applied[20:50] == [pulse_for(380_000)] * 30  # held while silent
    assert runner.applied[50:] == [pulse_for(k * PERIOD_US) for k in range(50, 100)]
    assert report.wall_s == pytest.approx(2.0 + 0.211 + 0.045, abs=1e-9)


def test_realtime_answer_wait_0_is_the_plain_wall_clock() -> None:
    # --answer-wait-ms 0: the loop of before, never waiting (this run's steps, counters and
    # wall clock are the ones the loop before issue 28 item 3 gave). The late answer to
    # 300 ms holds back those after it (the firmware answers in order): 300, 320 and 340 ms
    # step with 280 ms's answer, up to three frames old, and 300 ms's is never applied.
    report, runner = run(late_at(300_000), realtime=True, answer_wait_s=0.0)
    assert report.answer_waits == 0 and report.answer_wait_s == 0.0
    assert runner.applied[15:19] == [pulse_for(280_000)] * 3 + [pulse_for(360_000)]
    assert pulse_for(300_000) not in runner.applied
    c = report.counters
    assert c.missed == 3 and c.answers_late == 3 and c.answers == 47
    assert report.wall_s == pytest.approx(1.0, abs=1e-9) and report.overruns == 0
