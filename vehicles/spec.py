"""The vehicle file's format, declared once: every section, key, type, unit, bound and
description. The loader checks a file against it (`check`) and the JSON Schema an editor
uses is generated from it (`check.json_schema`), so the two cannot disagree.

Units are part of the key's name, as everywhere in the project (`length_m`, `mass_kg`,
`lower_deg`); a key with another unit suffix is reported as a wrong unit, naming the key
the format takes (`length_mm` → "takes metres as length_m").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

FORMAT_VERSION = 1

# unit suffix of a key → what it means (for "wrong unit" messages and the schema)
UNITS = {
    "m": "metres",
    "mm": "millimetres",
    "cm": "centimetres",
    "kg": "kilograms",
    "g": "grams",
    "m3": "cubic metres",
    "m2": "square metres",
    "deg": "degrees",
    "rad": "radians",
    "hz": "hertz",
    "us": "microseconds",
    "per_s": "per second",
    "deg_s": "degrees per second",
    "radps": "radians per second",
    "per_rad": "per radian",
    "kg_m2": "kilogram square metres",
    "mps": "metres per second",
    "s": "seconds",
    "ms": "milliseconds",
    "rad_s": "radians per second",
    "in": "inches",
    "ft": "feet",
    "lb": "pounds",
}


def split_unit(name: str) -> tuple[str, str]:
    """(stem, unit suffix) of a key: ``speed_limit_deg_s`` → (``speed_limit``, ``deg_s``)."""
    for suffix in sorted(UNITS, key=len, reverse=True):
        if name.endswith("_" + suffix) and len(name) > len(suffix) + 1:
            return name[: -len(suffix) - 1], suffix
    return name, ""


@dataclass(frozen=True)
class Key:
    """One key of a table.

    kind: "float", "int", "str", "bool", "enum", "floats" (a list of numbers), "strs" (a list
    of strings), "vec3" (three numbers), "matrix3" (3×3 numbers), "float_or" (a number or one
    of ``choices``), "table", "tables" (an array of tables), "numbers" (a table of any
    names → numbers).
    """

    name: str
    kind: str
    description: str
    required: bool = True
    minimum: float | None = None  # inclusive
    exclusive_minimum: float | None = None
    maximum: float | None = None  # inclusive
    choices: tuple[str, ...] = ()
    keys: tuple[Key, ...] = ()  # for "table" and "tables"
    min_items: int = 0  # for lists and "tables"
    max_items: int | None = None

    @property
    def unit(self) -> str:
        """The unit named by the key's suffix ("" when it has none)."""
        return UNITS.get(split_unit(self.name)[1], "")


@dataclass(frozen=True)
class Problem:
    """What is wrong with a file: where (a path such as ``joints[2].servo.channel``), which
    rule, and a sentence a user can act on."""

    path: str
    rule: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message} [{self.rule}]"


def _f(name: str, description: str, **kw: Any) -> Key:
    return Key(name, "float", description, **kw)


def _pos(name: str, description: str, **kw: Any) -> Key:
    return Key(name, "float", description, exclusive_minimum=0.0, **kw)


_SERVO = (
    Key(
        "channel",
        "int",
        "servo output channel (SERVO_OUTPUT_RAW servoN_raw)",
        minimum=1,
        maximum=16,
    ),
    _pos("speed_limit_deg_s", "no-load slew limit of the servo [deg/s]"),
    _pos("bandwidth_radps", "natural frequency ω_n of its position loop [rad/s]"),
    _pos("damping_ratio", "damping ratio ζ of its position loop [-]"),
    _f("centre_us", "pulse at 0° of the servo itself [µs]", minimum=500, maximum=2500),
    Key("deg_per_us", "float", "the servo's own gain [deg/µs]", exclusive_minimum=0.0, maximum=1.0),
    Key(
        "min_us", "int", "the controller's lowest pulse (SRVn_MIN) [µs]", minimum=500, maximum=2500
    ),
    Key(
        "trim_us", "int", "the controller's pulse at 0° (SRVn_TRIM) [µs]", minimum=500, maximum=2500
    ),
    Key(
        "max_us", "int", "the controller's highest pulse (SRVn_MAX) [µs]", minimum=500, maximum=2500
    ),
    Key("reversed", "bool", "the controller reverses this channel (SRVn_REV)"),
    _f("slew_deg_s", "the controller's slew limit (SRVn_SLEW), 0 = none [deg/s]", minimum=0.0),
)

