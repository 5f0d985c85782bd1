"""The parameter table: every tunable of the firmware, declared once.

Angles are given in degrees here (what users type and see) and converted to radians in one
place, ``firmware_py.config``. Names are MAVLink param_ids (≤ 16 characters) and are never
reused for a different meaning. The groups that depend on the vehicle (its joints, servos,
gait and shape) are built from its frame (firmware_py/frame.py), with the vehicle file's
values as their defaults; docs/parameters.md is the dolphin's table, generated from it
(``python -m firmware_py.param_table``); a test keeps the two equal.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace

from firmware_py.frame import DOLPHIN, Frame
from firmware_py.param_shape import body_shape
from firmware_py.params import ParamDef, ParamStore, ParamType

F, INT = ParamType.FLOAT, ParamType.INT
P = ParamDef


def vehicle_and_loop(frame: Frame) -> tuple[ParamDef, ...]:
    return (
        P("VEH_LENGTH", F, frame.length_m, "m", 0.1, 10.0, "Body length L, nose to tail tip"),
        P(
            "VEH_ANT_NOSE",
            F,
            frame.antenna_station_m,
            "m",
            0.0,
            10.0,
            "The position fix's point (GPS antenna) aft of the nose",
        ),
        P(
            "EST_TYPE",
            INT,
            1,
            "",
            0,
            1,
            "Estimator: 0 = measurements as they come (truth feedback), 1 = EKF",
        ),
        P(
            "SCHED_LOOP_HZ",
            INT,
            frame.loop_hz,
            "Hz",
            10,
            400,
            "Control loop rate; read once at start",
        ),
    )


def guidance(frame: Frame) -> tuple[ParamDef, ...]:
    return (
        P(
            "LOS_DELTA_L",
            F,
            frame.lookahead_body_lengths,
            "L",
            0.25,
            10.0,
            "Look-ahead distance Δ in body lengths",
        ),
        *GUIDANCE,
    )


GUIDANCE = (
    P("LOS_ADAPTIVE", INT, 1, "", 0, 1, "Guidance law: 0 = LOS (eq. 8), 1 = ALOS (eq. 11–12)"),
    P("LOS_GAMMA", F, 0.01, "rad/m/s", 0.0, 10.0, "ALOS adaptation gain γ (eq. 12)"),
    P(
        "LOS_BETA_MAX",
        F,
        30.0,
        "deg",
        0.0,
        90.0,
        "Bound on |ALOS sideslip estimate β̂|",
    ),
    P(
        "LOS_FEEDBACK",
        INT,
        1,
        "",
        0,
        1,
        "Course error against: 0 = heading ψ (the paper), 1 = course over ground χ",
    ),
    P("LOS_CRS_MINSPD", F, 0.05, "m/s", 0.0, 1.0, "Below this speed the course falls back to ψ"),
    P("LOS_CRS_TAU", F, 1.7, "s", 0.0, 30.0, "Low-pass time constant of the drift angle χ − ψ"),
    P("WP_SWITCH", INT, 0, "", 0, 1, "Waypoint switching: 0 = along-track, 1 = circle"),
    P("WP_RADIUS", F, 0.10, "m", 0.0, 10.0, "Default switching radius R (param2 overrides)"),
)


def steering_offsets(frame: Frame) -> tuple[ParamDef, ...]:
    """MAP_Xn: eq. 14's largest offset of each steering joint Jn."""
    return tuple(
        P(
            f"MAP_X{j}",
            F,
            x,
            "deg",
            0.0,
            frame.steering_offset_max_deg,
            f"Largest yaw offset X{j} of J{j} (eq. 14; paper 30)",
        )
        for j, x in zip(frame.steering_numbers, frame.steering_offset_deg, strict=True)
    )


MAP_GAIN = (P("MAP_K", F, 4.7, "1/rad", 0.01, 50.0, "Gradient k of the yaw-offset tanh (eq. 14)"),)

MAPPING = (
    P("MAP_AMP_CTRL", INT, 1, "", 0, 1, "Fluke amplitude: 0 = maximum, 1 = Gaussian (eq. 15)"),
    P(
        "MAP_AMP_MODE",
        INT,
        1,
        "",
        0,
        1,
        "Eq. 15 takes: 0 = the heading error (the paper), 1 = the bend ahead (preview)",
    ),
    P(
        "MAP_PREV_TAU",
        F,
        10.3,
        "s",
        0.0,
        60.0,
        "Preview: looks speed × τ ahead (tuned; surge τ63 5.8 s)",
    ),
    P(
        "MAP_GAUSS_B",
        F,
        0.70,
        "rad",
        0.05,
        10.0,
        "Width b of the amplitude Gaussian (eq. 15; paper 1)",
    ),
    P("MAP_GAUSS_C", F, 0.0, "rad", -3.14, 3.14, "Centre c of the amplitude Gaussian (eq. 15)"),
)


