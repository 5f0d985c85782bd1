"""What the control tick asks of the depth stages (firmware_py/controller.py calls these):

* ``estimate`` — every tick: the depth filter on the frame's pressure reading, and the
  accelerometer's roll and pitch (the last finite ones);
* ``fault`` — the depth failsafe's reason while depth is controlled (the filter's verdict);
* ``breach`` — the depth fence: the estimate deeper than ``FENCE_DPT_MAX`` (never the floor);
* ``command`` — a commanded depth, checked against the fence (never break the surface unless
  commanded: 0 is the surface; anything shallower than ``FENCE_DPT_MIN`` else is refused);
* ``fins`` — the dive planes' angle for this tick: the depth controller's while depth is
  controlled, trim (0) otherwise — so a vehicle that never holds a depth flies exactly as
  before (the golden tick digests);
* ``hold_heading`` — DEPTH_HOLD without a mission swims on at the heading it had on entry.

Depth is + down (NED); on the wire it becomes a negative altitude (firmware_py/app/telemetry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from firmware_py.angles import wrap_pi
from firmware_py.depth.control import DepthControlConfig, DepthController
from firmware_py.depth.filter import DepthEstimate, DepthFilter, DepthFilterConfig
from firmware_py.guidance.path import WaypointPath
from firmware_py.guidance.vertical import VerticalConfig, alos3d_vertical
from firmware_py.messages import NavState, SensorFrame


@dataclass(frozen=True)
class DepthFence:
    """The vertical fence from the pool's depth (FENCE_DPT_MIN, FENCE_DPT_MAX)."""

    min_m: float = 0.07  # shallowest commanded depth but the surface (0): the hull's half height
    max_m: float = 0.38  # deepest: the pool floor (0.45 m) less the hull's half height

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_m < self.max_m:
            raise ValueError(f"depth fence needs 0 ≤ min < max, got {self}")

    def refusal(self, depth_m: float) -> str:
        """ "" when ``depth_m`` may be commanded, else why not."""
        if not math.isfinite(depth_m):
            return f"depth {depth_m} is not a number"
        if depth_m > self.max_m:
            return (
                f"depth {depth_m:.2f} m is below the depth fence (FENCE_DPT_MAX {self.max_m:.2f} m)"
            )
        if depth_m < 0.0:
            return f"depth {depth_m:.2f} m is above the surface"
        if 0.0 < depth_m < self.min_m:
            return (
                f"depth {depth_m:.2f} m would break the surface (FENCE_DPT_MIN "
                f"{self.min_m:.2f} m; 0 = surface)"
            )
        return ""


@dataclass(frozen=True)
class DepthConfig:
    filter: DepthFilterConfig = field(default_factory=DepthFilterConfig)
    control: DepthControlConfig = field(default_factory=DepthControlConfig)
    fence: DepthFence = field(default_factory=DepthFence)
    vertical: VerticalConfig = field(default_factory=lambda: VerticalConfig(1.33, 0.001, 0.35))


@dataclass(frozen=True)
class DepthReport:
    """What the depth stages saw and did this tick (telemetry reads it)."""

    estimate: DepthEstimate
    target_m: float  # the depth being held [m]; NaN while depth is not controlled
    pitch_command_rad: float  # θ_d [rad]; 0 while not controlled
    flipper_rad: float  # the dive planes' angle [rad]
    roll_rad: float  # the accelerometer's [rad]; NaN before the first
    pitch_rad: float
    pressure_hpa: float  # the last plausible reading [hPa]; NaN before the first
    temperature_c: float  # its temperature [°C]; NaN when not given


