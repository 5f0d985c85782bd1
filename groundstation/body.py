"""The body drawn link by link, from what the vehicle reports: its shape and servo mapping.

The ground station knows no robot. It reads the body's shape from the vehicle's ``VEH_*``
parameters (the number of body joints and each one's station, axis, hull width and servo
channel, the tail foil, the side fins; firmware_py/param_table.py) and turns the pulses of
SERVO_OUTPUT_RAW into joint angles with the vehicle's own servo mapping (``VEH_Jn_CH``,
``SRVn_TRIM``, ``SRVn_REV``, ``SRV_US_PER_DEG``): the inverse of the firmware's

    pwm = trim + s·k·θ   →   θ = s·(pwm − trim)/k     [deg],  s = −1 if reversed else +1.

These are the angles the vehicle *commands*; the servos follow them with their own lag.

The chain (docs/interface.md, "Joints"): the head carries the body frame (x forward,
y starboard, z down); the reported position is the GPS antenna's point on the head
(``VEH_ANT_NOSE`` aft of the nose), and the points below are measured from it. Body link k
hangs aft of joint Jk with frame R_k = R_{k−1}·Rot(a_k, θ_k), a_k = −z (up) for yaw joints
(positive swings the aft part to starboard) and +y for pitch joints (positive swings it
down); J(k+1) lies link-length aft of Jk along link k's x axis. The tail foil rides on the
last link: a horizontal fluke spans its y axis, a vertical caudal fin its z axis.

What is drawn (``drawing``): a top view in NED — the spine nose → J1…Jn → tail tip, the
hull's outline around it (at each spine station the reported hull width, an elliptic nose
ahead of J1 and a taper to the hull's end), the tail foil (a fluke's span across, a caudal
fin's chord along the link) and the side fins — so yaw bends show as bends and pitched
links as shortened ones; and a side view of the spine in the body's x–z plane, where the
pitch joints' heave shows. The side fins are drawn at their root and tip in the plane of the
body (their depth and their pitch about the span are not reported). A vehicle that reports
no shape is drawn as the paper's dolphin. tests/groundstation/test_body.py compares these
points with the plant's own link positions (``sitl_plant.kinematics``), which this module
never imports.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from firmware_py.body import body_shape_problem
from firmware_py.frame import DOLPHIN

FloatArray = npt.NDArray[np.float64]


def is_body_param(name: str) -> bool:
    """Does the drawing read this parameter (``dolphin-gcs record`` and ``web`` fetch them)?"""
    return name.startswith(("VEH_", "SRV"))


def body_param_names(values: Mapping[str, float]) -> tuple[str, ...]:
    """Every parameter the drawing reads, for the vehicle these values describe."""
    n_body = int(values.get("VEH_N_BODY", DOLPHIN.n_body))
    n_joints = int(values.get("VEH_NJOINT", DOLPHIN.n_joints))
    channels = [int(values.get(f"VEH_J{j}_CH", j)) for j in range(1, n_joints + 1)]
    per_body = ("STA", "AXIS", "W")
    return (
        "VEH_LENGTH",
        "VEH_WIDTH",
        "VEH_ANT_NOSE",
        "VEH_N_BODY",
        "VEH_NJOINT",
        "VEH_HULL_END",
        *(f"VEH_J{j}_{kind}" for j in range(1, n_body + 1) for kind in per_body),
        *(f"VEH_J{j}_CH" for j in range(1, n_joints + 1)),
        *(f"VEH_FLK_{kind}" for kind in ("LE", "SPAN", "CHORD", "VERT")),
        *(f"VEH_FLP_{kind}" for kind in ("LE", "SPAN", "CHORD", "ROOT")),
        "SRV_US_PER_DEG",
        *(f"SRV{n}_{kind}" for n in channels for kind in ("TRIM", "REV")),
    )


#: The paper's dolphin's (what a vehicle that reports no shape is drawn as)
BODY_PARAMS = body_param_names({})

_UP = np.array([0.0, 0.0, -1.0])  # yaw joints turn about the parent's −z
_STARBOARD = np.array([0.0, 1.0, 0.0])  # pitch joints about the parent's +y


def _tail(kind: str, default: float) -> float:
    t = DOLPHIN.tail_foil
    return default if t is None else float(getattr(t, kind))


@dataclass(frozen=True)
class BodyGeometry:
    """The body's shape [m]; stations are aft of the nose along the straight body. The
    defaults are the paper's dolphin's."""

    length_m: float = DOLPHIN.length_m
    width_m: float = DOLPHIN.width_m
    antenna_station_m: float = DOLPHIN.antenna_station_m  # the reported position's point
    joint_stations_m: tuple[float, ...] = DOLPHIN.joint_stations_m  # body joints
    yaw: tuple[bool, ...] = DOLPHIN.yaw[: DOLPHIN.n_body]  # body joints: yaw, else pitch
    joint_widths: tuple[float, ...] = DOLPHIN.joint_widths  # hull width at each ÷ width_m
    hull_end_m: float = DOLPHIN.hull_end_m
    fluke_le_m: float = _tail("le_station_m", DOLPHIN.hull_end_m)  # the tail foil
    fluke_span_m: float = _tail("span_m", 0.0)
    fluke_chord_m: float = _tail("chord_m", 0.0)
    fluke_vertical: bool = DOLPHIN.tail_foil is not None and DOLPHIN.tail_foil.vertical
    flipper_le_m: float = DOLPHIN.side_fin.le_station_m if DOLPHIN.side_fin else 0.0
    flipper_span_m: float = DOLPHIN.side_fin.span_m if DOLPHIN.side_fin else 0.0
    flipper_chord_m: float = DOLPHIN.side_fin.chord_m if DOLPHIN.side_fin else 0.0
    flipper_root_m: float = DOLPHIN.side_fin.root_y_m if DOLPHIN.side_fin else 0.0

    def __post_init__(self) -> None:
        n = len(self.joint_stations_m)
        problem = body_shape_problem(self.length_m, self.joint_stations_m, self.fluke_le_m)
        if len(self.yaw) != n or len(self.joint_widths) != n or problem:
            raise ValueError(problem or "one axis and one width per body joint")

    @classmethod
    def from_params(cls, values: Mapping[str, float]) -> BodyGeometry:
        """The shape from the vehicle's parameters; the paper robot's for any the vehicle
        did not report (and for its joints if it reports no VEH_N_BODY)."""
        d = cls()

        def get(name: str, default: float) -> float:
            return float(values.get(name, default))

        n = int(get("VEH_N_BODY", len(d.joint_stations_m)))
        same = n == len(d.joint_stations_m)

        def per_joint(kind: str, defaults: Sequence[float]) -> tuple[float, ...]:
            return tuple(
                get(f"VEH_J{j}_{kind}", defaults[j - 1] if same else math.nan)
                for j in range(1, n + 1)
            )

        return cls(
            length_m=get("VEH_LENGTH", d.length_m),
            width_m=get("VEH_WIDTH", d.width_m),
            antenna_station_m=get("VEH_ANT_NOSE", d.antenna_station_m),
            joint_stations_m=per_joint("STA", d.joint_stations_m),
            yaw=tuple(a == 0.0 for a in per_joint("AXIS", [0.0 if y else 1.0 for y in d.yaw])),
            joint_widths=per_joint("W", d.joint_widths),
            hull_end_m=get("VEH_HULL_END", d.hull_end_m),
            fluke_le_m=get("VEH_FLK_LE", d.fluke_le_m),
            fluke_span_m=get("VEH_FLK_SPAN", d.fluke_span_m),
            fluke_chord_m=get("VEH_FLK_CHORD", d.fluke_chord_m),
            fluke_vertical=bool(get("VEH_FLK_VERT", float(d.fluke_vertical))),
            flipper_le_m=get("VEH_FLP_LE", d.flipper_le_m),
            flipper_span_m=get("VEH_FLP_SPAN", d.flipper_span_m),
            flipper_chord_m=get("VEH_FLP_CHORD", d.flipper_chord_m),
            flipper_root_m=get("VEH_FLP_ROOT", d.flipper_root_m),
        )

    @property
    def n_body(self) -> int:
        return len(self.joint_stations_m)

    def half_width_m(self, station_m: float) -> float:
        """Hull half-width at a station [m], from the reported widths: an elliptic nose
        ahead of the first joint, linear between the joints, tapering to nothing at the
        hull's end."""
        st = self.joint_stations_m
        w = [self.width_m * fraction for fraction in self.joint_widths]
        if not 0.0 <= station_m <= self.hull_end_m:
            return 0.0
        if station_m < st[0]:
            xi = (st[0] - station_m) / st[0]
            return 0.5 * w[0] * math.sqrt(max(0.0, 1.0 - xi * xi))
        return 0.5 * float(np.interp(station_m, (*st, self.hull_end_m), (*w, 0.0)))


