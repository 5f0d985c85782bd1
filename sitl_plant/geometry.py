"""Geometry and mass of the swimmer, as the plant takes them from its vehicle file.

The vehicle file (`vehicles`, docs/vehicles.md) is the ONE table of dimensions, each number
with its source; `Geometry.from_vehicle` turns it into what the stages need. Stations are
measured aft from the nose along the straight body [m]; the body frame {b} (x forward,
y starboard, z down) has its origin at the hull's `origin_station_m` (the equivalent
spheroid's centre). The head link (nose to the first joint) carries the frame, the fins'
joints and the sensors: heading ψ is the head's.

Joints, in the file's order: first the body chain, head to tail (joint k moves hull link k,
k = 1..n_b; hull link 0 is the head), then the fins' joints (each turns a fin's link off the
head). The plant's frames are [head, the child link of joint 1, …, of joint n]: frame
1 + j moves with joint j (0-based). Hull segment k runs from joint k's station (the nose for
the head) to the next joint's (the hull's end for the last link).

The paper's dolphin (`vehicles.default()`): J1 yaw, J2 pitch, J3 yaw, J4 yaw, J5–J7 pitch,
J8/J9 the left/right flipper; link 7 carries the peduncle and the fluke.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

import vehicles


class Axis(IntEnum):
    """Joint axis in the parent link's frame (docs/interface.md, "Joints")."""

    YAW = 0  # about parent −z (up), right-handed: positive swings the aft part to starboard
    PITCH = 1  # about parent +y (starboard), right-handed: positive swings the aft part down


def helmbold_lift_slope(aspect_ratio: float) -> float:
    """Lift-curve slope dC_L/dα [1/rad] of a finite wing, Helmbold's equation.

    Valid from AR → 0 (slope → πAR/2, slender-wing theory) to AR → ∞ (→ 2π).
    """
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(aspect_ratio**2 + 4.0))


@dataclass(frozen=True)
class JointGeometry:
    """One joint as the plant sees it."""

    name: str
    axis: Axis
    station_m: float  # aft of the nose [m]
    lower_rad: float  # mechanical limits [rad]
    upper_rad: float
    body: bool  # a joint of the hull chain (else it turns a fin off the head)


@dataclass(frozen=True)
class LinkGeometry:
    """A hull link's own coefficients and, when given, its mass properties."""

    name: str
    cross_flow_cn: float  # C_n of its hull sections [-]
    reactive_strips: bool  # its Lighthill strips in the mass matrix
    mass_kg: float | None = None  # given mass, or None (uniform density over the hull)
    com_m: tuple[float, float, float] | None = None  # given CoM in its frame from its joint
    inertia_kg_m2: tuple[tuple[float, float, float], ...] | None = None  # about its CoM


@dataclass(frozen=True)
class FoilGeometry:
    """A lifting surface: where it rides, its planform and its static polar."""

    name: str
    kind: str
    frame: int  # the plant frame it rides on (0 the head; k hull link k; 1 + j fin joint j's)
    on_fin: bool  # on a fin's own link (pivot fixed on the head), else on a hull link's axis
    vertical: bool  # normal along its link's y (a caudal fin), else along z (a fluke, flipper)
    side: int  # −1 left (port), 0 centre, +1 right (starboard)
    le_station_m: float  # leading edge of the mean chord aft of the nose [m]
    span_m: float  # tip to tip (centre) or root to tip (side) [m]
    chord_m: float  # mean geometric chord [m]
    z_m: float  # a side foil's pivot below the centreline [m]
    lift_slope_per_rad: float  # dC_L/dα [1/rad]
    stall_rad: float  # static stall angle [rad]
    blend_per_rad: float  # stall blend sharpness M [1/rad]
    cd0: float  # zero-lift drag [-]
    span_efficiency: float  # Oswald e [-]
    cn90: float  # normal-force coefficient of the stalled foil as a flat plate [-]

    @property
    def area_m2(self) -> float:
        """Planform area S = span × mean chord [m²]."""
        return self.span_m * self.chord_m

    @property
    def aspect_ratio(self) -> float:
        """Aspect ratio AR = span² / S [-]."""
        return self.span_m**2 / self.area_m2

    @property
    def quarter_chord_station_m(self) -> float:
        return self.le_station_m + 0.25 * self.chord_m