def cpg(frame: Frame) -> tuple[ParamDef, ...]:
    """Eq. 13's constants; CPG_AMPn, the full amplitude of each gait joint Jn."""
    return (
        P(
            "CPG_FREQ",
            F,
            frame.frequency_hz,
            "Hz",
            0.0,
            frame.frequency_max_hz,
            "Oscillator frequency f of every body joint",
        ),
        *(
            P(
                f"CPG_AMP{j}",
                F,
                amp,
                "deg",
                0.0,
                frame.amplitude_max_deg,
                f"Full swimming amplitude R{j} of joint J{j}",
            )
            for j, amp in zip(frame.gait_numbers, frame.amplitude_deg, strict=True)
        ),
        P(
            "CPG_AMP_GAIN",
            F,
            frame.amplitude_gain_per_s,
            "1/s",
            0.1,
            200.0,
            "Amplitude gain a (eq. 13); τ = 2/a",
        ),
        P(
            "CPG_OFS_GAIN",
            F,
            frame.offset_gain_per_s,
            "1/s",
            0.1,
            200.0,
            "Offset gain b (eq. 13); τ = 2/b",
        ),
        P(
            "CPG_COUPLING",
            F,
            frame.coupling_per_s,
            "1/s",
            0.0,
            100.0,
            "Coupling weight ω between neighbours",
        ),
        P(
            "CPG_LAG",
            F,
            frame.phase_lag_deg,
            "deg",
            0.0,
            180.0,
            "Phase lag Δφ of each joint behind the one ahead",
        ),
    )


def servos(frame: Frame) -> tuple[ParamDef, ...]:
    """SRVn_*: the map of channel n, the servo of its joint (in joint order)."""
    return (
        P("SRV_US_PER_DEG", F, 10.0, "us/deg", 1.0, 50.0, "Pulse change per degree of joint angle"),
        *(
            definition
            for n, d in zip(frame.channels, frame.servos, strict=True)
            for definition in (
                P(f"SRV{n}_MIN", INT, d.min_us, "us", 500, 2500, f"Channel {n} lower pulse limit"),
                P(f"SRV{n}_TRIM", INT, d.trim_us, "us", 500, 2500, f"Channel {n} pulse at 0°"),
                P(f"SRV{n}_MAX", INT, d.max_us, "us", 500, 2500, f"Channel {n} upper pulse limit"),
                P(
                    f"SRV{n}_REV",
                    INT,
                    int(d.reversed),
                    "",
                    0,
                    1,
                    f"Channel {n} reversed (1) or not (0)",
                ),
                P(
                    f"SRV{n}_SLEW",
                    F,
                    d.slew_dps,
                    "deg/s",
                    0.0,
                    5000.0,
                    f"Channel {n} slew-rate limit, 0 = none",
                ),
            )
        ),
    )


# EKF tuning; every default is derived in docs/ekf.md from the plant's sensor specification
# (sitl_plant/sensors.py) and the vehicle's dynamics, not fitted to a trajectory.
EKF = (
    P("EKF_GPS_NOISE", F, 0.1, "m", 0.01, 10.0, "EKF: GPS position noise σ per axis"),
    P("EKF_HDG_NOISE", F, 1.1, "deg", 0.05, 30.0, "EKF: compass heading noise σ per sample"),
    P("EKF_GYR_NOISE", F, 0.115, "deg/s", 0.001, 10.0, "EKF: gyro yaw-rate noise σ per sample"),
    P("EKF_GB_INIT", F, 0.3, "deg/s", 0.001, 10.0, "EKF: gyro bias uncertainty σ at start"),
    P(
        "EKF_Q_ACC",
        F,
        0.045,
        "m/s^2/sqrt(Hz)",
        0.001,
        10.0,
        "EKF: surge/sway acceleration noise density (process noise)",
    ),
    P(
        "EKF_Q_YAW",
        F,
        243.0,
        "deg/s^2/sqrt(Hz)",
        0.01,
        1000.0,
        "EKF: yaw acceleration noise density (process noise)",
    ),
    P("EKF_Q_GBIAS", F, 0.001, "deg/s/sqrt(s)", 0.0, 1.0, "EKF: gyro bias random walk density"),
    P(
        "EKF_TILT",
        INT,
        0,
        "",
        0,
        1,
        "EKF: 0 = level compass and gyro z (the paper's surface swimmer), 1 = compass "
        "tilt-compensated and yaw rate from 3 gyro axes with the accelerometer's roll, pitch",
    ),
    P("EKF_GATE", F, 4.0, "sigma", 1.0, 100.0, "EKF: innovation gate (scalar-equivalent σ)"),
    P(
        "EKF_REJ_TIME",
        F,
        5.0,
        "s",
        0.1,
        120.0,
        "EKF: one sensor rejected this long = diverged (failsafe)",
    ),
    P("EKF_POS_SMAX", F, 2.0, "m", 0.05, 1000.0, "EKF: position σ above which = diverged"),
    P("EKF_HDG_SMAX", F, 30.0, "deg", 0.5, 180.0, "EKF: heading σ above which = diverged"),
    P("EKF_VEL_SMAX", F, 0.1, "m/s", 0.01, 5.0, "EKF: velocity reported once its σ is below"),
)