@dataclass(frozen=True)
class ServoMapping:
    """The vehicle's pulse ↔ angle mapping per joint (its VEH_Jn_CH and SRVn_* parameters)."""

    channels: tuple[int, ...] = DOLPHIN.channels  # each joint's servo channel
    trim_us: tuple[float, ...] = tuple(float(s.trim_us) for s in DOLPHIN.servos)
    reversed: tuple[bool, ...] = tuple(s.reversed for s in DOLPHIN.servos)
    us_per_deg: float = 10.0

    @classmethod
    def from_params(cls, values: Mapping[str, float]) -> ServoMapping:
        d = cls()
        n = int(values.get("VEH_NJOINT", len(d.channels)))
        channels = tuple(
            int(values.get(f"VEH_J{j}_CH", d.channels[j - 1] if j <= len(d.channels) else j))
            for j in range(1, n + 1)
        )
        return cls(
            channels=channels,
            trim_us=tuple(float(values.get(f"SRV{c}_TRIM", 1500.0)) for c in channels),
            reversed=tuple(bool(values.get(f"SRV{c}_REV", 0)) for c in channels),
            us_per_deg=float(values.get("SRV_US_PER_DEG", d.us_per_deg)),
        )

    def joint_deg(self, pwm_us: Sequence[float]) -> list[float]:
        """Joint angles [deg], one per joint in the vehicle's order, from the 16 channel
        pulses of SERVO_OUTPUT_RAW [µs]; a pulse of 0 (channel not driven) reads as 0°."""
        out = []
        for channel, trim, rev in zip(self.channels, self.trim_us, self.reversed, strict=True):
            pwm = pwm_us[channel - 1] if channel <= len(pwm_us) else 0
            sign = -1.0 if rev else 1.0
            out.append(0.0 if pwm == 0 else sign * (float(pwm) - trim) / self.us_per_deg)
        return out


