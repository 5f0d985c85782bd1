"""Bookkeeping of the sensor stream: every frame is classified, none silently absorbed."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from firmware_py.messages import ServoFrame

RESET_BACKWARDS_US = 1_000_000  # a clock that jumps back this far is a restarted plant


class FrameKind(Enum):
    NEW = "new"  # the next frame: tick and answer
    DUPLICATE = "duplicate"  # the frame just answered, sent again: answer again, no tick
    OUT_OF_ORDER = "out_of_order"  # older than the last frame: dropped, no answer
    RESET = "reset"  # the clock went far back or to zero: the plant restarted


@dataclass
class FrameCounters:
    frames: int = 0  # sensor frames received
    ticks: int = 0  # frames that ran the control tick
    duplicates: int = 0
    out_of_order: int = 0
    resets: int = 0
    missed: int = 0  # frames the sensor clock skipped (gaps longer than one period)
    bad_packets: int = 0  # undecodable bytes on the sensor key
    other_system: int = 0  # packets of another system id on the sensor key: ignored
    stale_ticks: int = 0  # real time: ticks that had no new frame and reused the last
    skipped: int = 0  # real time: frames overtaken by a newer one before a tick used them


class FrameTracker:
    def __init__(self, period_us: int) -> None:
        self.period_us = period_us
        self.counters = FrameCounters()
        self.last_time_usec: int | None = None
        self.last_answer: ServoFrame | None = None

    def classify(self, time_usec: int) -> FrameKind:
        c = self.counters
        c.frames += 1
        last = self.last_time_usec
        if last is None:
            kind = FrameKind.NEW
        elif time_usec == last:
            c.duplicates += 1
            return FrameKind.DUPLICATE
        elif time_usec < last:
            if time_usec == 0 or last - time_usec >= RESET_BACKWARDS_US:
                c.resets += 1
                kind = FrameKind.RESET
            else:
                c.out_of_order += 1
                return FrameKind.OUT_OF_ORDER
        else:
            gap = time_usec - last
            if gap > self.period_us * 3 // 2:
                c.missed += round(gap / self.period_us) - 1
            kind = FrameKind.NEW
        self.last_time_usec = time_usec
        return kind

    @property
    def dropped(self) -> int:
        return self.counters.missed + self.counters.out_of_order