@dataclass(frozen=True)
class Geometry:
    """Dimensions, mass, joints, links and foils. Units in the names; sources in the vehicle
    file (docs/plant.md for the dolphin's)."""

    name: str  # the vehicle's key ("dolphin")
    length_m: float  # overall length L [m]
    width_m: float  # largest hull width [m]
    height_m: float  # largest hull height [m]
    mass_kg: float  # total mass [kg]
    origin_station_m: float  # body-frame origin aft of the nose [m]
    hull_shape: str  # "spheroid" | "sections"
    hull_end_station_m: float  # where the hull ends (a tail foil may follow) [m]
    tail_taper_station_m: float | None  # spheroid: where the width taper starts [m]
    peduncle_width_m: float | None  # spheroid: the width at the hull's end [m]
    sections: tuple[tuple[float, float, float], ...]  # sections: (station, width, height) [m]
    form_factor: float | None  # 1 + k; None: Hoerner's from the fineness
    mass_distribution: str  # "uniform" | "given"
    joints: tuple[JointGeometry, ...]  # body chain first, then fins' joints
    links: tuple[LinkGeometry, ...]  # hull links, head to tail
    foils: tuple[FoilGeometry, ...]
    antenna_station_m: float  # GPS antenna (and compass) on the head, aft of the nose [m]

    @classmethod
    def from_vehicle(cls, v: vehicles.Vehicle) -> Geometry:
        """The plant's view of a (checked) vehicle file."""
        h = v.hull
        body, fins = v.body_joints, v.fin_joints
        if tuple(range(len(body))) + fins != tuple(range(v.n_joints)):
            raise ValueError("the plant takes the body chain's joints first, then the fins'")
        frame_of_link = {v.root.name: 0}
        for j, joint in enumerate(v.joints):
            frame_of_link[joint.child] = 1 + j
        fin_links = {v.joints[j].child for j in fins}
        foils = []
        for f in v.foils:
            slope = (
                helmbold_lift_slope(f.aspect_ratio)
                if f.lift_slope_per_rad == "helmbold"
                else float(f.lift_slope_per_rad)
            )
            foils.append(
                FoilGeometry(
                    name=f.name,
                    kind=f.kind,
                    frame=frame_of_link[f.link],
                    on_fin=f.link in fin_links,
                    vertical=f.orientation == "vertical",
                    side={"left": -1, "centre": 0, "right": 1}[f.side],
                    le_station_m=f.leading_edge_station_m,
                    span_m=f.span_m,
                    chord_m=f.chord_m,
                    z_m=f.z_m,
                    lift_slope_per_rad=slope,
                    stall_rad=math.radians(f.stall_deg),
                    blend_per_rad=f.stall_blend_per_rad,
                    cd0=f.zero_lift_drag,
                    span_efficiency=f.span_efficiency,
                    cn90=f.normal_force_90,
                )
            )
        links = []
        for name in v.hull_links:
            ln = v.link(name)
            links.append(
                LinkGeometry(
                    name=name,
                    cross_flow_cn=h.cross_flow_cn if ln.cross_flow_cn is None else ln.cross_flow_cn,
                    reactive_strips=(
                        h.reactive_strips if ln.reactive_strips is None else ln.reactive_strips
                    ),
                    mass_kg=ln.mass_kg,
                    com_m=ln.com_m,
                    inertia_kg_m2=ln.inertia_kg_m2,
                )
            )
        return cls(
            name=v.key,
            length_m=v.length_m,
            width_m=h.width_m,
            height_m=h.height_m,
            mass_kg=v.mass_kg,
            origin_station_m=h.origin_station_m,
            hull_shape=h.shape,
            hull_end_station_m=h.end_station_m,
            tail_taper_station_m=h.taper_start_station_m,
            peduncle_width_m=h.taper_end_width_m,
            sections=tuple((s.station_m, s.width_m, s.height_m) for s in h.sections),
            form_factor=None if h.form_factor == "hoerner" else float(h.form_factor),
            mass_distribution=h.mass_distribution,
            joints=tuple(
                JointGeometry(
                    name=j.name,
                    axis=Axis.YAW if j.axis == "yaw" else Axis.PITCH,
                    station_m=j.station_m,
                    lower_rad=math.radians(j.lower_deg),
                    upper_rad=math.radians(j.upper_deg),
                    body=i in body,
                )
                for i, j in enumerate(v.joints)
            ),
            links=tuple(links),
            foils=tuple(foils),
            antenna_station_m=v.sensors.gps_antenna_station_m,
        )

    # --- counts and the body chain ----------------------------------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def n_body_joints(self) -> int:
        return sum(j.body for j in self.joints)

    @property
    def joint_station_m(self) -> tuple[float, ...]:
        """Stations of the body chain's joints, head to tail [m]."""
        return tuple(j.station_m for j in self.joints if j.body)

    @property
    def body_joint_axes(self) -> tuple[Axis, ...]:
        return tuple(j.axis for j in self.joints if j.body)

    @property
    def tail_foil(self) -> FoilGeometry | None:
        """The foil on the last hull link (the fluke, a caudal fin), if there is one."""
        last = self.n_body_joints
        return next((f for f in self.foils if f.frame == last and not f.on_fin), None)

    # --- derived quantities (no new constants) ----------------------------------------------
    @property
    def antenna_x_b_m(self) -> float:
        """The antenna's position along the body x axis, from the body origin [m] (> 0)."""
        return self.origin_station_m - self.antenna_station_m

    @property
    def spheroid_a_m(self) -> float:
        """Semi-major axis a of the equivalent prolate spheroid [m] (= L/2)."""
        return 0.5 * self.length_m

    @property
    def spheroid_b_m(self) -> float:
        """Semi-minor axis b [m]: for a spheroid hull the mean of W/2 and H/2 (0.067 for the
        dolphin); for a table of sections, that of the spheroid of length L and the hull's
        volume (the same displaced water, hence the same Lamb factors' reference mass)."""
        if self.hull_shape == "spheroid":
            return 0.25 * (self.width_m + self.height_m)
        return math.sqrt(3.0 * hull_volume_m3(self) / (4.0 * math.pi * self.spheroid_a_m))

    def hull_half_width_m(self, station_m: float) -> float:
        """Hull half-width at a station aft of the nose [m]."""
        return float(self.half_widths(np.array([station_m]))[0])

    def hull_half_height_m(self, station_m: float) -> float:
        """Hull half-height at a station aft of the nose [m]."""
        return float(self.half_heights(np.array([station_m]))[0])

    def half_widths(self, s: np.ndarray) -> np.ndarray:
        """Half-widths at stations s [m]: the spheroid with its tapered tail stock, or the
        sections' table (linear between them)."""
        if self.hull_shape == "sections":
            return 0.5 * np.interp(s, self._stations, self._widths, left=0.0, right=0.0)
        a = self.spheroid_a_m
        sph = 0.5 * self.width_m * np.sqrt(np.clip(1.0 - ((s - a) / a) ** 2, 0.0, None))
        s0, w1 = self.tail_taper_station_m, self.peduncle_width_m
        if s0 is None or w1 is None:
            return sph
        s1 = self.hull_end_station_m
        w0 = 0.5 * self.width_m * _spheroid_profile(s0, self.length_m)
        frac = np.clip((s - s0) / (s1 - s0), 0.0, 1.0)
        taper = w0 + frac * (0.5 * w1 - w0)
        return np.where(s > s0, np.minimum(sph, taper), sph)

    def half_heights(self, s: np.ndarray) -> np.ndarray:
        """Half-heights at stations s [m]."""
        if self.hull_shape == "sections":
            return 0.5 * np.interp(s, self._stations, self._heights, left=0.0, right=0.0)
        a = self.spheroid_a_m
        prof = np.sqrt(np.clip(1.0 - ((s - a) / a) ** 2, 0.0, None))
        return 0.5 * self.height_m * prof

    @property
    def _stations(self) -> np.ndarray:
        return np.array([sec[0] for sec in self.sections])

    @property
    def _widths(self) -> np.ndarray:
        return np.array([sec[1] for sec in self.sections])

    @property
    def _heights(self) -> np.ndarray:
        return np.array([sec[2] for sec in self.sections])


