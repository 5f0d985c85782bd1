"""The body drawn link by link, from what the vehicle reports: its shape and servo mapping.

The ground station knows no robot. It reads the body's shape from the vehicle's ``VEH_*``
parameters (stations aft of the nose, fluke, flippers; ``firmware_py/body.py``) and turns
the pulses of SERVO_OUTPUT_RAW into joint angles with the vehicle's own servo mapping
(``SRVn_TRIM``, ``SRVn_REV``, ``SRV_US_PER_DEG``): the inverse of the firmware's

    pwm = trim + s·k·θ   →   θ = s·(pwm − trim)/k     [deg],  s = −1 if reversed else +1.

These are the angles the vehicle *commands*; the servos follow them with their own lag.

The chain (docs/interface.md, "Joints"): the head carries the body frame {b} (x forward,
y starboard, z down), whose origin — the reported position — is the mid-length station
L/2. Link k hangs aft of joint Jk with frame R_k = R_{k−1}·Rot(a_k, θ_k), a_k = −z (up)
for the yaw joints J1, J3, J4 (positive swings the aft part to starboard) and +y for the
pitch joints J2, J5, J6, J7 (positive swings it down); J(k+1) lies link-length aft of Jk
along link k's x axis. The fluke rides on link 7, its span along link 7's y axis.

What is drawn (``drawing``): a top view in NED — the spine nose → J1…J7 → tail tip, the
hull's outline around it (at each spine point the half-width of a spheroid of VEH_LENGTH ×
VEH_WIDTH, across the local direction), the fluke's span and the two flippers — so yaw
bends show as bends and pitched links as shortened ones; and
a side view of the spine in the body's x–z plane, where the pitch joints' heave shows.
The flippers are drawn at their root and tip in the plane of the body (their depth and
their pitch about the span are not reported). tests/groundstation/test_body.py compares
these points with the plant's own link positions (``sitl_plant.kinematics``), which this
module never imports.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from firmware_py import body as defaults
from firmware_py.joints import N_BODY_JOINTS, N_JOINTS, YAW_JOINTS

FloatArray = npt.NDArray[np.float64]

JOINT_STATION_PARAMS = tuple(f"VEH_J{j}_STA" for j in range(1, N_BODY_JOINTS + 1))
SHAPE_PARAMS = (
    "VEH_LENGTH",
    "VEH_WIDTH",
    *JOINT_STATION_PARAMS,
    "VEH_FLK_LE",
    "VEH_FLK_SPAN",
    "VEH_FLK_CHORD",
    "VEH_FLP_LE",
    "VEH_FLP_SPAN",
    "VEH_FLP_CHORD",
)
SERVO_PARAMS = (
    "SRV_US_PER_DEG",
    *(f"SRV{n}_{kind}" for n in range(1, N_JOINTS + 1) for kind in ("TRIM", "REV")),
)
#: Every parameter the drawing reads (``dolphin-gcs record`` and ``web`` fetch them).
BODY_PARAMS = SHAPE_PARAMS + SERVO_PARAMS

_UP = np.array([0.0, 0.0, -1.0])  # yaw joints turn about the parent's −z
_STARBOARD = np.array([0.0, 1.0, 0.0])  # pitch joints about the parent's +y


@dataclass(frozen=True)
class BodyGeometry:
    """The body's shape [m]; stations are aft of the nose along the straight body."""

    length_m: float = defaults.BODY_LENGTH_M
    width_m: float = defaults.BODY_WIDTH_M
    joint_stations_m: tuple[float, ...] = defaults.JOINT_STATIONS_M
    fluke_le_m: float = defaults.FLUKE_LE_STATION_M
    fluke_span_m: float = defaults.FLUKE_SPAN_M
    fluke_chord_m: float = defaults.FLUKE_CHORD_M
    flipper_le_m: float = defaults.FLIPPER_LE_STATION_M
    flipper_span_m: float = defaults.FLIPPER_SPAN_M
    flipper_chord_m: float = defaults.FLIPPER_CHORD_M

    def __post_init__(self) -> None:
        problem = defaults.body_shape_problem(self.length_m, self.joint_stations_m, self.fluke_le_m)
        if len(self.joint_stations_m) != N_BODY_JOINTS or problem:
            raise ValueError(problem or f"need {N_BODY_JOINTS} joint stations")

    @classmethod
    def from_params(cls, values: Mapping[str, float]) -> BodyGeometry:
        """The shape from the vehicle's parameters; the paper robot's value for any the
        vehicle did not report."""
        d = cls()

        def get(name: str, default: float) -> float:
            return float(values.get(name, default))

        return cls(
            length_m=get("VEH_LENGTH", d.length_m),
            width_m=get("VEH_WIDTH", d.width_m),
            joint_stations_m=tuple(
                get(n, s) for n, s in zip(JOINT_STATION_PARAMS, d.joint_stations_m, strict=True)
            ),
            fluke_le_m=get("VEH_FLK_LE", d.fluke_le_m),
            fluke_span_m=get("VEH_FLK_SPAN", d.fluke_span_m),
            fluke_chord_m=get("VEH_FLK_CHORD", d.fluke_chord_m),
            flipper_le_m=get("VEH_FLP_LE", d.flipper_le_m),
            flipper_span_m=get("VEH_FLP_SPAN", d.flipper_span_m),
            flipper_chord_m=get("VEH_FLP_CHORD", d.flipper_chord_m),
        )

    @property
    def origin_station_m(self) -> float:
        """Station of the body-frame origin, the reported position [m]: L/2."""
        return 0.5 * self.length_m

    def half_width_m(self, station_m: float) -> float:
        """Hull half-width at a station [m]: the spheroid of length L and width W."""
        a = 0.5 * self.length_m
        xi = (station_m - a) / a
        return 0.5 * self.width_m * math.sqrt(max(0.0, 1.0 - xi * xi))


