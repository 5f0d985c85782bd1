"""The depth controller: a commanded depth → a pitch command → the flippers' angle.

Two loops, as Fossen's depth autopilot (the MSS toolbox's REMUS 100 example, FIELD-NOTES
"Depth": an outer PI on depth giving the pitch command, θ_d = K_p((z − z_d) + z_int/T_z),
and an inner loop on pitch with heave feedback; here the heave feedback sits in the outer
loop as vertical-speed damping, and the inner loop is proportional)::

    e   = d − d_c                                  (+: too deep)
    θ_d = sat(K_p e + K_i ∫e dt + K_w w, θ_max)    (+: nose up; w + down damps the dive)
    δ   = sat(K_θ (θ_d − θ), δ_max)                (both flippers, leading edge up for δ > 0)

The actuation is the flippers as dive planes, J8 and J9 together (docs/ekf.md, "Depth", and
the report of issue 25 say why: the paper's robot has them and they act on pitch without
touching the gait the heading loop shapes — the pitch joints' CPG offsets stay the
horizontal loop's). The pitch θ is the accelerometer's; without one the inner loop runs on
θ = 0 (δ = K_θ θ_d). Anti-windup by conditional integration: the integral stops while θ_d is
saturated in the direction of the error, and K_i ∫e is bounded by θ_max.

**The gains.** K_p and K_w are the best point of docs/tuning.md's grid ("Depth gains": on
the 6-DOF plant, scored on training seeds, judged on seeds 1–5): K_p = 4 rad/m, K_w = 0.5 rad
per m/s. K_i (0.1), K_θ (1) and the limits are still the first placeholders, Fossen's
structure at this body's scale; the grid did not search them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class DepthControlConfig:
    kp_rad_per_m: float = 4.0  # DPT_KP (docs/tuning.md, "Depth gains")
    ki_rad_per_m_s: float = 0.1  # DPT_KI
    kw_rad_per_mps: float = 0.5  # DPT_KW: vertical-speed damping (docs/tuning.md)
    pitch_max_rad: float = math.radians(30.0)  # DPT_PITCH_MAX
    k_pitch: float = 1.0  # DPT_KPITCH: flipper angle per pitch error [rad/rad]
    flipper_max_rad: float = math.radians(30.0)  # DPT_FLIP_MAX

    def __post_init__(self) -> None:
        gains = (self.kp_rad_per_m, self.ki_rad_per_m_s, self.kw_rad_per_mps, self.k_pitch)
        if min(gains) < 0.0 or not (self.pitch_max_rad > 0.0 and self.flipper_max_rad > 0.0):
            raise ValueError(f"depth controller configuration out of range: {self}")


def _sat(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


class DepthController:
    """The controller's one state, the integral of the depth error."""

    def __init__(self) -> None:
        self.integral_m_s = 0.0
        self.pitch_command_rad = 0.0  # the last θ_d, for the report

    def reset(self) -> None:
        self.integral_m_s = 0.0
        self.pitch_command_rad = 0.0

    def step(
        self,
        target_m: float,
        depth_m: float,
        w_mps: float,
        pitch_rad: float,
        dt_s: float,
        cfg: DepthControlConfig,
    ) -> float:
        """The dive-plane angle δ [rad] for this tick (0 when the inputs are not finite)."""
        if not (math.isfinite(target_m) and math.isfinite(depth_m) and math.isfinite(w_mps)):
            self.pitch_command_rad = 0.0
            return 0.0
        error = depth_m - target_m
        unsat = (
            cfg.kp_rad_per_m * error
            + cfg.ki_rad_per_m_s * self.integral_m_s
            + cfg.kw_rad_per_mps * w_mps
        )
        pitch_cmd = _sat(unsat, cfg.pitch_max_rad)
        winding_up = unsat != pitch_cmd and (error > 0.0) == (unsat > 0.0)
        if not winding_up and cfg.ki_rad_per_m_s > 0.0:
            bound = cfg.pitch_max_rad / cfg.ki_rad_per_m_s
            self.integral_m_s = _sat(self.integral_m_s + error * dt_s, bound)
        self.pitch_command_rad = pitch_cmd
        return self.pitch_step(pitch_cmd, pitch_rad, cfg)

    def pitch_step(self, pitch_cmd: float, pitch_rad: float, cfg: DepthControlConfig) -> float:
        """The inner loop alone: δ = sat(K_θ (θ_d − θ), δ_max), on θ = 0 when unknown (a
        3-D mission's pitch reference comes from ALOS3D, not from the depth loop)."""
        pitch = pitch_rad if math.isfinite(pitch_rad) else 0.0
        command = _sat(pitch_cmd, cfg.pitch_max_rad)
        return _sat(cfg.k_pitch * (command - pitch), cfg.flipper_max_rad)