@functools.cache
def _geometry_of(key: str) -> Geometry:
    return Geometry.from_vehicle(vehicles.load(key))


def default_geometry() -> Geometry:
    """The paper's dolphin (the default vehicle's file)."""
    return _geometry_of(vehicles.DEFAULT)


def geometry_of(vehicle: vehicles.Vehicle | str) -> Geometry:
    """The geometry of a vehicle or a shipped vehicle's name."""
    if isinstance(vehicle, str):
        return (
            _geometry_of(vehicle)
            if vehicle in vehicles.shipped()
            else Geometry.from_vehicle(vehicles.load(vehicle))
        )
    return Geometry.from_vehicle(vehicle)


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
    """Integrate the hull between two stations (midpoint rule, n slices)."""
    ds = (end_m - start_m) / n
    s = start_m + ds * (np.arange(n) + 0.5)
    half_w = geom.half_widths(s)
    half_h = geom.half_heights(s)
    lateral = float(np.sum(2.0 * half_h) * ds)
    plan = float(np.sum(2.0 * half_w) * ds)
    wetted = float(np.sum(math.pi * (half_w + half_h)) * ds)
    centroid = (
        float(np.sum(s * half_h) / np.sum(half_h)) if lateral > 0 else 0.5 * (start_m + end_m)
    )
    return HullSegment(start_m, end_m, centroid, wetted, lateral, plan)


def segment_edges(geom: Geometry) -> tuple[float, ...]:
    """Stations bounding the hull segments: the nose, the body joints, the hull's end."""
    return (0.0, *geom.joint_station_m, geom.hull_end_station_m)


def body_segments(geom: Geometry) -> tuple[HullSegment, ...]:
    """The drag-carrying hull segments, one per hull link: the head, links 1..n_b (the last
    one's ends where the hull does)."""
    return tuple(hull_segment(geom, s0, s1) for s0, s1 in itertools.pairwise(segment_edges(geom)))


def hull_volume_m3(geom: Geometry, n: int = 200) -> float:
    """The hull's volume, elliptic sections, segment by segment (midpoint rule) [m³]."""
    total = 0.0
    for s0, s1 in itertools.pairwise(segment_edges(geom)):
        ds = (s1 - s0) / n
        s = s0 + ds * (np.arange(n) + 0.5)
        total += float(np.sum(math.pi * geom.half_widths(s) * geom.half_heights(s)) * ds)
    return total