@dataclass(frozen=True)
class ServoMapping:
    """The vehicle's pulse ↔ angle mapping per channel 1..9 (its SRVn_* parameters)."""

    trim_us: tuple[float, ...] = (1500.0,) * N_JOINTS
    reversed: tuple[bool, ...] = (False,) * N_JOINTS
    us_per_deg: float = 10.0

    @classmethod
    def from_params(cls, values: Mapping[str, float]) -> ServoMapping:
        d = cls()
        return cls(
            trim_us=tuple(
                float(values.get(f"SRV{n}_TRIM", d.trim_us[n - 1])) for n in range(1, N_JOINTS + 1)
            ),
            reversed=tuple(bool(values.get(f"SRV{n}_REV", 0)) for n in range(1, N_JOINTS + 1)),
            us_per_deg=float(values.get("SRV_US_PER_DEG", d.us_per_deg)),
        )

    def joint_deg(self, pwm_us: Sequence[float]) -> list[float]:
        """Joint angles J1..J9 [deg] from 9 pulses [µs]; a pulse of 0 (channel not driven)
        reads as 0°."""
        out = []
        for pwm, trim, rev in zip(pwm_us, self.trim_us, self.reversed, strict=True):
            sign = -1.0 if rev else 1.0
            out.append(0.0 if pwm == 0 else sign * (float(pwm) - trim) / self.us_per_deg)
        return out


def pwm_of(servo_output_raw: Any) -> list[float]:
    """The 9 pulses [µs] of a SERVO_OUTPUT_RAW message (channels 1–9)."""
    return [float(getattr(servo_output_raw, f"servo{n}_raw", 0) or 0) for n in range(1, 10)]


def _rotation(axis: FloatArray, angle_rad: float) -> FloatArray:
    """Rodrigues: rotation by ``angle_rad`` about the unit ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    r: FloatArray = np.eye(3) + math.sin(angle_rad) * k + (1.0 - math.cos(angle_rad)) * (k @ k)
    return r


@dataclass(frozen=True)
class BodyPoints:
    """Points of the body in {b} [m] (x forward, y starboard, z down), shape (…, 3)."""

    nose: FloatArray  # (3,)
    joints: FloatArray  # (7, 3) J1..J7
    tail: FloatArray  # (3,) tail tip
    fluke_qc: FloatArray  # (3,) fluke quarter-chord point, mid-span
    fluke_tips: FloatArray  # (2, 3) left, right
    flipper_root: FloatArray  # (2, 3) left, right, at the quarter chord on the hull
    flipper_qc: FloatArray  # (2, 3) mid-span quarter-chord point
    flipper_tip: FloatArray  # (2, 3)
    spine_stations_m: tuple[float, ...]  # station of each spine point (nose, J1..J7, tail)

    @property
    def spine(self) -> FloatArray:
        """(9, 3): nose, J1..J7, tail tip."""
        return np.vstack((self.nose, self.joints, self.tail))


def body_points(joint_rad: Sequence[float], geom: BodyGeometry) -> BodyPoints:
    """Where the body is, in {b}, for joint angles J1..J9 [rad] (J8/J9 are not used: the
    flippers turn about their span, which does not move their points)."""
    st = geom.joint_stations_m
    s0 = geom.origin_station_m
    frame = np.eye(3)
    joints = np.empty((N_BODY_JOINTS, 3))
    joints[0] = (s0 - st[0], 0.0, 0.0)
    for k in range(1, N_BODY_JOINTS + 1):
        axis = _UP if k in YAW_JOINTS else _STARBOARD
        frame = frame @ _rotation(axis, float(joint_rad[k - 1]))
        if k < N_BODY_JOINTS:
            joints[k] = joints[k - 1] - (st[k] - st[k - 1]) * frame[:, 0]
    forward7, span7 = frame[:, 0], frame[:, 1]
    tail = joints[-1] - (geom.length_m - st[-1]) * forward7
    fluke_qc = joints[-1] - (geom.fluke_le_m + 0.25 * geom.fluke_chord_m - st[-1]) * forward7
    half_span = 0.5 * geom.fluke_span_m * span7
    flipper_station = geom.flipper_le_m + 0.25 * geom.flipper_chord_m
    x_flipper = s0 - flipper_station
    y_root = geom.half_width_m(flipper_station)
    sides = np.array([-1.0, 1.0])[:, None]  # left (port), right (starboard)

    def flipper_at(y: float) -> FloatArray:
        return np.hstack((np.full((2, 1), x_flipper), sides * y, np.zeros((2, 1))))

    return BodyPoints(
        nose=np.array([s0, 0.0, 0.0]),
        joints=joints,
        tail=tail,
        fluke_qc=fluke_qc,
        fluke_tips=np.vstack((fluke_qc - half_span, fluke_qc + half_span)),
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
    [m] and side view in {b} [m]."""
    pts = body_points(np.radians(np.asarray(joint_deg, dtype=float)), geom)
    spine = pts.spine

    def ned(p: FloatArray) -> list[Any]:
        return _rounded(to_ned(p, x_m, y_m, psi_rad))

    spine_ne = to_ned(spine, x_m, y_m, psi_rad)
    return {
        "spine": _rounded(spine_ne),
        "outline": _rounded(hull_outline(spine_ne, pts.spine_stations_m, geom)),
        "fluke": ned(np.vstack((pts.fluke_tips[0], pts.fluke_qc, pts.fluke_tips[1]))),
        "flippers": [ned(np.vstack((pts.flipper_root[i], pts.flipper_tip[i]))) for i in (0, 1)],
        "side": _rounded(spine[:, [0, 2]]),
    }