_HULL = (
    Key(
        "shape",
        "enum",
        "cross-sections: 'spheroid' (a prolate spheroid of length_m × width_m × height_m, "
        "optionally tapered in width aft of taper_start_station_m) or 'sections' (a table)",
        choices=("spheroid", "sections"),
    ),
    _pos("width_m", "largest hull width [m]"),
    _pos("height_m", "largest hull height [m]"),
    _pos("end_station_m", "where the hull ends, aft of the nose (a tail foil may follow) [m]"),
    _f(
        "taper_start_station_m",
        "spheroid: where the width starts to taper linearly [m]",
        required=False,
        exclusive_minimum=0.0,
    ),
    _f(
        "taper_end_width_m",
        "spheroid: hull width at end_station_m after the taper [m]",
        required=False,
        exclusive_minimum=0.0,
    ),
    Key(
        "sections",
        "tables",
        "sections: cross-sections from nose to end, linear between them",
        required=False,
        min_items=2,
        keys=(
            _f("station_m", "station aft of the nose [m]", minimum=0.0),
            _f("width_m", "hull width there [m]", minimum=0.0),
            _f("height_m", "hull height there [m]", minimum=0.0),
        ),
    ),
    _pos(
        "origin_station_m",
        "the body frame's origin aft of the nose (the reported position's "
        "reference; the equivalent spheroid's centre) [m]",
    ),
    _pos("cross_flow_cn", "cross-flow drag coefficient C_n of the hull sections [-]"),
    Key(
        "form_factor",
        "float_or",
        "skin-friction form factor 1 + k: a number ≥ 1, or 'hoerner' (Hoerner's "
        "streamlined-body formula from the hull's fineness)",
        choices=("hoerner",),
        minimum=1.0,
    ),
    Key("reactive_strips", "bool", "Lighthill's reactive (added-mass) strips in the mass matrix"),
    Key(
        "mass_distribution",
        "enum",
        "'uniform': the vehicle's mass spread over the hull at one density, link masses "
        "derived; 'given': every hull link gives mass_kg",
        choices=("uniform", "given"),
    ),
)

_LINK = (
    Key("name", "str", "link name, unique"),
    Key("hull", "bool", "true: a hull segment of the body chain; false: a fin's link"),
    _pos("mass_kg", "its mass (mass_distribution = 'given') [kg]", required=False),
    Key(
        "com_m",
        "vec3",
        "its centre of mass in its frame from its joint (x forward, y starboard, z down) [m]; "
        "default: the centroid of its hull shape",
        required=False,
    ),
    Key(
        "inertia_kg_m2",
        "matrix3",
        "its inertia about its centre of mass in its frame [kg·m²]; default: from its hull "
        "shape at its density",
        required=False,
    ),
    _pos("cross_flow_cn", "this link's C_n instead of the hull's [-]", required=False),
    Key(
        "reactive_strips", "bool", "this link's strips instead of the hull's choice", required=False
    ),
)

_JOINT = (
    Key("name", "str", "joint name, unique"),
    Key("parent", "str", "the link it hangs from"),
    Key("child", "str", "the link it moves"),
    Key(
        "axis",
        "enum",
        "rotation axis in the parent's frame: yaw (about −z) or pitch (about +y)",
        choices=("yaw", "pitch"),
    ),
    _f("station_m", "where it sits, aft of the nose [m]", exclusive_minimum=0.0),
    _f("lower_deg", "lowest angle [deg]", minimum=-180.0, maximum=180.0),
    _f("upper_deg", "highest angle [deg]", minimum=-180.0, maximum=180.0),
    Key("servo", "table", "the servo that drives it", keys=_SERVO),
)

_FOIL = (
    Key("name", "str", "foil name, unique"),
    Key(
        "kind",
        "enum",
        "what it is",
        choices=("fluke", "caudal_fin", "flipper", "pectoral_fin", "dorsal_fin"),
    ),
    Key("link", "str", "the link it rides on"),
    Key(
        "orientation",
        "enum",
        "horizontal (normal along the link's z: a fluke, a flipper) or vertical (normal along "
        "its y: a fish's caudal fin)",
        choices=("horizontal", "vertical"),
    ),
    Key(
        "side",
        "enum",
        "centre (on the link's axis) or left/right (on the hull's side)",
        choices=("centre", "left", "right"),
    ),
    _f(
        "leading_edge_station_m", "leading edge of the mean chord, aft of the nose [m]", minimum=0.0
    ),
    _pos("span_m", "span: tip to tip for a centre foil, root to tip for a side one [m]"),
    _pos("chord_m", "mean geometric chord [m] (give this or area_m2)", required=False),
    _pos("area_m2", "planform area [m²] (give this or chord_m)", required=False),
    _f("z_m", "a side foil's pivot below the centreline [m]", required=False),
    Key(
        "lift_slope_per_rad",
        "float_or",
        "lift-curve slope [1/rad], or 'helmbold' (Helmbold's equation from the aspect ratio)",
        choices=("helmbold",),
        exclusive_minimum=0.0,
    ),
    _pos("stall_deg", "static stall angle [deg]", maximum=90.0),
    _f("stall_blend_per_rad", "sharpness of the stall blend [1/rad]", exclusive_minimum=0.0),
    _f("zero_lift_drag", "profile drag C_D0 [-]", minimum=0.0),
    _pos("span_efficiency", "Oswald span efficiency e [-]", maximum=1.0),
    _pos("normal_force_90", "normal-force coefficient of the stalled foil C_N90 [-]"),
    Key("actuated_by", "str", "the joint that turns it about its span, or 'none'"),
)

