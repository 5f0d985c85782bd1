"""A vehicle as the loader returns it: frozen dataclasses, SI units named in every field.

Stations are distances aft of the nose along the straight body [m]; link frames follow the
body frame's convention (x forward, y starboard, z down). The joints are given as a tree;
`Vehicle.body_joints` is the chain of hull links from the head to the tail and
`Vehicle.fin_joints` the joints that turn a fin's link off the head (the only other kind the
plant models). Joint order everywhere is the order of the file's ``[[joints]]``: joint 1 is
the first, and its servo channel is its own (``Servo.channel``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Servo:
    """A joint's servo: its own characteristic (the plant's) and the controller's map."""

    channel: int  # SERVO_OUTPUT_RAW channel 1–16
    speed_limit_deg_s: float  # no-load slew limit [deg/s]
    bandwidth_radps: float  # natural frequency ω_n of the position loop [rad/s]
    damping_ratio: float  # ζ [-]
    centre_us: float  # the servo's pulse at 0° [µs]
    deg_per_us: float  # the servo's gain [deg/µs]
    min_us: int  # controller: lowest pulse (SRVn_MIN) [µs]
    trim_us: int  # controller: pulse at 0° (SRVn_TRIM) [µs]
    max_us: int  # controller: highest pulse (SRVn_MAX) [µs]
    reversed: bool  # controller: SRVn_REV
    slew_deg_s: float  # controller: SRVn_SLEW, 0 = none [deg/s]


@dataclass(frozen=True)
class Joint:
    """A revolute joint of the tree."""

    name: str
    parent: str  # link name
    child: str  # link name
    axis: str  # "yaw" (about the parent's −z) | "pitch" (about its +y)
    station_m: float  # aft of the nose [m]
    lower_deg: float  # lowest angle [deg]
    upper_deg: float  # highest angle [deg]
    servo: Servo


@dataclass(frozen=True)
class Link:
    """A rigid link: a hull segment of the chain, or a fin's link."""

    name: str
    hull: bool
    mass_kg: float | None = None  # given (mass_distribution "given"), else derived
    com_m: tuple[float, float, float] | None = None  # in its frame from its joint [m]
    inertia_kg_m2: tuple[tuple[float, float, float], ...] | None = None  # about its CoM
    cross_flow_cn: float | None = None  # None: the hull's
    reactive_strips: bool | None = None  # None: the hull's


@dataclass(frozen=True)
class Section:
    station_m: float  # aft of the nose [m]
    width_m: float  # [m]
    height_m: float  # [m]


@dataclass(frozen=True)
class Hull:
    """The body's shape and its hydrodynamics."""

    shape: str  # "spheroid" | "sections"
    width_m: float  # largest width [m]
    height_m: float  # largest height [m]
    end_station_m: float  # where the hull ends [m]
    origin_station_m: float  # body-frame origin aft of the nose [m]
    cross_flow_cn: float  # C_n [-]
    form_factor: float | str  # 1 + k [-] or "hoerner"
    reactive_strips: bool
    mass_distribution: str  # "uniform" | "given"
    taper_start_station_m: float | None = None  # spheroid only [m]
    taper_end_width_m: float | None = None  # spheroid only [m]
    sections: tuple[Section, ...] = ()  # "sections" only

    def half_width_m(self, station_m: float, length_m: float) -> float:
        """Half the hull's width at a station [m] (0 outside the hull)."""
        if not 0.0 <= station_m <= self.end_station_m:
            return 0.0
        if self.shape == "sections":
            return 0.5 * _interpolate(self.sections, station_m, "width_m")
        half = 0.5 * self.width_m * spheroid_profile(station_m, length_m)
        s0, w1 = self.taper_start_station_m, self.taper_end_width_m
        if s0 is None or w1 is None or station_m <= s0:
            return half
        w0 = 0.5 * self.width_m * spheroid_profile(s0, length_m)
        frac = min(max((station_m - s0) / (self.end_station_m - s0), 0.0), 1.0)
        return min(half, w0 + frac * (0.5 * w1 - w0))

    def half_height_m(self, station_m: float, length_m: float) -> float:
        """Half the hull's height at a station [m] (0 outside the hull)."""
        if not 0.0 <= station_m <= self.end_station_m:
            return 0.0
        if self.shape == "sections":
            return 0.5 * _interpolate(self.sections, station_m, "height_m")
        return 0.5 * self.height_m * spheroid_profile(station_m, length_m)

    def volume_m3(self, length_m: float, slices: int = 2000) -> float:
        """The hull's volume, elliptic sections (midpoint rule) [m³]."""
        ds = self.end_station_m / slices
        total = 0.0
        for i in range(slices):
            s = (i + 0.5) * ds
            total += math.pi * self.half_width_m(s, length_m) * self.half_height_m(s, length_m)
        return total * ds


def spheroid_profile(station_m: float, length_m: float) -> float:
    """√(1 − ξ²), ξ = (s − L/2)/(L/2): a prolate spheroid's radius over its largest [-]."""
    a = 0.5 * length_m
    xi = (station_m - a) / a
    return math.sqrt(max(0.0, 1.0 - xi * xi))


def _interpolate(sections: tuple[Section, ...], station_m: float, what: str) -> float:
    for lo, hi in itertools.pairwise(sections):
        if lo.station_m <= station_m <= hi.station_m:
            span = hi.station_m - lo.station_m
            frac = 0.0 if span == 0.0 else (station_m - lo.station_m) / span
            a, b = getattr(lo, what), getattr(hi, what)
            return float(a + frac * (b - a))
    return 0.0


