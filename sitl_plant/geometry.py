"""Geometry and mass of the robotic dolphin: the ONE table of dimensions.

Every number here is either from the paper's Table I or chosen, with the reason beside it.
`docs/plant.md` reproduces this table. Stations are measured aft from the nose along the
straight body [m]; the body frame {b} (x forward, y starboard, z down) has its origin at
the mid-length station `origin_station_m`, which is the centre of the equivalent prolate
spheroid and, by assumption, the centre of gravity of the straight body. The head link
(nose to J1) carries the frame, the flippers and the sensors: heading ψ is the head's.

Joint order, head to fluke (paper §II-A): J1 yaw, J2 pitch, J3 yaw, J4 yaw, J5 pitch,
J6 pitch, J7 pitch; J8/J9 are the left/right flipper. Link k (k = 1..7) is the part between
joint Jk and J(k+1); link 7 is the fluke link (peduncle + fluke). Link 0 is the head.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class Axis(IntEnum):
    """Joint axis in the parent link's frame (docs/interface.md, "Joints")."""

    YAW = 0  # about parent −z (up), right-handed: positive swings the aft part to starboard
    PITCH = 1  # about parent +y (starboard), right-handed: positive swings the aft part down


#: Axis of J1..J7 (paper §II-A: yaw, pitch, yaw, yaw, pitch, pitch, pitch).
BODY_JOINT_AXES: tuple[Axis, ...] = (
    Axis.YAW,
    Axis.PITCH,
    Axis.YAW,
    Axis.YAW,
    Axis.PITCH,
    Axis.PITCH,
    Axis.PITCH,
)
N_BODY_JOINTS = 7
N_JOINTS = 9  # 7 body joints + 2 flippers; servo channel n drives joint n


@dataclass(frozen=True)
class Geometry:
    """Dimensions, mass and planforms. Units in the names; source in the comments."""

    # --- Table I of the paper -------------------------------------------------------------
    length_m: float = 0.758  # overall length L [m]; paper Table I
    width_m: float = 0.132  # hull width W [m]; paper Table I (taken as the hull, not fins)
    height_m: float = 0.136  # hull height H [m]; paper Table I
    mass_kg: float = 6.0  # total mass m [kg]; paper Table I

    # --- Hull: the equivalent prolate spheroid (FIELD-NOTES, Fossen's handbook) -----------
    # a = L/2, b = mean of W/2 and H/2. The hull profile of every body link follows the
    # spheroid's semi-axes W/2 (width) and H/2 (height).
    origin_station_m: float = 0.379  # body-frame origin aft of the nose [m] = a = L/2; chosen

    # --- Tail stock; chosen ----------------------------------------------------------------
    # A dolphin's tail stock is laterally compressed (tall dorsal/ventral keels, narrow
    # across): aft of J5 the hull width tapers linearly from the spheroid's width to the
    # peduncle's width at the fluke's leading edge; the height keeps the spheroid profile.
    # The tail heaves vertically, so its plan (top-view) area sets the heave drag.
    tail_taper_station_m: float = 0.500  # where the width taper starts [m] (= J5); chosen
    peduncle_width_m: float = 0.02  # hull width at the fluke's leading edge [m]; chosen

    # --- Joint stations aft of the nose [m]; chosen -----------------------------------------
    # Head (electronics, flippers) takes the front 0.20 m (26 % L, like a dolphin's rostrum +
    # thorax ahead of the first flexible vertebrae); J1..J4 are spaced 0.075 m (one standard
    # servo body plus bracket); the three tail pitch joints 0.065 m apart so that the
    # peduncle and fluke fit in the last 0.128 m.
    joint_station_m: tuple[float, ...] = (0.200, 0.275, 0.350, 0.425, 0.500, 0.565, 0.630)

    # --- Fluke planform (horizontal lifting surface on link 7); chosen ----------------------
    # Dolphin proportions: fluke span ≈ 0.2 L and aspect ratio ≈ 3–4 (Fish 1998/1999 review
    # ranges, cited by the paper). Span 0.16 m = 0.21 L, mean chord 0.05 m → S = 0.008 m²,
    # AR = b²/S = 3.2. The peduncle (J7 to the fluke's leading edge) is 0.075 m of hull.
    fluke_span_m: float = 0.16  # tip-to-tip span [m]; chosen (0.21 L)
    fluke_chord_m: float = 0.05  # mean geometric chord [m]; chosen
    fluke_le_station_m: float = 0.705  # leading edge of the mean chord aft of nose [m]; chosen

    # --- Flipper planforms (one each side, pitch about the span axis); chosen ---------------
    # Dolphin flipper span ≈ 0.1 L; span 0.08 m, mean chord 0.04 m → S = 0.0032 m², AR = 2.0.
    flipper_span_m: float = 0.08  # root-to-tip span of ONE flipper [m]; chosen (0.11 L)
    flipper_chord_m: float = 0.04  # mean geometric chord [m]; chosen
    flipper_le_station_m: float = 0.14  # leading edge aft of nose [m]; chosen (under head)
    flipper_z_m: float = 0.03  # depth of the flipper's pivot below the centreline [m]; chosen

    # --- Where the vehicle's position is measured; chosen ------------------------------------
    # The GPS antenna (and the compass) sit on the head link, above its centroid (0.117 m aft
    # of the nose): a material point of the head. The body-frame origin (mid-length) is not
    # one once the body bends — the head recoils about its own centre, and the origin, 0.18 m
    # aft of J1, swings with it — so fixes and the true position are this point's.
    antenna_station_m: float = 0.12  # aft of the nose [m]

    def __post_init__(self) -> None:
        st = self.joint_station_m
        if len(st) != N_BODY_JOINTS:
            raise ValueError(f"need {N_BODY_JOINTS} joint stations, got {len(st)}")
        if not all(0.0 < a < b for a, b in itertools.pairwise(st)):
            raise ValueError("joint stations must increase strictly and be > 0")
        if not st[-1] < self.fluke_le_station_m < self.length_m:
            raise ValueError("fluke leading edge must lie between J7 and the tail tip")
        if not 0.0 <= self.antenna_station_m <= st[0]:
            raise ValueError("the GPS antenna must sit on the head (nose to J1)")

    # --- Derived quantities (no new constants) ----------------------------------------------
    @property
    def antenna_x_b_m(self) -> float:
        """The antenna's position along the body x axis, from the body origin [m] (> 0)."""
        return self.origin_station_m - self.antenna_station_m

    @property
    def spheroid_a_m(self) -> float:
        """Semi-major axis a of the equivalent prolate spheroid [m] (= L/2 = 0.379)."""
        return 0.5 * self.length_m

    @property
    def spheroid_b_m(self) -> float:
        """Semi-minor axis b [m]: mean of W/2 and H/2 (= 0.067)."""
        return 0.25 * (self.width_m + self.height_m)

    @property
    def fluke_area_m2(self) -> float:
        """Fluke planform area S = span × mean chord [m²]."""
        return self.fluke_span_m * self.fluke_chord_m

    @property
    def fluke_aspect_ratio(self) -> float:
        """Fluke aspect ratio AR = span² / S [-]."""
        return self.fluke_span_m**2 / self.fluke_area_m2

    @property
    def flipper_area_m2(self) -> float:
        """One flipper's planform area [m²]."""
        return self.flipper_span_m * self.flipper_chord_m

    @property
    def flipper_aspect_ratio(self) -> float:
        """One flipper's aspect ratio [-]: span² / S (a half-wing against the hull)."""
        return self.flipper_span_m**2 / self.flipper_area_m2

    def hull_half_width_m(self, station_m: float) -> float:
        """Hull half-width at a station aft of the nose [m]: spheroid, tapered tail stock."""
        return float(self._half_widths(np.array([station_m]))[0])

    def _half_widths(self, s: np.ndarray) -> np.ndarray:
        a = self.spheroid_a_m
        sph = 0.5 * self.width_m * np.sqrt(np.clip(1.0 - ((s - a) / a) ** 2, 0.0, None))
        s0, s1 = self.tail_taper_station_m, self.fluke_le_station_m
        w0 = 0.5 * self.width_m * _spheroid_profile(s0, self.length_m)
        frac = np.clip((s - s0) / (s1 - s0), 0.0, 1.0)
        taper = w0 + frac * (0.5 * self.peduncle_width_m - w0)
        return np.where(s > s0, np.minimum(sph, taper), sph)

    def hull_half_height_m(self, station_m: float) -> float:
        """Spheroid half-height at a station aft of the nose [m]."""
        return 0.5 * self.height_m * _spheroid_profile(station_m, self.length_m)


