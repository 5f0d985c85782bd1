"""Vertical-plane guidance of a 3-D mission: the pitch half of Fossen & Aguiar's ALOS3D.

Fossen, T. I. and Aguiar, A. P. (2024), "A uniform semiglobal exponential stable adaptive
line-of-sight (ALOS) guidance law for 3-D path following", Automatica 163, 111556; as the MSS
toolbox writes it (``GNC/ALOS3D.m``). For the straight segment from p_k to p_{k+1} (NED, z +
down), with azimuth π_h and elevation π_v::

    π_h = atan2(y_{k+1} − y_k, x_{k+1} − x_k)
    π_v = atan2(−(z_{k+1} − z_k), √((x_{k+1} − x_k)² + (y_{k+1} − y_k)²))
    [x_e, y_e, z_e]ᵀ = R_y(π_v)ᵀ R_z(π_h)ᵀ (p − p_k)           (z_e > 0: below the path)

    θ_ref     = π_v + α̂ + atan(z_e / Δ_v)
    α̂[k+1]    = α̂ + h γ_v Δ_v / √(Δ_v² + z_e²) · Proj(α̂, z_e)

Proj stops the estimate where |α̂| > M_θ and the update would drive it further out (MSS's
``proj``: its c is 1 there). The horizontal half is the firmware's own LOS/ALOS
(``firmware_py.guidance.los``), unchanged: the vertical half takes the segment that
switching chose. Pure: no state but what comes in and goes out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class VerticalConfig:
    lookahead_m: float  # Δ_v [m] (DPT_DELTA_L × L)
    gamma: float  # γ_v, the adaptation gain (DPT_GAMMA)
    alpha_max_rad: float  # M_θ, the bound of the estimate α̂ (DPT_ALPHA_MAX)

    def __post_init__(self) -> None:
        if not (self.lookahead_m > 0.0 and self.gamma >= 0.0 and self.alpha_max_rad >= 0.0):
            raise ValueError(f"vertical guidance configuration out of range: {self}")


@dataclass(frozen=True)
class VerticalOutput:
    pitch_rad: float  # θ_ref [rad], + nose up
    vertical_track_m: float  # z_e [m], + below the path
    path_pitch_rad: float  # π_v [rad], + the path rising
    alpha_hat_rad: float  # α̂ this output used [rad]
    path_depth_m: float  # the path's depth where the vehicle is along it [m]


def projection(alpha_hat: float, tau: float, alpha_max: float) -> float:
    """MSS ALOS3D's ``proj``: τ, or 0 where |α̂| > M_θ and α̂·τ > 0."""
    if abs(alpha_hat) > alpha_max and alpha_hat * tau > 0.0:
        return 0.0
    return tau


def alos3d_vertical(
    p_k: tuple[float, float, float],
    p_k1: tuple[float, float, float],
    position: tuple[float, float, float],
    alpha_hat_rad: float,
    dt_s: float,
    cfg: VerticalConfig,
) -> tuple[float, VerticalOutput]:
    """The pitch reference on the segment p_k → p_{k+1} for ``position`` (NED [m]) and the
    estimate α̂ of the next step (one forward-Euler step of ``dt_s``)."""
    dx, dy, dz = (b - a for a, b in zip(p_k, p_k1, strict=True))
    ex, ey, ez = (b - a for a, b in zip(p_k, position, strict=True))
    horizontal = math.hypot(dx, dy)
    pi_h = math.atan2(dy, dx)
    pi_v = math.atan2(-dz, horizontal)
    ch, sh, cv, sv = math.cos(pi_h), math.sin(pi_h), math.cos(pi_v), math.sin(pi_v)
    # R_z(π_h)ᵀ, then R_y(π_v)ᵀ
    along_h = ch * ex + sh * ey
    z_e = sv * along_h + cv * ez
    delta = cfg.lookahead_m
    pitch = pi_v + alpha_hat_rad + math.atan(z_e / delta)
    step = cfg.gamma * delta / math.sqrt(delta * delta + z_e * z_e)
    alpha_next = alpha_hat_rad + dt_s * step * projection(alpha_hat_rad, z_e, cfg.alpha_max_rad)
    s = min(max(along_h / horizontal, 0.0), 1.0) if horizontal > 0.0 else 0.0
    depth = p_k[2] + s * dz
    return alpha_next, VerticalOutput(pitch, z_e, pi_v, alpha_hat_rad, depth)
