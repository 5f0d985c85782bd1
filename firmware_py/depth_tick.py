"""The control tick's depth part (issue 25), kept beside ``firmware_py.controller``: the
operator's depth command, the depth failsafes and the dive planes' angles of each tick.

``Controller`` inherits these; they use its mode machine and failsafe book-keeping. Depth
is controlled in DEPTH_HOLD (ArduSub's ALT_HOLD); in every other mode the flippers stay at
trim and nothing here changes what the tick computes.

The safe state after a depth failsafe is the surface by **positive buoyancy**: the depth
sensor lost or rejected while depth is controlled is FAILSAFE (the gait stops, every servo
at trim, the flippers level); deeper than the depth fence is HOLD (the gait winds down). A
dive plane makes a force only while the body moves through the water, and a stopped body
does not: "fins up" would act for the glide's few seconds, buoyancy acts until the surface.
It needs a vehicle trimmed positively buoyant (its file's masses and volumes: the 6-DOF
plant's), as ArduSub's ROVs are for the same reason.
"""

from __future__ import annotations

import math

from firmware_py import cpg
from firmware_py.config import ControllerConfig
from firmware_py.depth import DepthStage
from firmware_py.guidance.los import GuidanceState
from firmware_py.guidance.path import WaypointPath
from firmware_py.mapping import cpg_targets
from firmware_py.messages import NavState
from firmware_py.modes import ModeId, ModeMachine
from firmware_py.tick_types import FailsafeKind, Steering


class DepthTick:
    modes: ModeMachine
    failsafes: dict[FailsafeKind, str]
    depth: DepthStage
    mission: WaypointPath | None
    _guidance: GuidanceState
    _nav: NavState
    _dive_planes: bool  # the fins after the gait chain are horizontal: dive planes

    # the Controller's (it overrides these)
    def raise_failsafe(
        self, reason: str, kind: FailsafeKind = FailsafeKind.SENSOR, hold: bool = False
    ) -> None:
        raise NotImplementedError

    def clear_failsafe(self, kind: FailsafeKind | None = None) -> None:
        raise NotImplementedError

    @property
    def config(self) -> ControllerConfig:
        raise NotImplementedError

    def command_depth(self, depth_m: float) -> str:
        """Hold ``depth_m`` [m] (+ down) from now on: SET_POSITION_TARGET_GLOBAL_INT's
        altitude in DEPTH_HOLD, as ArduSub takes a target depth in ALT_HOLD. "" when taken,
        else why not (another mode; a depth the fence refuses)."""
        if self.modes.id != ModeId.DEPTH_HOLD:
            return f"a depth is commanded in DEPTH_HOLD, not {self.modes.id.name}"
        return self.depth.command(depth_m, self.config.depth)

    @property
    def depth_mission(self) -> bool:
        """AUTO on a 3-D mission: ALOS3D's vertical half steers the dive planes."""
        mission = self.mission
        return self.modes.id == ModeId.AUTO and mission is not None and mission.has_depth

    @property
    def depth_controlled(self) -> bool:
        return self.modes.id == ModeId.DEPTH_HOLD or self.depth_mission

    def _depth_checks(self, cfg: ControllerConfig) -> None:
        """The depth failsafes: the depth sensor's fault while depth is controlled →
        FAILSAFE, cleared once it is healthy again; deeper than FENCE_DPT_MAX while armed →
        HOLD, cleared once above it. The operator recovers (FAILSAFE → HOLD → DEPTH_HOLD)."""
        fault = self.depth.fault()
        if self.depth_controlled and fault:
            self.raise_failsafe(f"depth: {fault}", FailsafeKind.DEPTH)
        elif FailsafeKind.DEPTH in self.failsafes and not fault:
            self.clear_failsafe(FailsafeKind.DEPTH)
        breach = self.depth.breach(cfg.depth) if self.modes.armed else ""
        if breach:
            self.raise_failsafe(breach, FailsafeKind.DEPTH_FENCE, hold=True)
        elif FailsafeKind.DEPTH_FENCE in self.failsafes:
            self.clear_failsafe(FailsafeKind.DEPTH_FENCE)

    def _fin_angles(
        self, at_trim: tuple[float, ...], dt_s: float, cfg: ControllerConfig
    ) -> tuple[float, ...]:
        """The fins' angles this tick: ``at_trim`` (the very tuple: nothing changes) unless
        depth is controlled on a vehicle whose fins are dive planes, then every fin at the
        depth controller's δ (the dolphin's J8 and J9 together, leading edge up for δ > 0)."""
        controlled = self.depth_controlled and self._dive_planes
        if controlled and self.depth_mission:
            assert self.mission is not None
            segment = self._guidance.segment
            delta = self.depth.follow(self.mission, segment, self._nav, dt_s, cfg.depth)
            return (delta,) * len(at_trim)
        delta = self.depth.fins(controlled, dt_s, cfg.depth)
        if not controlled or not math.isfinite(delta):
            return at_trim
        return (delta,) * len(at_trim)

    def _hold_heading(
        self, nav: NavState, cfg: ControllerConfig, still: tuple[float, ...]
    ) -> Steering:
        """DEPTH_HOLD without a mission: swim on at the heading it had on entry (the mapping
        of eq. 14–15 on that heading error, at full amplitude); still without an estimate."""
        error = self.depth.hold_heading_error(nav)
        if math.isnan(error):
            return Steering(None, math.nan, cpg.CpgCommand(still, still))
        return Steering(None, error, cpg.CpgCommand(*cpg_targets(error, cfg.mapping, 0.0)))
