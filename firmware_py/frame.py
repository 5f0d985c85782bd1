"""The vehicle's frame, as the firmware takes it at start-up (ArduPilot's frame class).

The firmware reads the vehicle file once (`dolphin-fw --vehicle FILE`): how many joints and
about which axis each turns, which servo channel drives each, which joints the CPG drives
and in what order (its chain topology), which of those steer (eq. 14) and which propel
(eq. 15), the body's length and shape — and the defaults of the parameters that depend on
them (``VEH_*``, ``CPG_*``, ``MAP_X*``, ``SRVn_*``; param_table.py). From then on the
vehicle is its parameters: a ground station draws the body from ``VEH_*`` and ``SRVn_*``
and the pulses of SERVO_OUTPUT_RAW alone (groundstation/body.py).

Joints are numbered 1..n in the vehicle file's order (the body chain first, head to tail,
then the fins' joints); ``MAP_Xn``, ``CPG_AMPn`` and ``VEH_Jn_*`` name joint n, ``SRVn_*``
servo channel n. The paper's dolphin (`DOLPHIN`): J1 yaw, J2 pitch, J3 yaw, J4 yaw, J5–J7
pitch, J8/J9 the left/right flipper on channels 1–9; the CPG drives J1–J7, eq. 14 steers
with J1, J3, J4 and eq. 15 scales J5–J7.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import vehicles
from vehicles.maneuvers import ManeuverStep, identification_programme


@dataclass(frozen=True)
class FoilShape:
    """A foil as the vehicle reports it for drawing (``VEH_FLK_*``, ``VEH_FLP_*``)."""

    le_station_m: float  # leading edge aft of the nose [m]
    span_m: float  # tip to tip (tail foil) or root to tip (one side fin) [m]
    chord_m: float  # mean chord [m]
    vertical: bool = False  # a caudal fin (normal sideways), else horizontal (a fluke)
    root_y_m: float = 0.0  # a side fin's root from the centreline: the hull's side [m]


@dataclass(frozen=True)
class ServoDefaults:
    """A channel's ``SRVn_*`` defaults, from the vehicle file."""

    min_us: int
    trim_us: int
    max_us: int
    reversed: bool
    slew_dps: float


