"""Stage 3, foils — unsteady lift and drag of the fluke and the flippers.

The fluke beats at a reduced frequency k = πfc/U of about 0.3–0.7 and meets the water at
large angles of attack for much of the stroke: quasi-steady foil theory (k ≲ 0.1, attached
flow) does not hold. Each foil therefore carries four states, after the state-space
Beddoes–Leishman-type model of Hansen, Gaunaa & Madsen (2004, Risø-R-1354) as documented for
OpenFAST's AeroDyn (UAMod 4), with time in semi-chord convective times T_u = c/(2U):

    ẋ₁ = (b₁/T_u)(A₁ α₃₄ − x₁),   ẋ₂ = (b₂/T_u)(A₂ α₃₄ − x₂)       circulation lag (Wagner)
    α_E = (1 − A₁ − A₂) α₃₄ + x₁ + x₂                              effective angle of attack
    ẋ₃ = (a α_E − x₃)/(T_p T_u),   α_F = x₃ / a                      leading-edge pressure lag
    ẋ₄ = (f_st(α_F) − x₄)/(T_f T_u)                                  separation (boundary layer)

    C_L = x₄ a α_E + (1 − x₄) C_N90 sin α_E cos α_E
    C_D = C_D0 + x₄ (a α_E)² / (π e AR) + (1 − x₄) C_N90 sin² α_E

* A₁, A₂, b₁, b₂ = 0.165, 0.335, 0.0455, 0.3: R. T. Jones's (1938) two-exponential fit of
  Wagner's indicial lift function φ(s) = 1 − A₁e^{−b₁s} − A₂e^{−b₂s} (s in semi-chords).
* T_p = 1.7, T_f = 3.0: Leishman & Beddoes (1989), NACA 0012 (a thin symmetric section, as
  the fluke's); OpenFAST's defaults.
* static polar, the limit of the above when the states settle: attached flow with
  Helmbold's low-aspect-ratio slope a and induced drag, blended by the static attached
  fraction f_st(α) = 1 − σ(α) (σ: the stall blend at 20°, ±4°, of forces.py) into the flat
  plate C_N90 = 1.2 of Hoerner (1965): exactly the previous quasi-steady model.
* α₃₄ is the angle of attack at the three-quarter chord, which carries the foil's pitch rate
  (Ω_y: the 3/4-chord point moves by c/2·Ω_y relative to the quarter chord); the forces act
  at the quarter chord, the lift normal to the flow there turned by α − α_E (the lag tilts the
  circulatory force: HGM's "(α − α_E) C_L" drag term, exactly rotated).
* The non-circulatory (added-mass) force of the foil is NOT here: it is the foil's added mass
  in the body's momentum (inertia.py), which reproduces Theodorsen's πρb²(ḧ + Uα̇) term.

Angles are folded into [−π/2, π/2] (a thin plate is the same foil with the flow reversed,
C_L and C_D are π-periodic): α = atan(w_z / −w_x). With U → 0 every rate goes to zero, so
the states hold rather than diverge. `unsteady=False` gives the quasi-steady model (states
pinned to their static values, α at the quarter chord) for comparisons.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from sitl_plant.compiled import jit

N_FOIL_STATES = 4  # x₁, x₂ (Wagner), x₃ (pressure lag), x₄ (attached fraction)


class FoilDynamicsConfig(NamedTuple):
    """Unsteady foil constants (the static polar is in forces.HydroConfig); a named tuple,
    which the compiled step takes as it is."""

    unsteady: bool = True  # False: quasi-steady (the states follow α at once)
    wagner_a1: float = 0.165  # Jones (1938) fit of Wagner's function, amplitudes [-]
    wagner_a2: float = 0.335
    wagner_b1: float = 0.0455  # … and rates per semi-chord travelled [-]
    wagner_b2: float = 0.3
    pressure_lag: float = 1.7  # T_p in semi-chord times; Leishman & Beddoes (1989), NACA 0012
    separation_lag: float = 3.0  # T_f in semi-chord times; Leishman & Beddoes (1989)


class FoilCoefficients(NamedTuple):
    """Constants of one foil (per-foil geometry and the shared static polar)."""

    k_foil: float  # ½ ρ S [kg/m]
    half_chord_m: float  # c/2 [m]: quarter chord → three-quarter chord distance
    lift_slope: float  # a [1/rad]
    induced: float  # 1/(π e AR) [-]
    alpha_stall_rad: float
    blend_m: float
    cd0: float
    cn90: float


@jit
def fold_angle(wz: float, wx: float) -> float:
    """Angle of attack of a thin plate in [−π/2, π/2] from the water's velocity (w_x, w_z)."""
    if wx == 0.0:
        return math.copysign(0.5 * math.pi, wz) if wz != 0.0 else 0.0
    return math.atan(wz / -wx)


