"""The paper's mission in-process with the servo answers applied late, as a real-time plant
applies them on a busy machine (issue 28, item 3; docs/reliability.md).

In real time the plant steps on the wall clock with the newest answer it holds; an answer
that comes a wall millisecond late is applied ×speed-up milliseconds of the vehicle's time
late. Here the same mission runs in-process — no transport, one clock, deterministic — with
the answer to frame k arriving d_k control periods after it, d_k constant or drawn from a
histogram (e.g. the ages a real-time run measured), and the plant applying the newest answer
arrived, as `dolphin-plant --realtime` does. Lockstep is d = 0.

    python -m bench.servo_latency --delay 2 --seed 0
    python -m bench.servo_latency --ages 0:2361,1:2589,2:1844,3:1045,4:545 --seed 0

Prints the run's ending, its tracking RMSE, the true yaw rate's share above 3 and 5 rad/s
(after the first second) and its strongest spectral line (10–60 s). ``--param NAME=VALUE``
sets a firmware parameter, as dolphin-fw's.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from firmware_py.app.main import parse_param_overrides
from sitl_plant.plant import step
from sitl_runner.inprocess import InProcessSim
from sitl_runner.run import RunResult, RunSpec, run_inprocess

Draw = Callable[[], int]


class LateServoSim(InProcessSim):
    """``InProcessSim`` whose plant applies the newest answer that has arrived, the answer to
    each frame arriving ``draw()`` control periods after the frame."""

    def __init__(self, draw: Draw, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.draw = draw
        self.frame_index = -1
        self.in_flight: list[tuple[int, int, np.ndarray]] = []  # (arrives, frame, pwm)
        self.applied: tuple[int, np.ndarray] | None = None  # (frame, pwm)
        self.yaw_radps: list[float] = []

    def advance(self) -> None:
        assert self._pwm is not None, "exchange() first"
        self.frame_index += 1
        now = self.frame_index
        self.in_flight.append((now + self.draw(), now, self._pwm.copy()))
        for arrives, frame, pwm in self.in_flight:
            if arrives <= now and (self.applied is None or frame > self.applied[0]):
                self.applied = (frame, pwm)
        self.in_flight = [item for item in self.in_flight if item[0] > now]
        cfg = self.plant.config
        pwm_applied = self.applied[1] if self.applied is not None else self._pwm
        self.plant.state = step(self.plant.state, pwm_applied, cfg.control_period_s, cfg)
        self.yaw_radps.append(self.plant.truth().r_radps)
        self.exchange()


def parse_histogram(text: str) -> tuple[np.ndarray, np.ndarray]:
    """``AGE:COUNT,…`` (ages in control periods) → (ages, probabilities)."""
    pairs = [item.split(":") for item in text.split(",") if item.strip()]
    ages = np.array([int(a) for a, _ in pairs])
    counts = np.array([float(c) for _, c in pairs])
    if len(ages) == 0 or (ages < 0).any() or (counts < 0).any() or counts.sum() <= 0:
        raise ValueError(f"--ages {text!r}: expected AGE:COUNT,… with ages ≥ 0, counts ≥ 0")
    return ages, counts / counts.sum()


def run_late(spec: RunSpec, draw: Draw) -> tuple[RunResult, np.ndarray, float]:
    """The mission of ``spec`` with late answers: its result, the true yaw rate after each
    step [rad/s] and the step [s]."""
    sims: list[LateServoSim] = []

    def make_sim(*args: Any, **kwargs: Any) -> LateServoSim:
        sims.append(LateServoSim(draw, *args, **kwargs))
        return sims[-1]

    result = run_inprocess(spec, make_sim)
    return result, np.array(sims[0].yaw_radps), sims[0].plant.config.control_period_s


def strongest_line(yaw_radps: np.ndarray, period_s: float) -> tuple[float, float]:
    """The yaw rate's strongest spectral line [Hz] and its share of the power (mean removed),
    from 10 s to 60 s of the run (or what there is)."""
    y = yaw_radps[round(10.0 / period_s) : round(60.0 / period_s)]
    power = np.abs(np.fft.rfft(y - y.mean())) ** 2
    k = int(np.argmax(power))
    return float(np.fft.rfftfreq(len(y), period_s)[k]), float(power[k] / power.sum())


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.servo_latency", description=__doc__)
    late = parser.add_mutually_exclusive_group(required=True)
    late.add_argument("--delay", type=int, metavar="K", help="every answer K periods late")
    late.add_argument("--ages", metavar="AGE:COUNT,…", help="answers late by a histogram")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE", help="firmware parameter"
    )
    args = parser.parse_args(argv)
    params, errors = parse_param_overrides(args.param)
    if errors:
        parser.error("; ".join(errors))
    if args.delay is not None:
        if args.delay < 0:
            parser.error("--delay must be ≥ 0")
        delay = args.delay

        def draw() -> int:
            return delay
    else:
        try:
            ages, p = parse_histogram(args.ages)
        except ValueError as exc:
            parser.error(str(exc))
        rng = np.random.default_rng(args.seed)

        def draw() -> int:
            return int(rng.choice(ages, p=p))

    result, yaw, period_s = run_late(RunSpec(seed=args.seed, params=tuple(params)), draw)
    summary = result.summary()
    y = np.abs(yaw[50:])
    line_hz, share = strongest_line(yaw, period_s)
    ending = "completed" if summary["completed"] else result.why_not_completed()
    print(
        f"seed {args.seed}: {ending}; mission {summary['mission_s']:.1f} s, "
        f"RMSE {summary['rmse_m']:.3f} m; |r| > 3 rad/s {np.mean(y > 3):.3f}, "
        f"> 5 rad/s {np.mean(y > 5):.3f}, max {y.max():.2f}; its strongest line "
        f"{line_hz:.2f} Hz, {share:.0%} of its power"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