_GAIT = (
    Key("joints", "strs", "the joints the CPG drives, head to tail, chain-coupled", min_items=1),
    _pos("frequency_hz", "default oscillator frequency (CPG_FREQ) [Hz]"),
    _f("frequency_max_hz", "highest frequency (CPG_FREQ's range) [Hz]", exclusive_minimum=0.0),
    _f(
        "phase_lag_deg",
        "phase lag of each joint behind the one ahead [deg]",
        minimum=0.0,
        maximum=180.0,
    ),
    _f("coupling_per_s", "coupling weight ω between neighbours [1/s]", minimum=0.0),
    _pos("amplitude_gain_per_s", "amplitude gain a of eq. 13 [1/s]"),
    _pos("offset_gain_per_s", "offset gain b of eq. 13 [1/s]"),
    Key("amplitude_deg", "floats", "full amplitude R_i of each gait joint [deg]", min_items=1),
    _f(
        "amplitude_max_deg",
        "largest amplitude a user may set (CPG_AMPn's range) [deg]",
        exclusive_minimum=0.0,
        maximum=90.0,
    ),
    Key(
        "validation_frequencies_hz",
        "floats",
        "the frequencies dolphin-plant validate sweeps "
        "[Hz] (the range the vehicle's references cover)",
        min_items=3,
        exclusive_minimum=0.0,
    ),
    Key(
        "validation_fit_range_hz",
        "floats",
        "where speed must be linear in frequency [low, high] [Hz]",
        min_items=2,
        max_items=2,
        exclusive_minimum=0.0,
    ),
)

_CONTROL = (
    Key("steering_joints", "strs", "joints whose offsets steer (eq. 14)", min_items=1),
    Key("steering_offset_deg", "floats", "their largest offsets X_i (MAP_Xn) [deg]", min_items=1),
    _f("steering_offset_max_deg", "the range of MAP_Xn [deg]", exclusive_minimum=0.0, maximum=90.0),
    Key("propulsion_joints", "strs", "joints whose amplitudes eq. 15 scales", min_items=1),
    _pos("lookahead_body_lengths", "default look-ahead Δ/L (LOS_DELTA_L)"),
    Key(
        "control_rate_hz",
        "int",
        "the rate its controller runs and commands its servos at "
        "(SCHED_LOOP_HZ; the plant's frame rate) [Hz]",
        minimum=10,
        maximum=400,
    ),
)

_SENSORS = (
    Key("gps_antenna_link", "str", "the link that carries the GPS antenna (and the compass)"),
    _f("gps_antenna_station_m", "its station aft of the nose [m]", minimum=0.0),
    Key("imu_link", "str", "the link that carries the IMU"),
    _f("imu_station_m", "its station aft of the nose [m]", minimum=0.0),
)

REFERENCE_QUANTITIES = {
    # quantity → the units its value may be given in
    "speed": ("m/s", "L/s"),
    "stride": ("L",),  # distance per tail beat
    "strouhal": ("-",),
    "turning_diameter": ("L", "m"),
    "cost_of_transport": ("J/(kg m)",),
}

_REFERENCE = (
    Key("quantity", "enum", "what was measured", choices=tuple(REFERENCE_QUANTITIES)),
    Key(
        "unit",
        "str",
        "the unit of value/range (per quantity: speed m/s or L/s, stride L, "
        "strouhal -, turning_diameter L or m)",
    ),
    _f("value", "the published value", required=False),
    Key(
        "range",
        "floats",
        "or a published range [low, high]",
        required=False,
        min_items=2,
        max_items=2,
    ),
    _pos("frequency_hz", "tail-beat frequency it was measured at [Hz]", required=False),
    _f(
        "tolerance_pct", "how far the model may be and still agree [%]", minimum=0.0, required=False
    ),
    Key("citation", "str", "where the number comes from (authors, year, title, venue)"),
    Key("note", "str", "how it was measured, or what is assumed", required=False),
)

