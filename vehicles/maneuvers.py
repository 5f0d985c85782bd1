"""The identification programme: what to fly so that a log determines a vehicle's coefficients.

Both sides read it, as they read the vehicle file: ``dolphin-plant identify --plan`` prints
it, and the firmware flies it in a mode of its own (``SYSID``: the gait scripted, no
guidance), so the flight a user records on the real robot is the one the plan describes.

Each manoeuvre excites coefficients the others do not (docs/identification.md):

* straight runs at three tail-beat frequencies: thrust against drag at three speeds — the
  fluke's lift slope and the hull's friction (form factor) scale differently with speed,
  and the servos' bandwidth shows at the highest frequency only;
* turning circles both ways at the full steering offset: the hull's cross-flow drag sets the
  yaw rate a bent body settles at, and two directions cancel a bias of the log's heading;
* a zig-zag (the steering offset flipped each time the heading has changed by its angle):
  the yaw response's transients, where added mass and cross-flow drag part;
* a glide (the gait stopped): a coast-down, drag without thrust — it tells friction from
  lift, which every swimming run confounds.
"""

from __future__ import annotations

from dataclasses import dataclass

from vehicles.model import Vehicle

KINDS = ("straight", "turn", "zigzag", "glide")


@dataclass(frozen=True)
class ManeuverStep:
    """One manoeuvre of the programme."""

    kind: str  # straight | turn | zigzag | glide
    duration_s: float  # [s]
    frequency_hz: float  # tail-beat (CPG) frequency [Hz]
    amplitude: float  # × the gait's amplitudes (CPG_AMPn) [-]: 1 swims, 0 glides
    steer: float  # × the steering offsets (MAP_Xn) [-], + to starboard; a zig-zag's first side
    zigzag_deg: float = 0.0  # a zig-zag flips its side when the heading has moved this far [deg]

    def describe(self) -> str:
        if self.kind == "glide":
            return f"glide (gait stopped) for {self.duration_s:g} s"
        what = {
            "straight": "straight",
            "turn": f"turning circle to {'starboard' if self.steer > 0 else 'port'} at "
            f"{abs(self.steer):g} × the steering offsets",
            "zigzag": f"zig-zag {self.zigzag_deg:g}°/{abs(self.steer):g} × the offsets, "
            f"first to {'starboard' if self.steer > 0 else 'port'}",
        }[self.kind]
        return f"{what} at {self.frequency_hz:g} Hz for {self.duration_s:g} s"


def programme_frequencies(v: Vehicle) -> tuple[float, float, float]:
    """The three frequencies of the straight runs [Hz]: the gait's own, the top of the range
    where the vehicle's speed is linear in frequency, and halfway between."""
    low = v.gait.frequency_hz
    high = min(v.gait.validation_fit_range_hz[1], v.gait.frequency_max_hz)
    if high <= low:
        high = min(2.0 * low, v.gait.frequency_max_hz)
    return low, round(0.5 * (low + high), 3), high


def identification_programme(v: Vehicle) -> tuple[ManeuverStep, ...]:
    """The programme for vehicle ``v``: about two minutes of open water (or a pool's length
    at a time: each manoeuvre may be flown on its own, and the segments of several logs
    fitted together)."""
    f1, f2, f3 = programme_frequencies(v)
    return (
        ManeuverStep("straight", 20.0, f1, 1.0, 0.0),
        ManeuverStep("straight", 15.0, f2, 1.0, 0.0),
        ManeuverStep("straight", 15.0, f3, 1.0, 0.0),
        ManeuverStep("turn", 20.0, f1, 1.0, 1.0),
        ManeuverStep("turn", 20.0, f1, 1.0, -1.0),
        ManeuverStep("zigzag", 30.0, f1, 1.0, 1.0, zigzag_deg=20.0),
        ManeuverStep("glide", 10.0, f1, 0.0, 0.0),
    )


def programme_duration_s(steps: tuple[ManeuverStep, ...]) -> float:
    return sum(s.duration_s for s in steps)


def step_at(steps: tuple[ManeuverStep, ...], elapsed_s: float) -> int | None:
    """The index of the manoeuvre flown ``elapsed_s`` after the programme started; None once
    it has ended."""
    t = 0.0
    for i, s in enumerate(steps):
        t += s.duration_s
        if elapsed_s < t:
            return i
    return None