class DepthStage:
    def __init__(self) -> None:
        self.filter = DepthFilter()
        self.controller = DepthController()
        self.target_m = math.nan  # the commanded depth; NaN: none yet
        self.heading_rad = math.nan  # DEPTH_HOLD without a mission: the heading it keeps
        self.roll_rad = self.pitch_rad = math.nan
        self.pressure_hpa = self.temperature_c = math.nan
        self._flipper_rad = 0.0
        self._controlling = False
        self.alpha_hat_rad = 0.0  # ALOS3D's vertical estimate α̂ on a 3-D mission
        self.last: DepthReport | None = None

    def estimate(self, frame: SensorFrame, dt_s: float, cfg: DepthConfig) -> DepthEstimate:
        if self.filter.cfg is not cfg.filter:
            self.filter.configure(cfg.filter)
        if math.isfinite(frame.roll_rad) and math.isfinite(frame.pitch_rad):
            self.roll_rad, self.pitch_rad = frame.roll_rad, frame.pitch_rad
        accepted = self.filter.accepted + self.filter.rejected
        estimate = self.filter.update(frame.pressure_hpa, dt_s)
        if self.filter.accepted + self.filter.rejected != accepted:  # a plausible reading
            self.pressure_hpa, self.temperature_c = frame.pressure_hpa, frame.pressure_temp_c
        return estimate

    def start(self, nav: NavState, cfg: DepthConfig) -> None:
        """DEPTH_HOLD entered: hold the depth it is at (ArduSub's ALT_HOLD takes the current
        altitude as its target), inside the fence, and the heading it has."""
        estimate = self.filter.estimate()
        depth = estimate.depth_m if estimate.valid else 0.0
        fence = cfg.fence
        self.target_m = (
            0.0 if depth < fence.min_m / 2 else min(max(depth, fence.min_m), fence.max_m)
        )
        self.heading_rad = nav.psi_rad
        self.controller.reset()

    def stop(self) -> None:
        self.target_m = self.heading_rad = math.nan
        self.controller.reset()
        self.alpha_hat_rad = 0.0

    def follow(
        self,
        path: WaypointPath,
        segment: int,
        nav: NavState,
        dt_s: float,
        cfg: DepthConfig,
    ) -> float:
        """A 3-D mission: the dive planes' angle from ALOS3D's pitch reference on the active
        segment (its vertical half; the horizontal is LOS/ALOS's), the path's depth there
        as the target reported; 0 (trim) without a position and depth estimate."""
        estimate = self.filter.estimate()
        self._controlling = True
        if not (nav.valid and estimate.valid):
            self._flipper_rad = 0.0
            return 0.0
        k = min(max(segment, 0), path.n_segments - 1)
        (x0, y0), (x1, y1) = path.points[k], path.points[k + 1]
        p_k = (float(x0), float(y0), float(path.depth_m[k]))
        p_k1 = (float(x1), float(y1), float(path.depth_m[k + 1]))
        position = (nav.x_m, nav.y_m, estimate.depth_m)
        self.alpha_hat_rad, out = alos3d_vertical(
            p_k, p_k1, position, self.alpha_hat_rad, dt_s, cfg.vertical
        )
        self.target_m = out.path_depth_m
        self.controller.pitch_command_rad = out.pitch_rad
        self._flipper_rad = self.controller.pitch_step(out.pitch_rad, self.pitch_rad, cfg.control)
        return self._flipper_rad

    def command(self, depth_m: float, cfg: DepthConfig) -> str:
        """A commanded depth [m] (+ down); "" when taken, else why not."""
        reason = cfg.fence.refusal(depth_m)
        if not reason:
            self.target_m = depth_m
        return reason

    def fault(self) -> str:
        return self.filter.fault if self.filter.initialised else "no depth sensor reading"

    def breach(self, cfg: DepthConfig) -> str:
        estimate = self.filter.estimate()
        if estimate.valid and estimate.depth_m > cfg.fence.max_m:
            return (
                f"depth fence: {estimate.depth_m:.2f} m below FENCE_DPT_MAX {cfg.fence.max_m:.2f} m"
            )
        return ""

    def fins(self, controlling: bool, dt_s: float, cfg: DepthConfig) -> float:
        """The dive planes' angle [rad] this tick; 0 (trim) when not ``controlling``."""
        estimate = self.filter.estimate()
        if controlling and estimate.valid:
            self._flipper_rad = self.controller.step(
                self.target_m, estimate.depth_m, estimate.w_mps, self.pitch_rad, dt_s, cfg.control
            )
        else:
            self._flipper_rad = 0.0
        self._controlling = controlling
        return self._flipper_rad

    def report(self) -> DepthReport:
        self.last = DepthReport(
            self.filter.estimate(),
            self.target_m if self._controlling else math.nan,
            self.controller.pitch_command_rad if self._controlling else 0.0,
            self._flipper_rad,
            self.roll_rad,
            self.pitch_rad,
            self.pressure_hpa,
            self.temperature_c,
        )
        return self.last

    def hold_heading_error(self, nav: NavState) -> float:
        """The heading error [rad] DEPTH_HOLD steers on without a mission; NaN: none."""
        if not (nav.valid and math.isfinite(self.heading_rad)):
            return math.nan
        return wrap_pi(self.heading_rad - nav.psi_rad)