@dataclass(frozen=True)
class Foil:
    """A lifting surface on a link."""

    name: str
    kind: str  # fluke | caudal_fin | flipper | pectoral_fin | dorsal_fin
    link: str
    orientation: str  # "horizontal" (normal along the link's z) | "vertical" (along its y)
    side: str  # "centre" | "left" | "right"
    leading_edge_station_m: float  # [m]
    span_m: float  # [m]
    chord_m: float  # mean geometric chord [m]
    z_m: float  # a side foil's pivot below the centreline [m]
    lift_slope_per_rad: float | str  # [1/rad] or "helmbold"
    stall_deg: float  # [deg]
    stall_blend_per_rad: float  # [1/rad]
    zero_lift_drag: float  # C_D0 [-]
    span_efficiency: float  # e [-]
    normal_force_90: float  # C_N90 [-]
    actuated_by: str | None  # joint name, or None

    @property
    def area_m2(self) -> float:
        """Planform area S = span × mean chord [m²]."""
        return self.span_m * self.chord_m

    @property
    def aspect_ratio(self) -> float:
        """AR = span² / S [-]."""
        return self.span_m**2 / self.area_m2

    @property
    def quarter_chord_station_m(self) -> float:
        return self.leading_edge_station_m + 0.25 * self.chord_m


@dataclass(frozen=True)
class Gait:
    joints: tuple[str, ...]  # CPG joints, head to tail
    frequency_hz: float
    frequency_max_hz: float
    phase_lag_deg: float
    coupling_per_s: float
    amplitude_gain_per_s: float
    offset_gain_per_s: float
    amplitude_deg: tuple[float, ...]  # per gait joint
    amplitude_max_deg: float
    validation_frequencies_hz: tuple[float, ...]  # what `dolphin-plant validate` sweeps
    validation_fit_range_hz: tuple[float, float]  # where speed must be linear in f


@dataclass(frozen=True)
class Control:
    steering_joints: tuple[str, ...]
    steering_offset_deg: tuple[float, ...]
    steering_offset_max_deg: float
    propulsion_joints: tuple[str, ...]
    lookahead_body_lengths: float
    control_rate_hz: int  # the controller's loop and the servos' command rate [Hz]


@dataclass(frozen=True)
class Sensors:
    gps_antenna_link: str
    gps_antenna_station_m: float
    imu_link: str
    imu_station_m: float


@dataclass(frozen=True)
class Trim:
    """The 6-DOF model's ballast ([trim]): its mass ρ V (1 − buoyancy_margin) of the hull it
    displaces, every link's centre of gravity ballast_below_m below its centre of buoyancy."""

    buoyancy_margin: float
    ballast_below_m: float


@dataclass(frozen=True)
class Reference:
    """A published measurement of the real robot, and how close the model must come."""

    quantity: str  # speed | stride | strouhal | turning_diameter | cost_of_transport
    unit: str
    citation: str
    value: float | None = None
    range: tuple[float, float] | None = None
    frequency_hz: float | None = None
    tolerance_pct: float | None = None
    note: str = ""

    def describe(self) -> str:
        what = (
            f"{self.value:g}" if self.value is not None else "{:g}–{:g}".format(*self.range or ())
        )
        at = f" at {self.frequency_hz:g} Hz" if self.frequency_hz is not None else ""
        return f"{self.quantity} {what} {self.unit}{at}"


@dataclass(frozen=True)
class Vehicle:
    """One swimmer, as its file describes it (`vehicles.load`)."""

    name: str
    family: str
    description: str
    length_m: float
    mass_kg: float
    displaced_volume_m3: float
    centre_of_gravity_m: tuple[float, float, float]
    centre_of_buoyancy_m: tuple[float, float, float]
    hull: Hull
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    foils: tuple[Foil, ...]
    gait: Gait
    control: Control
    sensors: Sensors
    references: tuple[Reference, ...]
    parameters: dict[str, float] = field(default_factory=dict)
    # [identification]: the bounds a fit may move each named coefficient within
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    trim: Trim | None = None  # [trim]: the 6-DOF model's ballast; None: as the file's masses
    source: Path | None = None  # the file it was read from
    key: str = ""  # the shipped name ("dolphin"), or the file's stem

    # -- the structure the plant and the firmware build on --------------------------------
    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def joint_index(self, name: str) -> int:
        """0-based index of a joint in file order."""
        for i, joint in enumerate(self.joints):
            if joint.name == name:
                return i
        raise KeyError(name)

    def link(self, name: str) -> Link:
        for link in self.links:
            if link.name == name:
                return link
        raise KeyError(name)

    @property
    def root(self) -> Link:
        """The head: the one link that no joint moves."""
        children = {j.child for j in self.joints}
        return next(link for link in self.links if link.name not in children)

    @property
    def body_joints(self) -> tuple[int, ...]:
        """Indices of the joints of the hull chain, head to tail."""
        by_parent = {j.parent: i for i, j in enumerate(self.joints) if self.link(j.child).hull}
        out: list[int] = []
        name = self.root.name
        while name in by_parent:
            out.append(by_parent[name])
            name = self.joints[by_parent[name]].child
        return tuple(out)

    @property
    def fin_joints(self) -> tuple[int, ...]:
        """Indices of the joints that turn a fin's link (not a hull link)."""
        return tuple(i for i, j in enumerate(self.joints) if not self.link(j.child).hull)

    @property
    def hull_links(self) -> tuple[str, ...]:
        """The hull chain's links, head to tail."""
        return (self.root.name, *(self.joints[i].child for i in self.body_joints))

    @property
    def channels(self) -> tuple[int, ...]:
        """Servo channel of each joint, in joint order."""
        return tuple(j.servo.channel for j in self.joints)
