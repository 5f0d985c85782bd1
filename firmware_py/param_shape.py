"""The body's shape as the vehicle reports it (``VEH_*``), one group of the parameter table
(param_table.py), built from the vehicle's frame: not used by the controller; a ground
station draws the body from these and the SRVn_* mapping (groundstation/body.py)."""

from __future__ import annotations

from firmware_py.frame import Frame
from firmware_py.params import ParamDef, ParamType

F, INT = ParamType.FLOAT, ParamType.INT
P = ParamDef


def body_shape(frame: Frame) -> tuple[ParamDef, ...]:
    """The body's shape as the vehicle reports it (firmware_py/frame.py): not used by the
    controller; a ground station draws the body from these and the SRVn_* mapping. The
    frame's structure (VEH_N_BODY, VEH_Jn_AXIS) is the vehicle file's, not a setting."""
    tail = frame.tail_foil
    fin = frame.side_fin
    body = range(1, frame.n_body + 1)
    return (
        P("VEH_WIDTH", F, frame.width_m, "m", 0.01, 2.0, "Largest hull width, for drawing"),
        P(
            "VEH_NJOINT",
            INT,
            frame.n_joints,
            "",
            1,
            16,
            "Joints J1..Jn of the vehicle (its servos); the frame's",
        ),
        P(
            "VEH_N_BODY",
            INT,
            frame.n_body,
            "",
            1,
            16,
            "Body joints J1..Jn (the chain, head to tail; the rest turn fins); the frame's",
        ),
        *(
            P(
                f"VEH_J{j}_CH",
                INT,
                frame.channels[j - 1],
                "",
                1,
                16,
                f"Servo channel of joint J{j}; the frame's",
            )
            for j in range(1, frame.n_joints + 1)
        ),
        *(
            P(
                f"VEH_J{j}_STA",
                F,
                frame.joint_stations_m[j - 1],
                "m",
                0.0,
                10.0,
                f"Joint J{j} station, aft of the nose",
            )
            for j in body
        ),
        *(
            P(
                f"VEH_J{j}_AXIS",
                INT,
                0 if frame.yaw[j - 1] else 1,
                "",
                0,
                1,
                f"Joint J{j} axis: 0 = yaw (about −z), 1 = pitch (about +y); the frame's",
            )
            for j in body
        ),
        *(
            P(
                f"VEH_J{j}_W",
                F,
                frame.joint_widths[j - 1],
                "W",
                0.0,
                1.0,
                f"Hull width at joint J{j} in VEH_WIDTHs, for drawing",
            )
            for j in body
        ),
        P(
            "VEH_HULL_END",
            F,
            frame.hull_end_m,
            "m",
            0.0,
            10.0,
            "Where the hull ends, aft of the nose",
        ),
        P(
            "VEH_FLK_LE",
            F,
            tail.le_station_m if tail else frame.hull_end_m,
            "m",
            0.0,
            10.0,
            "Tail foil (fluke, caudal fin) leading edge, aft of the nose",
        ),
        P(
            "VEH_FLK_SPAN",
            F,
            tail.span_m if tail else 0.0,
            "m",
            0.0,
            5.0,
            "Tail foil span, 0 = none",
        ),
        P("VEH_FLK_CHORD", F, tail.chord_m if tail else 0.0, "m", 0.0, 2.0, "Tail foil mean chord"),
        P(
            "VEH_FLK_VERT",
            INT,
            int(tail.vertical) if tail else 0,
            "",
            0,
            1,
            "Tail foil: 0 = horizontal (a fluke), 1 = vertical (a caudal fin)",
        ),
        P(
            "VEH_FLP_LE",
            F,
            fin.le_station_m if fin else 0.0,
            "m",
            0.0,
            10.0,
            "Side fin leading edge, aft of nose",
        ),
        P(
            "VEH_FLP_SPAN",
            F,
            fin.span_m if fin else 0.0,
            "m",
            0.0,
            2.0,
            "Side fin span, root to tip; 0 = none",
        ),
        P("VEH_FLP_CHORD", F, fin.chord_m if fin else 0.0, "m", 0.0, 2.0, "Side fin mean chord"),
        P(
            "VEH_FLP_ROOT",
            F,
            fin.root_y_m if fin else 0.0,
            "m",
            0.0,
            2.0,
            "Side fin root's distance from the centreline (on the hull)",
        ),
    )