def _spheroid_profile(station_m: float, length_m: float) -> float:
    a = 0.5 * length_m
    xi = (station_m - a) / a
    return math.sqrt(max(0.0, 1.0 - xi * xi))


@dataclass(frozen=True)
class HullSegment:
    """Integrated hull properties of one body segment between two stations."""

    start_m: float  # station of the front end aft of the nose [m]
    end_m: float  # station of the aft end [m]
    centroid_m: float  # station of the lateral-area centroid [m]
    wetted_area_m2: float  # skin area [m²] (ellipse perimeter ≈ π(w/2 + h/2) per length)
    lateral_area_m2: float  # projected area seen from the side, ∫ h ds [m²]
    plan_area_m2: float  # projected area seen from above, ∫ w ds [m²]


def hull_segment(geom: Geometry, start_m: float, end_m: float, n: int = 200) -> HullSegment:
    """Integrate the spheroid hull between two stations (midpoint rule, n slices)."""
    ds = (end_m - start_m) / n
    s = start_m + ds * (np.arange(n) + 0.5)
    a = geom.spheroid_a_m
    prof = np.sqrt(np.clip(1.0 - ((s - a) / a) ** 2, 0.0, None))
    half_w = geom._half_widths(s)
    half_h = 0.5 * geom.height_m * prof
    lateral = float(np.sum(2.0 * half_h) * ds)
    plan = float(np.sum(2.0 * half_w) * ds)
    wetted = float(np.sum(math.pi * (half_w + half_h)) * ds)
    centroid = (
        float(np.sum(s * half_h) / np.sum(half_h)) if lateral > 0 else 0.5 * (start_m + end_m)
    )
    return HullSegment(start_m, end_m, centroid, wetted, lateral, plan)


def body_segments(geom: Geometry) -> tuple[HullSegment, ...]:
    """The 8 drag-carrying hull segments: head, links 1–6, and the peduncle of link 7."""
    edges = (0.0, *geom.joint_station_m, geom.fluke_le_station_m)
    return tuple(hull_segment(geom, s0, s1) for s0, s1 in itertools.pairwise(edges))