def pwm_of(servo_output_raw: Any) -> list[float]:
    """The 16 pulses [µs] of a SERVO_OUTPUT_RAW message (channels 1–16; 0 where absent)."""
    return [float(getattr(servo_output_raw, f"servo{n}_raw", 0) or 0) for n in range(1, 17)]


def _rotation(axis: FloatArray, angle_rad: float) -> FloatArray:
    """Rodrigues: rotation by ``angle_rad`` about the unit ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    r: FloatArray = np.eye(3) + math.sin(angle_rad) * k + (1.0 - math.cos(angle_rad)) * (k @ k)
    return r


@dataclass(frozen=True)
class BodyPoints:
    """Points of the body from the reported position [m] (x forward, y starboard, z down),
    shape (…, 3)."""

    nose: FloatArray  # (3,)
    joints: FloatArray  # (n, 3) the body joints
    tail: FloatArray  # (3,) tail tip
    fluke_qc: FloatArray  # (3,) tail foil's quarter-chord point, mid-span
    fluke_tips: FloatArray  # (2, 3) its span's ends (a fluke's tips; a caudal fin's LE, TE)
    flipper_root: FloatArray  # (2, 3) left, right, at the quarter chord on the hull
    flipper_qc: FloatArray  # (2, 3) mid-span quarter-chord point
    flipper_tip: FloatArray  # (2, 3)
    spine_stations_m: tuple[float, ...]  # station of each spine point (nose, J1..Jn, tail)

    @property
    def spine(self) -> FloatArray:
        """(n + 2, 3): nose, the body joints, tail tip."""
        return np.vstack((self.nose, self.joints, self.tail))


def body_points(joint_rad: Sequence[float], geom: BodyGeometry) -> BodyPoints:
    """Where the body is, from the reported position, for joint angles [rad] in the
    vehicle's order (the body joints first; the fins turn about their span, which does not
    move their points)."""
    st = geom.joint_stations_m
    s0 = geom.antenna_station_m
    n = geom.n_body
    frame = np.eye(3)
    joints = np.empty((n, 3))
    joints[0] = (s0 - st[0], 0.0, 0.0)
    for k in range(1, n + 1):
        axis = _UP if geom.yaw[k - 1] else _STARBOARD
        frame = frame @ _rotation(axis, float(joint_rad[k - 1]))
        if k < n:
            joints[k] = joints[k - 1] - (st[k] - st[k - 1]) * frame[:, 0]
    forward, span_axis = frame[:, 0], frame[:, 2] if geom.fluke_vertical else frame[:, 1]
    tail = joints[-1] - (geom.length_m - st[-1]) * forward
    fluke_qc = joints[-1] - (geom.fluke_le_m + 0.25 * geom.fluke_chord_m - st[-1]) * forward
    if geom.fluke_vertical:  # seen from above a caudal fin is its chord, leading to trailing
        half = 0.25 * geom.fluke_chord_m * forward
        fluke_tips = np.vstack((fluke_qc + half, fluke_qc - 3.0 * half))
    else:
        half_span = 0.5 * geom.fluke_span_m * span_axis
        fluke_tips = np.vstack((fluke_qc - half_span, fluke_qc + half_span))
    flipper_station = geom.flipper_le_m + 0.25 * geom.flipper_chord_m
    x_flipper = s0 - flipper_station
    y_root = geom.flipper_root_m
    sides = np.array([-1.0, 1.0])[:, None]  # left (port), right (starboard)

    def flipper_at(y: float) -> FloatArray:
        return np.hstack((np.full((2, 1), x_flipper), sides * y, np.zeros((2, 1))))

    return BodyPoints(
        nose=np.array([s0, 0.0, 0.0]),
        joints=joints,
        tail=tail,
        fluke_qc=fluke_qc,
        fluke_tips=fluke_tips,
        flipper_root=flipper_at(y_root),
        flipper_qc=flipper_at(y_root + 0.5 * geom.flipper_span_m),
        flipper_tip=flipper_at(y_root + geom.flipper_span_m),
        spine_stations_m=(0.0, *st, geom.length_m),
    )


def to_ned(points_b: FloatArray, x_m: float, y_m: float, psi_rad: float) -> FloatArray:
    """Body points (…, 3) → NED north, east (…, 2) [m] for a vehicle at (x, y), heading ψ
    (the body's x axis is (cos ψ, sin ψ) in NED, its y axis (−sin ψ, cos ψ))."""
    c, s = math.cos(psi_rad), math.sin(psi_rad)
    xb, yb = points_b[..., 0], points_b[..., 1]
    return np.stack((x_m + c * xb - s * yb, y_m + s * xb + c * yb), axis=-1)


def hull_outline(
    spine_ne: FloatArray, stations_m: Sequence[float], geom: BodyGeometry, per_link: int = 4
) -> FloatArray:
    """The hull seen from above, a closed polygon (2m, 2) in NED [m]. Each link (the head
    and the segments between the spine points, straight by construction) is sampled at
    ``per_link`` points; each sample is moved by the hull's half-width at its station to
    starboard, then back along the port side. The direction at a sample is the chord through
    its neighbours, so a bend at a joint shows as one."""
    frac = np.arange(per_link) / per_link
    starts, ends = spine_ne[:-1], spine_ne[1:]
    points = (starts[:, None, :] + frac[None, :, None] * (ends - starts)[:, None, :]).reshape(-1, 2)
    points = np.vstack((points, spine_ne[-1]))
    st = np.asarray(stations_m, dtype=float)
    s = (st[:-1, None] + frac[None, :] * np.diff(st)[:, None]).reshape(-1)
    s = np.append(s, st[-1])
    n = len(points)
    ahead = points[np.maximum(np.arange(n) - 1, 0)]
    behind = points[np.minimum(np.arange(n) + 1, n - 1)]
    forward = ahead - behind
    forward /= np.maximum(np.linalg.norm(forward, axis=1, keepdims=True), 1e-12)
    starboard = np.column_stack((-forward[:, 1], forward[:, 0]))  # forward turned 90° right
    offset = np.array([geom.half_width_m(station) for station in s])[:, None] * starboard
    outline: FloatArray = np.vstack((points + offset, (points - offset)[::-1]))
    return outline


def _rounded(a: FloatArray) -> list[Any]:
    return np.round(a, 4).tolist()  # 0.1 mm: all a drawing needs, and a smaller message


def drawing(
    joint_deg: Sequence[float], geom: BodyGeometry, x_m: float, y_m: float, psi_rad: float
) -> dict[str, Any]:
    """The body as JSON-ready lines (the ``body`` field of docs/web.md): top view in NED
    [m] and side view in the body's axes from the reported position [m]; ``joint_deg`` one
    angle per joint in the vehicle's order (the body joints first). A vehicle without a
    tail foil or side fins has those lists empty."""
    pts = body_points(np.radians(np.asarray(joint_deg, dtype=float)), geom)
    spine = pts.spine

    def ned(p: FloatArray) -> list[Any]:
        return _rounded(to_ned(p, x_m, y_m, psi_rad))

    spine_ne = to_ned(spine, x_m, y_m, psi_rad)
    fluke = np.vstack((pts.fluke_tips[0], pts.fluke_qc, pts.fluke_tips[1]))
    flippers = [ned(np.vstack((pts.flipper_root[i], pts.flipper_tip[i]))) for i in (0, 1)]
    return {
        "spine": _rounded(spine_ne),
        "outline": _rounded(hull_outline(spine_ne, pts.spine_stations_m, geom)),
        "fluke": ned(fluke) if geom.fluke_span_m > 0.0 else [],
        "flippers": flippers if geom.flipper_span_m > 0.0 else [],
        "side": _rounded(spine[:, [0, 2]]),
    }