@dataclass(frozen=True)
class Frame:
    """The vehicle's structure and the defaults of its vehicle-dependent parameters."""

    name: str  # the vehicle's key ("dolphin")
    n_joints: int
    channels: tuple[int, ...]  # servo channel of each joint (1–16), in joint order
    yaw: tuple[bool, ...]  # per joint: turns about the parent's −z (else about +y)
    n_body: int  # joints 1..n_body form the body chain; the rest turn fins
    gait_joints: tuple[int, ...]  # joint indices (0-based) the CPG drives, head to tail
    steering: tuple[int, ...]  # positions in gait_joints of the joints eq. 14 offsets
    propulsion: tuple[int, ...]  # positions in gait_joints of the joints eq. 15 scales
    # -- defaults of the parameters ------------------------------------------------------
    length_m: float  # L, nose to tail tip [m] (VEH_LENGTH)
    width_m: float  # largest hull width [m] (VEH_WIDTH)
    antenna_station_m: float  # the fix's point aft of the nose [m] (VEH_ANT_NOSE)
    joint_stations_m: tuple[float, ...]  # body joints aft of the nose [m] (VEH_Jn_STA)
    joint_widths: tuple[float, ...]  # hull width at each body joint ÷ width_m [-] (VEH_Jn_W)
    hull_end_m: float  # where the hull ends [m] (VEH_HULL_END)
    tail_foil: FoilShape | None  # the fluke or caudal fin on the last link (VEH_FLK_*)
    side_fin: FoilShape | None  # one of the side fins, flippers or pectorals (VEH_FLP_*)
    frequency_hz: float  # CPG_FREQ
    frequency_max_hz: float
    phase_lag_deg: float  # CPG_LAG
    coupling_per_s: float  # CPG_COUPLING
    amplitude_gain_per_s: float  # CPG_AMP_GAIN
    offset_gain_per_s: float  # CPG_OFS_GAIN
    amplitude_deg: tuple[float, ...]  # per gait joint (CPG_AMPn)
    amplitude_max_deg: float
    steering_offset_deg: tuple[float, ...]  # per steering joint (MAP_Xn)
    steering_offset_max_deg: float
    lookahead_body_lengths: float  # LOS_DELTA_L
    loop_hz: int  # SCHED_LOOP_HZ
    servos: tuple[ServoDefaults, ...]  # per joint (SRVn_* of its channel)
    parameters: dict[str, float] = field(default_factory=dict)  # the file's other defaults
    # what mode SYSID flies (vehicles/maneuvers.py)
    programme: tuple[ManeuverStep, ...] = ()

    @classmethod
    def from_vehicle(cls, v: vehicles.Vehicle) -> Frame:
        """The frame of a (checked) vehicle file."""
        names = [j.name for j in v.joints]
        gait = tuple(names.index(n) for n in v.gait.joints)
        body = v.body_joints
        tail = next((f for f in v.foils if f.link == v.hull_links[-1] and f.side == "centre"), None)
        side = next((f for f in v.foils if f.side != "centre"), None)

        def shape(f: vehicles.Foil | None) -> FoilShape | None:
            if f is None:
                return None
            root = 0.0
            if f.side != "centre":
                root = v.hull.half_width_m(f.quarter_chord_station_m, v.length_m)
            return FoilShape(
                f.leading_edge_station_m, f.span_m, f.chord_m, f.orientation == "vertical", root
            )

        stations = tuple(v.joints[i].station_m for i in body)
        return cls(
            name=v.key,
            n_joints=v.n_joints,
            channels=v.channels,
            yaw=tuple(j.axis == "yaw" for j in v.joints),
            n_body=len(body),
            gait_joints=gait,
            steering=tuple(v.gait.joints.index(n) for n in v.control.steering_joints),
            propulsion=tuple(v.gait.joints.index(n) for n in v.control.propulsion_joints),
            length_m=v.length_m,
            width_m=v.hull.width_m,
            antenna_station_m=v.sensors.gps_antenna_station_m,
            joint_stations_m=stations,
            joint_widths=tuple(
                round(2.0 * v.hull.half_width_m(s, v.length_m) / v.hull.width_m, 4)
                for s in stations
            ),
            hull_end_m=v.hull.end_station_m,
            tail_foil=shape(tail),
            side_fin=shape(side),
            frequency_hz=v.gait.frequency_hz,
            frequency_max_hz=v.gait.frequency_max_hz,
            phase_lag_deg=v.gait.phase_lag_deg,
            coupling_per_s=v.gait.coupling_per_s,
            amplitude_gain_per_s=v.gait.amplitude_gain_per_s,
            offset_gain_per_s=v.gait.offset_gain_per_s,
            amplitude_deg=v.gait.amplitude_deg,
            amplitude_max_deg=v.gait.amplitude_max_deg,
            steering_offset_deg=v.control.steering_offset_deg,
            steering_offset_max_deg=v.control.steering_offset_max_deg,
            lookahead_body_lengths=v.control.lookahead_body_lengths,
            loop_hz=v.control.control_rate_hz,
            servos=tuple(
                ServoDefaults(
                    j.servo.min_us,
                    j.servo.trim_us,
                    j.servo.max_us,
                    j.servo.reversed,
                    j.servo.slew_deg_s,
                )
                for j in v.joints
            ),
            parameters=dict(v.parameters),
            programme=identification_programme(v),
        )

    @property
    def n_gait(self) -> int:
        return len(self.gait_joints)

    def joint_number(self, gait_position: int) -> int:
        """The joint number (1-based) of the gait joint at ``gait_position``."""
        return self.gait_joints[gait_position] + 1

    @property
    def gait_numbers(self) -> tuple[int, ...]:
        """Joint numbers of the gait joints (CPG_AMPn's n), head to tail."""
        return tuple(j + 1 for j in self.gait_joints)

    @property
    def steering_numbers(self) -> tuple[int, ...]:
        """Joint numbers of the steering joints (MAP_Xn's n)."""
        return tuple(self.joint_number(k) for k in self.steering)


def load_frame(name_or_path: str = vehicles.DEFAULT) -> Frame:
    """The frame of a shipped vehicle or a vehicle file (raises vehicles.VehicleFileError)."""
    return Frame.from_vehicle(vehicles.load(name_or_path))


DOLPHIN = load_frame()  # the paper's robot, the default