# Home: the origin of the local NED frame for GLOBAL_POSITION_INT and global mission items
# (firmware_py/comms/geo.py). PARAM_VALUE carries float32, which resolves 47° only to 0.4 m,
# so each coordinate is whole degrees (INT, exact) plus a fraction (FLOAT, |x| < 1: ≤ 7 mm).
# Default: PX4's SITL home (Zurich), a placeholder for "somewhere on land with a pool".
HOME = (
    P("HOME_LAT_DEG", INT, 47, "deg", -85, 85, "Home latitude = HOME_LAT_DEG + HOME_LAT_FRAC"),
    P("HOME_LAT_FRAC", F, 0.397742, "deg", -1.0, 1.0, "Home latitude, fraction of a degree"),
    P("HOME_LON_DEG", INT, 8, "deg", -180, 180, "Home longitude = HOME_LON_DEG + HOME_LON_FRAC"),
    P("HOME_LON_FRAC", F, 0.545594, "deg", -1.0, 1.0, "Home longitude, fraction of a degree"),
    P("HOME_ALT", F, 488.0, "m", -500.0, 9000.0, "Home altitude AMSL (the water surface)"),
)

# Failsafes (docs/mavlink.md, "Failsafes"): each announced by STATUSTEXT. Timeouts are wall
# clock — the stream or the ground station is silent, whatever the simulated time does.
FAILSAFE = (
    P(
        "FS_SENSOR_TMO",
        F,
        2.0,
        "s",
        0.1,
        60.0,
        "Sensor stream lost: no sensor frame this long = failsafe, servos neutral",
    ),
    P(
        "FS_SENSOR_RESUME",
        INT,
        0,
        "",
        0,
        1,
        "Sensor frames back: 0 = stay in FAILSAFE, 1 = resume the mission it stopped",
    ),
    P("FS_GCS_TMO", F, 5.0, "s", 0.5, 300.0, "GCS lost: no GCS heartbeat this long (once seen)"),
    P(
        "FS_GCS_ACT",
        INT,
        0,
        "",
        0,
        2,
        "GCS lost: 0 = continue (STATUSTEXT only), 1 = HOLD, 2 = FAILSAFE (servos neutral)",
    ),
)

# The pool as a fence (local NED about home, docs/interface.md: x ∈ [0, 15] m, y ∈ [0, 2] m).
# The body cannot brake, it turns away: HOLD when the nose (L/2 ahead of the estimate,
# predicted FENCE_PREDICT s ahead) has less than FENCE_MARGIN + FENCE_TURN_R·(1 − cos θ) to
# an edge it heads for at θ (firmware_py/failsafe.py). FENCE_TURN_R: how far the body runs on
# while it turns away — the advance of the turning circle at 30° yaw offsets, 0.375 m
# (full plant model, docs/validation.md; its steady radius is 0.25 m).
FENCE = (
    P("FENCE_ENABLE", INT, 1, "", 0, 1, "Pool fence: 0 = off, 1 = HOLD before the nose reaches it"),
    P("FENCE_X_MIN", F, 0.0, "m", -2000.0, 2000.0, "Fence south edge (north coordinate)"),
    P("FENCE_X_MAX", F, 15.0, "m", -2000.0, 2000.0, "Fence north edge (north coordinate)"),
    P("FENCE_Y_MIN", F, 0.0, "m", -2000.0, 2000.0, "Fence west edge (east coordinate)"),
    P("FENCE_Y_MAX", F, 2.0, "m", -2000.0, 2000.0, "Fence east edge (east coordinate)"),
    P("FENCE_MARGIN", F, 0.05, "m", 0.0, 5.0, "Fence: room kept beyond the turn away"),
    P("FENCE_PREDICT", F, 1.0, "s", 0.0, 10.0, "Fence: look this far ahead at the speed"),
    P("FENCE_TURN_R", F, 0.38, "m", 0.0, 10.0, "Fence: radius the vehicle turns away on"),
)