@jit
def attached_fraction(alpha_rad: float, fc: FoilCoefficients) -> float:
    """f_st(α) = 1 − σ(α): 1 in attached flow, 0 fully stalled (static)."""
    x = -fc.blend_m * (abs(alpha_rad) - fc.alpha_stall_rad)
    return 1.0 - 1.0 / (1.0 + math.exp(x)) if x < 700.0 else 0.0


@jit
def static_states(
    alpha_rad: float, fc: FoilCoefficients, cfg: FoilDynamicsConfig
) -> tuple[float, float, float, float]:
    """The states at rest in a steady flow at α: (x₁, x₂, x₃, x₄)."""
    return (
        cfg.wagner_a1 * alpha_rad,
        cfg.wagner_a2 * alpha_rad,
        fc.lift_slope * alpha_rad,
        attached_fraction(alpha_rad, fc),
    )


@jit
def coefficients(alpha_e: float, x4: float, fc: FoilCoefficients) -> tuple[float, float]:
    """C_L, C_D at effective angle α_E with attached fraction x₄ (Kirchhoff-type blend)."""
    f = min(1.0, max(0.0, x4))
    cl_att = fc.lift_slope * alpha_e
    sa = math.sin(alpha_e)
    cl = f * cl_att + (1.0 - f) * fc.cn90 * sa * math.cos(alpha_e)
    cd = fc.cd0 + f * cl_att * cl_att * fc.induced + (1.0 - f) * fc.cn90 * sa * sa
    return cl, cd


@jit
def foil_step(
    v_ac: tuple[float, float, float],
    pitch_rate_radps: float,
    states: tuple[float, float, float, float],
    fc: FoilCoefficients,
    cfg: FoilDynamicsConfig,
) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Force on the foil (its own axes, at the quarter chord) [N], and the states' rates.

    v_ac: velocity of the quarter chord through the water in the foil's axes (x chord
    forward, y span, z normal) [m/s]; pitch_rate_radps: Ω_y, the foil's angular velocity
    about its span axis [rad/s]; states: (x₁, x₂, x₃, x₄).
    """
    wx = -v_ac[0]
    wz = -v_ac[2]
    speed = math.sqrt(wx * wx + wz * wz)
    alpha_ac = fold_angle(wz, wx)
    if not cfg.unsteady:
        cl, cd = coefficients(alpha_ac, attached_fraction(alpha_ac, fc), fc)
        kw = fc.k_foil * speed
        return (kw * (cl * wz + cd * wx), 0.0, kw * (cd * wz - cl * wx)), (0.0, 0.0, 0.0, 0.0)
    x1, x2, x3, x4 = states
    alpha_34 = fold_angle(wz - fc.half_chord_m * pitch_rate_radps, wx)
    rate = speed / fc.half_chord_m  # 1/T_u [1/s]
    a1, a2 = cfg.wagner_a1, cfg.wagner_a2
    alpha_e = (1.0 - a1 - a2) * alpha_34 + x1 + x2
    cl_p = fc.lift_slope * alpha_e
    alpha_f = x3 / fc.lift_slope
    rates = (
        rate * cfg.wagner_b1 * (a1 * alpha_34 - x1),
        rate * cfg.wagner_b2 * (a2 * alpha_34 - x2),
        rate / cfg.pressure_lag * (cl_p - x3),
        rate / cfg.separation_lag * (attached_fraction(alpha_f, fc) - x4),
    )
    cl, cd = coefficients(alpha_e, x4, fc)
    # the circulatory force is normal to the effective flow: turn (C_L, C_D) by δ = α − α_E
    delta = alpha_ac - alpha_e
    c, s = math.cos(delta), math.sin(delta)
    c_perp = cl * c
    c_par = cd + cl * s
    kw = fc.k_foil * speed  # ½ρS|w|: F = kw (C⊥ (w_z, −w_x) + C∥ (w_x, w_z))
    force = (kw * (c_perp * wz + c_par * wx), 0.0, kw * (c_par * wz - c_perp * wx))
    return force, rates