_BOUND = (
    Key(
        "name",
        "str",
        "a coefficient of this file, as `dolphin-plant identify --fit` names it: "
        "hull.cross_flow_cn, hull.form_factor, links.<link>.cross_flow_cn, "
        "foils.<foil>.<key> (or foils.*.<key>), joints.<joint>.servo.<key> (or "
        "joints.*.servo.<key>); docs/identification.md",
    ),
    Key("lower", "float", "lowest value the fit may give it, in its key's unit"),
    Key("upper", "float", "highest value, > lower"),
    Key("note", "str", "why these bounds", required=False),
)

_FITTED = (
    Key("name", "str", "the coefficient"),
    Key("value", "float", "the fitted value, in its key's unit"),
    Key("prior", "float", "its value in the file the fit started from"),
    Key("std", "float", "its standard error (bootstrap over segments)", minimum=0.0),
    Key("identifiable", "bool", "the log determined it (false: the file keeps the prior)"),
)

_PROVENANCE = (
    Key("log", "str", "the flight log the coefficients were fitted to"),
    Key("log_sha256", "str", "its SHA-256"),
    Key("command", "str", "the command that fitted them"),
    Key("date", "str", "when (ISO 8601, UTC)"),
    Key("base_vehicle", "str", "the vehicle file the fit started from"),
    Key("segments", "int", "segments fitted on", minimum=0),
    Key("held_out_segments", "int", "segments held out to judge the fit", minimum=0),
    Key("fitted", "tables", "each coefficient fitted", keys=_FITTED, required=False),
)

_IDENTIFICATION = (
    Key(
        "coefficients",
        "tables",
        "the coefficients a fit may move, with their bounds",
        keys=_BOUND,
        required=False,
    ),
    Key(
        "provenance",
        "table",
        "written by dolphin-plant identify: where this file's fitted values come from",
        keys=_PROVENANCE,
        required=False,
    ),
)

_VEHICLE = (
    Key("name", "str", "what the vehicle is called"),
    Key(
        "family",
        "enum",
        "swimming mode",
        choices=(
            "cetacean",
            "carangiform",
            "thunniform",
            "subcarangiform",
            "anguilliform",
            "ostraciiform",
            "other",
        ),
    ),
    Key("description", "str", "one paragraph: the robot and where its numbers come from"),
    _pos("length_m", "overall length L, nose to tail tip [m]"),
    _pos("mass_kg", "total mass [kg]"),
    _pos("displaced_volume_m3", "volume of water displaced fully submerged [m³]"),
    Key(
        "centre_of_gravity_m", "vec3", "centre of gravity [station aft of the nose, y, z down] [m]"
    ),
    Key("centre_of_buoyancy_m", "vec3", "centre of buoyancy [station, y, z down] [m]"),
)

_TRIM = (
    _f(
        "buoyancy_margin",
        "the 6-DOF model's trim: the fraction of the displaced water's weight the trimmed "
        "vehicle is lighter by (> 0: a stopped vehicle surfaces)",
        minimum=0.0,
        maximum=0.2,
    ),
    _f(
        "ballast_below_m",
        "the 6-DOF model's trim: the ballast's lowering of each link's centre of gravity "
        "below its centre of buoyancy (BG, the roll and pitch stiffness) [m]",
        minimum=0.0,
        maximum=0.1,
    ),
)

FORMAT = Key(
    "",
    "table",
    "robodolphin vehicle file",
    keys=(
        Key(
            "format",
            "int",
            f"format version ({FORMAT_VERSION})",
            minimum=FORMAT_VERSION,
            maximum=FORMAT_VERSION,
        ),
        Key("vehicle", "table", "what the vehicle is", keys=_VEHICLE),
        Key("hull", "table", "the body's shape and its hydrodynamics", keys=_HULL),
        Key("links", "tables", "the rigid links, head first", keys=_LINK, min_items=1),
        Key("joints", "tables", "the revolute joints", keys=_JOINT, min_items=1),
        Key("foils", "tables", "lifting surfaces", keys=_FOIL, required=False),
        Key("gait", "table", "the central pattern generator", keys=_GAIT),
        Key("control", "table", "which joints steer and which propel", keys=_CONTROL),
        Key(
            "parameters",
            "numbers",
            "firmware parameter defaults for this vehicle (its tuned gains), by name",
            required=False,
        ),
        Key("sensors", "table", "where the sensors sit", keys=_SENSORS),
        Key(
            "trim",
            "table",
            "how the vehicle is ballasted to swim under water: the 6-DOF model's mass and "
            "centre of gravity (--model 6dof; the planar models ignore it)",
            keys=_TRIM,
            required=False,
        ),
        Key("references", "tables", "published measurements of the real robot", keys=_REFERENCE),
        Key(
            "identification",
            "table",
            "system identification: the bounds of the coefficients a fit may move, and "
            "where fitted values come from (docs/identification.md)",
            keys=_IDENTIFICATION,
            required=False,
        ),
    ),
)