# The depth fence (issue 25): never the floor, never break the surface unless commanded. The
# paper's pool is 0.45 m deep and the dolphin's hull 0.136 m high (Table I): its half height,
# 0.068 m, is the shallowest depth at which its back stays under, and the floor less it the
# deepest at which its belly stays off the floor (rounded inwards to the centimetre).
FENCE_DEPTH = (
    P("FENCE_DPT_MIN", F, 0.07, "m", 0.0, 100.0, "Depth fence: shallowest commanded depth but 0"),
    P("FENCE_DPT_MAX", F, 0.38, "m", 0.01, 1000.0, "Depth fence: deepest (floor less half height)"),
)

# Depth: the external pressure sensor's filter and the depth controller (firmware_py/depth/,
# docs/ekf.md "Depth"). The filter's noise is the sensor's (MS5837-30BA: 0.2 mbar RMS ≈ 2 mm
# of fresh water); the controller's gains are PLACEHOLDERS, not tuned: the plant has no
# vertical dynamics until the 6-DOF model exists (docs/tuning.md tunes them then).
DEPTH = (
    P(
        "DPT_P_SURF",
        F,
        1013.25,
        "hPa",
        300.0,
        1100.0,
        "Depth: pressure at the surface (zero depth)",
    ),
    P("DPT_RHO", F, 998.2, "kg/m^3", 900.0, 1100.0, "Depth: water density (fresh, 20 °C)"),
    P("DPT_NOISE", F, 0.0021, "m", 0.0001, 1.0, "Depth filter: pressure-depth noise σ"),
    P("DPT_Q_ACC", F, 0.045, "m/s^2/sqrt(Hz)", 0.0, 10.0, "Depth filter: vertical accel noise"),
    P("DPT_GATE", F, 4.0, "sigma", 1.0, 100.0, "Depth filter: innovation gate"),
    P("DPT_REJ_TIME", F, 1.0, "s", 0.1, 60.0, "Depth sensor rejected/silent this long = fault"),
    P("DPT_SMAX", F, 0.25, "m", 0.01, 10.0, "Depth filter: depth σ above which = fault"),
    # DPT_KP, DPT_KW: docs/tuning.md "Depth gains" (the grid's best, judged on seeds 1-5)
    P("DPT_KP", F, 4.0, "rad/m", 0.0, 100.0, "Depth hold: pitch per depth error"),
    P("DPT_KI", F, 0.1, "rad/m/s", 0.0, 100.0, "Depth hold: integral gain (placeholder)"),
    P("DPT_KW", F, 0.5, "rad/(m/s)", 0.0, 100.0, "Depth hold: vertical-speed damping"),
    P("DPT_PITCH_MAX", F, 30.0, "deg", 1.0, 90.0, "Depth hold: pitch command limit"),
    P("DPT_KPITCH", F, 1.0, "rad/rad", 0.0, 100.0, "Depth hold: flipper angle per pitch error"),
    P("DPT_FLIP_MAX", F, 30.0, "deg", 1.0, 90.0, "Depth hold: flipper (dive plane) limit"),
    # ALOS3D's vertical half (firmware_py/guidance/vertical.py) on a 3-D mission: the MSS
    # REMUS example's structure (equal look-ahead in both planes, γ 0.001, M_θ 20°)
    P("DPT_DELTA_L", F, 1.75, "L", 0.25, 20.0, "3-D mission: vertical look-ahead Δ_v"),
    P("DPT_GAMMA", F, 0.001, "rad/m/s", 0.0, 10.0, "3-D mission: ALOS3D adaptation gain γ_v"),
    P("DPT_ALPHA_MAX", F, 20.0, "deg", 0.0, 60.0, "3-D mission: ALOS3D estimate bound M_θ"),
)

# How long the look-ahead is (firmware_py/guidance/lookahead.py): fixed (the paper), adaptive
# (Lekkas & Fossen 2012) or a learned policy's (dolphin-fw --policy FILE). A group of its
# own (issue 27). The adaptive law's defaults are the best of a 2 × 2 × 2 grid on two
# training missions (`python -m robodolphin_gym.compare --tune-adaptive`, docs/gym.md).
LOOKAHEAD_LAW = (
    P(
        "LOS_DELTA_MODE",
        INT,
        0,
        "",
        0,
        2,
        "Look-ahead: 0 = fixed LOS_DELTA_L (the paper), 1 = adaptive Δ(y_e), 2 = learned policy",
    ),
    P("LOS_DMIN_L", F, 0.375, "L", 0.25, 10.0, "Adaptive look-ahead: Δmin, far from the path"),
    P("LOS_DMAX_L", F, 1.25, "L", 0.25, 10.0, "Adaptive look-ahead: Δmax, on the path"),
    P(
        "LOS_DGAMMA",
        F,
        100.0,
        "1/L^2",
        0.0,
        10000.0,
        "Adaptive look-ahead: γ_Δ of exp(−γ_Δ·(y_e/L)²)",
    ),
)


class VehicleParameterError(ValueError):
    """A vehicle file's ``[parameters]`` names a parameter that does not exist or a value
    its range refuses."""


def params_for(frame: Frame) -> tuple[ParamDef, ...]:
    """The whole table for a vehicle's frame: the vehicle-dependent groups with the frame's
    defaults, the vehicle file's ``[parameters]`` as further defaults (its tuned gains)."""
    defs = (
        vehicle_and_loop(frame)
        + body_shape(frame)
        + guidance(frame)
        + MAP_GAIN
        + steering_offsets(frame)
        + MAPPING
        + cpg(frame)
        + servos(frame)
        + EKF
        + HOME
        + FAILSAFE
        + FENCE
        + LOOKAHEAD_LAW
        + FENCE_DEPTH
        + DEPTH
    )
    return _with_defaults(defs, frame.parameters)


def _with_defaults(defs: tuple[ParamDef, ...], values: Mapping[str, float]) -> tuple[ParamDef, ...]:
    by_name = {d.name: d for d in defs}
    for name in values:
        if name not in by_name:
            raise VehicleParameterError(f"parameters.{name}: no such firmware parameter")
    out = []
    for d in defs:
        if d.name in values:
            converted, reason = d.check(values[d.name])
            if converted is None:
                raise VehicleParameterError(f"parameters.{d.name}: {reason}")
            d = replace(d, default=converted)
        out.append(d)
    return tuple(out)


#: The paper's dolphin's table (docs/parameters.md)
PARAMS: tuple[ParamDef, ...] = params_for(DOLPHIN)

# The paper's controller, one setting away from the defaults (`dolphin-sitl run|experiment
# --paper-settings`). The defaults steer on the course and preview the bend with the gains
# docs/tuning.md found; these are what the paper states (§III-C: X = 30°, b = 1, c = 0;
# heading feedback, eq. 15 on the heading error) and, where it states nothing (k, R), the
# first version's values.
PAPER_SETTINGS: dict[str, float] = {
    "LOS_FEEDBACK": 0.0,
    "MAP_AMP_MODE": 0.0,
    "MAP_K": 1.0,
    "MAP_X1": 30.0,
    "MAP_X3": 30.0,
    "MAP_X4": 30.0,
    "MAP_GAUSS_B": 1.0,
    "WP_RADIUS": 0.25,
}


def paper_settings(frame: Frame) -> dict[str, float]:
    """The paper's controller on a vehicle: its laws and gains, X = 30° on the vehicle's own
    steering joints (the dolphin's: exactly PAPER_SETTINGS)."""
    out = {k: v for k, v in PAPER_SETTINGS.items() if not k.startswith("MAP_X")}
    out.update({f"MAP_X{j}": 30.0 for j in frame.steering_numbers})
    return out


if __name__ == "__main__":
    # The table alone makes the document; whether the defaults are coherent is
    # firmware_py.config's to check (tests/firmware/test_params.py builds its store).
    print("# Parameters\n")
    print("Generated from `firmware_py/param_table.py` by `python -m firmware_py.param_table`.\n")
    print(
        "The paper's dolphin's table. The groups that depend on the vehicle — `VEH_*` (its\n"
        "shape), `MAP_Xn` (one per steering joint n), `CPG_AMPn` (one per gait joint),\n"
        "`SRVn_*` (one set per servo channel n), and the defaults of `CPG_*`, `LOS_DELTA_L`\n"
        "and `SCHED_LOOP_HZ` — are built from the vehicle file a firmware starts with\n"
        "(`dolphin-fw --vehicle`, docs/vehicles.md); its `[parameters]` table sets further\n"
        "defaults (its tuned gains).\n"
    )
    print(ParamStore(PARAMS).markdown(), end="")
