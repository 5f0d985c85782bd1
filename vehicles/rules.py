"""The rules of a vehicle file beyond its format (`spec.py`), those that need the whole
vehicle: unique names; the joints form one tree of the links, rooted at one head, without a
cycle; the hull links form one chain from the head, and fins
hang from the head; body joints strictly increase aft along the chain, inside the hull;
joint limits with lower < upper; at most 16 servo channels, each used once, and every servo's
min < trim < max; masses (given) that sum to the vehicle's within 1 %, inertias that are
symmetric and positive definite; a displaced volume within 5 % of the hull's; foils on
existing links, inside them, actuated by a joint of their own link; gait and control roles
that name joints that exist (steering and propulsion joints among the gait's); sensors on
the head; references with the units of their quantity.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

from vehicles.model import Joint, Vehicle
from vehicles.spec import REFERENCE_QUANTITIES, Problem

MAX_CHANNELS = 16  # SERVO_OUTPUT_RAW carries servo1_raw … servo16_raw
MASS_TOLERANCE = 0.01  # link masses must sum to the vehicle's within 1 %
VOLUME_TOLERANCE = 0.05  # the displaced volume within 5 % of the hull's


# -- the rules that need the whole vehicle --------------------------------------------------


def _duplicates(names: Sequence[str]) -> list[str]:
    seen: set[str] = set()
    return sorted({n for n in names if n in seen or seen.add(n)})  # type: ignore[func-returns-value]


def semantic_problems(v: Vehicle) -> list[Problem]:
    """What makes a well-formed file describe an impossible or unsupported vehicle."""
    out: list[Problem] = []

    def add(path: str, rule: str, message: str) -> None:
        out.append(Problem(path, rule, message))

    link_names = [ln.name for ln in v.links]
    joint_names = [j.name for j in v.joints]
    for what, names in (
        ("links", link_names),
        ("joints", joint_names),
        ("foils", [f.name for f in v.foils]),
    ):
        for name in _duplicates(names):
            add(what, "unique", f"the name {name!r} is used twice")
    links = {ln.name: ln for ln in v.links}
    jpath = {j.name: f"joints[{i}] ({j.name})" for i, j in enumerate(v.joints)}

    # the tree
    tree_ok = True
    parent_of: dict[str, str] = {}
    for j in v.joints:
        for end in ("parent", "child"):
            if getattr(j, end) not in links:
                add(
                    f"{jpath[j.name]}.{end}",
                    "exists",
                    f"names no link: {getattr(j, end)!r} (links: {', '.join(link_names)})",
                )
                tree_ok = False
        if j.parent == j.child:
            add(f"{jpath[j.name]}.child", "tree", "a joint cannot join a link to itself")
            tree_ok = False
        if j.child in parent_of:
            add(
                f"{jpath[j.name]}.child",
                "tree",
                f"link {j.child!r} is moved by two joints (a cycle or a closed chain)",
            )
            tree_ok = False
        parent_of[j.child] = j.parent
    roots = [n for n in link_names if n not in parent_of]
    if tree_ok and len(roots) != 1:
        tree_ok = False
        if not roots:
            add(
                "joints",
                "tree",
                "every link is some joint's child: the joints form a cycle "
                "(one link must be the head)",
            )
        else:
            add(
                "joints",
                "tree",
                f"the joints leave {len(roots)} roots ({', '.join(roots)}); "
                "one link, the head, must carry the rest",
            )
    if tree_ok:
        for name in link_names:  # walk up: a cycle never reaches the root
            seen: set[str] = set()
            node = name
            while node in parent_of and node not in seen:
                seen.add(node)
                node = parent_of[node]
            if node != roots[0]:
                add(
                    "joints",
                    "tree",
                    f"link {name!r} is in a cycle of joints, not connected to the head",
                )
                tree_ok = False
                break
    if not tree_ok:
        return out
    root = links[roots[0]]
    if not root.hull:
        add("links", "tree", f"the head {root.name!r} must be a hull link")
    children: dict[str, list[Joint]] = {}
    for j in v.joints:
        children.setdefault(j.parent, []).append(j)
    for name, js in children.items():
        hull_children = [j.name for j in js if links[j.child].hull]
        if len(hull_children) > 1:
            add(
                "joints",
                "chain",
                f"hull link {name!r} has {len(hull_children)} hull links after it "
                f"({', '.join(hull_children)}): the body must be one chain",
            )
    for j in v.joints:
        if not links[j.child].hull:
            if j.parent != root.name:
                add(
                    f"{jpath[j.name]}.parent",
                    "fins",
                    f"a fin's joint must hang from the head ({root.name!r})",
                )
            if j.child in children:
                add(
                    f"{jpath[j.name]}.child",
                    "fins",
                    f"fin link {j.child!r} cannot carry further joints",
                )
        elif not links[j.parent].hull:
            add(f"{jpath[j.name]}.parent", "chain", "a hull link cannot hang from a fin")

    order = [*v.body_joints, *v.fin_joints]
    if order != list(range(len(v.joints))):
        add(
            "joints",
            "order",
            "list the body chain's joints first, head to tail, then the fins' joints "
            f"(got {', '.join(j.name for j in v.joints)})",
        )

    # stations and limits
    body = v.body_joints
    last = 0.0
    for i in body:
        j = v.joints[i]
        if not j.station_m > last:
            add(
                f"{jpath[j.name]}.station_m",
                "order",
                f"body joints must lie strictly aft of the one before "
                f"({last:g} m), got {j.station_m:g} m",
            )
        last = max(last, j.station_m)
    if body and not v.joints[body[-1]].station_m < v.hull.end_station_m:
        add(
            "hull.end_station_m",
            "order",
            f"the hull must end aft of the last body joint "
            f"({v.joints[body[-1]].station_m:g} m), got {v.hull.end_station_m:g} m",
        )
    if v.hull.end_station_m > v.length_m:
        add(
            "hull.end_station_m",
            "order",
            f"must not lie aft of the tail tip (length_m {v.length_m:g}), got "
            f"{v.hull.end_station_m:g} m",
        )
    for j in v.joints:
        if not j.lower_deg < j.upper_deg:
            add(
                f"{jpath[j.name]}.lower_deg",
                "limits",
                f"lower_deg ({j.lower_deg:g}) must be below upper_deg ({j.upper_deg:g})",
            )
        servo = j.servo
        if not servo.min_us < servo.trim_us < servo.max_us:
            add(
                f"{jpath[j.name]}.servo",
                "pulses",
                "needs min_us < trim_us < max_us, got "
                f"{servo.min_us}, {servo.trim_us}, {servo.max_us}",
            )
        if j.station_m > v.length_m:
            add(
                f"{jpath[j.name]}.station_m",
                "order",
                f"lies aft of the tail tip ({v.length_m:g} m)",
            )

    # channels
    if len(v.joints) > MAX_CHANNELS:
        add(
            "joints",
            "channels",
            f"{len(v.joints)} joints need more than the {MAX_CHANNELS} servo channels "
            "SERVO_OUTPUT_RAW carries",
        )
    by_channel: dict[int, str] = {}
    for j in v.joints:
        other = by_channel.get(j.servo.channel)
        if other is not None:
            add(
                f"{jpath[j.name]}.servo.channel",
                "unique",
                f"channel {j.servo.channel} already drives {other}",
            )
        by_channel[j.servo.channel] = j.name

    # hull shape
    h = v.hull
    if h.shape == "spheroid":
        if (h.taper_start_station_m is None) != (h.taper_end_width_m is None):
            add("hull", "taper", "a taper needs both taper_start_station_m and taper_end_width_m")
        if h.taper_start_station_m is not None and not h.taper_start_station_m < h.end_station_m:
            add("hull.taper_start_station_m", "order", "the taper must start before the hull ends")
        if h.sections:
            add("hull.sections", "shape", "sections are for shape = 'sections', not 'spheroid'")
    else:
        if len(h.sections) < 2:
            add(
                "hull.sections",
                "missing",
                "shape = 'sections' needs at least two [[hull.sections]]",
            )
        stations = [s.station_m for s in h.sections]
        if stations and (stations[0] != 0.0 or abs(stations[-1] - h.end_station_m) > 1e-9):
            add(
                "hull.sections",
                "order",
                f"must run from the nose (0 m) to end_station_m ({h.end_station_m:g} m)",
            )
        if any(not a < b for a, b in itertools.pairwise(stations)):
            add("hull.sections", "order", "stations must increase strictly")
        for i, s in enumerate(h.sections):
            if s.width_m > h.width_m + 1e-12 or s.height_m > h.height_m + 1e-12:
                add(
                    f"hull.sections[{i}]",
                    "range",
                    "a section is wider or higher than the hull's width_m/height_m",
                )
        if h.taper_start_station_m is not None or h.taper_end_width_m is not None:
            add("hull", "shape", "taper_* keys are for shape = 'spheroid'")
    if not 0.0 < h.origin_station_m < v.length_m:
        add("hull.origin_station_m", "order", "the body frame's origin must lie inside the body")

    # volume
    if not out:
        volume = h.volume_m3(v.length_m)
        if volume > 0 and abs(v.displaced_volume_m3 - volume) > VOLUME_TOLERANCE * volume:
            add(
                "vehicle.displaced_volume_m3",
                "volume",
                f"{v.displaced_volume_m3:.6g} m³ differs from the hull "
                f"shape's {volume:.6g} m³ by "
                f"{100 * (v.displaced_volume_m3 / volume - 1):+.1f} % (more than "
                f"{100 * VOLUME_TOLERANCE:g} %): the shape or the volume is wrong",
            )

    # masses and inertias
    lpath = {ln.name: f"links[{i}] ({ln.name})" for i, ln in enumerate(v.links)}
    hull_links = [ln for ln in v.links if ln.hull]
    if h.mass_distribution == "given":
        missing = [ln.name for ln in hull_links if ln.mass_kg is None]
        for name in missing:
            add(
                f"{lpath[name]}.mass_kg",
                "missing",
                "mass_distribution = 'given' needs every hull link's mass_kg",
            )
        if not missing:
            total = sum(ln.mass_kg or 0.0 for ln in v.links)
            if abs(total - v.mass_kg) > MASS_TOLERANCE * v.mass_kg:
                add(
                    "links",
                    "mass",
                    f"the links' masses sum to {total:.6g} kg, not the vehicle's "
                    f"{v.mass_kg:.6g} kg ({100 * (total / v.mass_kg - 1):+.2f} %, more than "
                    f"{100 * MASS_TOLERANCE:g} %)",
                )
    else:
        for ln in v.links:
            for key in ("mass_kg", "com_m", "inertia_kg_m2"):
                if getattr(ln, key) is not None:
                    add(
                        f"{lpath[ln.name]}.{key}",
                        "mass",
                        "mass_distribution = 'uniform' derives it; "
                        "set mass_distribution = 'given' to give it",
                    )
    for ln in v.links:
        if (ln.com_m is None) != (ln.inertia_kg_m2 is None):
            add(
                lpath[ln.name],
                "mass",
                "give com_m and inertia_kg_m2 together (or neither: both from the shape)",
            )
        if ln.inertia_kg_m2 is not None:
            problem = _inertia_problem(ln.inertia_kg_m2)
            if problem:
                add(f"{lpath[ln.name]}.inertia_kg_m2", "inertia", problem)
        if not ln.hull and ln.mass_kg is not None:
            add(
                f"{lpath[ln.name]}.mass_kg",
                "mass",
                "a fin's own mass is not modelled; leave it out",
            )

    # foils
    fpath = {f.name: f"foils[{i}] ({f.name})" for i, f in enumerate(v.foils)}
    extent = _link_extents(v)
    for f in v.foils:
        p = fpath[f.name]
        if f.link not in links:
            add(f"{p}.link", "exists", f"names no link: {f.link!r}")
            continue
        if not math.isfinite(f.chord_m):
            add(p, "missing", "give chord_m or area_m2")
        ln = links[f.link]
        if ln.hull:
            if f.side != "centre":
                add(f"{p}.side", "foil", "a foil on a hull link sits on its axis: side = 'centre'")
            lo, hi = extent.get(f.link, (0.0, 0.0))
            if not lo <= f.leading_edge_station_m <= hi:
                add(
                    f"{p}.leading_edge_station_m",
                    "order",
                    f"lies outside its link {f.link!r} ({lo:g}–{hi:g} m)",
                )
        elif f.side == "centre":
            add(f"{p}.side", "foil", "a fin on its own link sits on the hull's side: left or right")
        if f.actuated_by is not None:
            if f.actuated_by not in jpath:
                add(f"{p}.actuated_by", "exists", f"names no joint: {f.actuated_by!r}")
            elif v.joints[v.joint_index(f.actuated_by)].child != f.link:
                add(
                    f"{p}.actuated_by",
                    "foil",
                    f"joint {f.actuated_by!r} does not move link {f.link!r}",
                )
            elif (
                v.joints[v.joint_index(f.actuated_by)].axis != "pitch"
                or f.orientation != "horizontal"
            ):
                add(
                    f"{p}.actuated_by",
                    "foil",
                    "a fin turns about its span: a horizontal fin on a pitch joint",
                )
    fin_links = {v.joints[i].child for i in v.fin_joints}
    for name in fin_links:
        carried = [f.name for f in v.foils if f.link == name]
        if len(carried) != 1:
            add(lpath[name], "fins", f"a fin's link carries exactly one foil, got {len(carried)}")
    for i in v.fin_joints:
        j = v.joints[i]
        f_on = [f for f in v.foils if f.link == j.child]
        if f_on and f_on[0].actuated_by != j.name:
            add(
                f"{fpath[f_on[0].name]}.actuated_by",
                "foil",
                f"the fin on {j.child!r} turns with {j.name!r}: actuated_by = {j.name!r}",
            )

    for i in v.fin_joints:  # a fin turns about its span through its quarter chord
        j = v.joints[i]
        for f in v.foils:
            if (
                f.link == j.child
                and math.isfinite(f.chord_m)
                and abs(f.quarter_chord_station_m - j.station_m) > 1e-3
            ):
                add(
                    f"{jpath[j.name]}.station_m",
                    "fins",
                    f"a fin's joint is its pivot, the quarter chord of "
                    f"{f.name!r} at {f.quarter_chord_station_m:.4g} m; got {j.station_m:g} m",
                )

    # gait and control roles
    gait = v.gait
    roles: tuple[tuple[str, Sequence[str]], ...] = (
        ("gait.joints", gait.joints),
        ("control.steering_joints", v.control.steering_joints),
        ("control.propulsion_joints", v.control.propulsion_joints),
    )
    for field_name, role_joints in roles:
        for k, name in enumerate(role_joints):
            if name not in jpath:
                add(
                    f"{field_name}[{k}]",
                    "exists",
                    f"names no joint: {name!r} (joints: {', '.join(joint_names)})",
                )
            elif field_name != "gait.joints" and name not in gait.joints:
                add(
                    f"{field_name}[{k}]", "role", f"{name!r} is not driven by the CPG (gait.joints)"
                )
        for name in _duplicates(list(role_joints)):
            add(field_name, "unique", f"names {name!r} twice")
    if len(gait.amplitude_deg) != len(gait.joints):
        add(
            "gait.amplitude_deg",
            "count",
            f"needs one amplitude per gait joint ({len(gait.joints)}), got "
            f"{len(gait.amplitude_deg)}",
        )
    for k, a in enumerate(gait.amplitude_deg):
        if not 0.0 <= a <= gait.amplitude_max_deg:
            add(
                f"gait.amplitude_deg[{k}]",
                "range",
                f"must be in [0, amplitude_max_deg = {gait.amplitude_max_deg:g}], got {a:g}",
            )
    lo, hi = gait.validation_fit_range_hz
    if not lo < hi:
        add(
            "gait.validation_fit_range_hz",
            "range",
            f"needs [low, high] with low < high, got [{lo:g}, {hi:g}]",
        )
    if 1_000_000 % v.control.control_rate_hz:
        add("control.control_rate_hz", "period", "must divide 1 000 000 (the period in whole µs)")
    if not gait.frequency_hz <= gait.frequency_max_hz:
        add(
            "gait.frequency_hz",
            "range",
            f"must not exceed frequency_max_hz ({gait.frequency_max_hz:g})",
        )
    gait_joints = set(gait.joints)
    for i in v.fin_joints:
        if v.joints[i].name in gait_joints:
            add(
                "gait.joints",
                "role",
                f"{v.joints[i].name!r} turns a fin; the CPG drives body joints",
            )
    ctl = v.control
    if len(ctl.steering_offset_deg) != len(ctl.steering_joints):
        add(
            "control.steering_offset_deg",
            "count",
            f"needs one offset per steering joint ({len(ctl.steering_joints)}), "
            f"got {len(ctl.steering_offset_deg)}",
        )
    for k, x in enumerate(ctl.steering_offset_deg):
        if not 0.0 <= x <= ctl.steering_offset_max_deg:
            add(
                f"control.steering_offset_deg[{k}]",
                "range",
                "must be in [0, steering_offset_max_deg = "
                f"{ctl.steering_offset_max_deg:g}], got {x:g}",
            )

    # sensors
    for link_key, station_key in (
        ("gps_antenna_link", "gps_antenna_station_m"),
        ("imu_link", "imu_station_m"),
    ):
        name = getattr(v.sensors, link_key)
        if name not in links:
            add(f"sensors.{link_key}", "exists", f"names no link: {name!r}")
        elif name != root.name:
            add(
                f"sensors.{link_key}",
                "sensors",
                f"must be the head ({root.name!r}): the heading is the head's",
            )
        else:
            lo, hi = extent[root.name]
            station = getattr(v.sensors, station_key)
            if not lo <= station <= hi:
                add(f"sensors.{station_key}", "order", f"lies outside the head ({lo:g}–{hi:g} m)")

    # references
    for k, r in enumerate(v.references):
        p = f"references[{k}]"
        units = REFERENCE_QUANTITIES[r.quantity]
        if r.unit not in units:
            add(
                f"{p}.unit",
                "unit",
                f"{r.quantity} is given in {' or '.join(units)}, got {r.unit!r}",
            )
        if (r.value is None) == (r.range is None):
            add(p, "value", "give exactly one of value and range")
        if r.range is not None and not r.range[0] < r.range[1]:
            add(f"{p}.range", "range", "needs [low, high] with low < high")
        if r.quantity == "speed" and r.frequency_hz is None:
            add(f"{p}.frequency_hz", "missing", f"a {r.quantity} is measured at a frequency")
    return out


def _link_extents(v: Vehicle) -> dict[str, tuple[float, float]]:
    """Stations each hull link spans: from its joint (the nose for the head) to the next
    joint (the tail tip for the last)."""
    names = v.hull_links
    edges = [0.0, *(v.joints[i].station_m for i in v.body_joints), v.length_m]
    return {name: (edges[k], edges[k + 1]) for k, name in enumerate(names)}


def _inertia_problem(m: tuple[tuple[float, float, float], ...]) -> str:
    """Why a 3×3 inertia is not one ("" if it is): symmetric, positive definite."""
    for i in range(3):
        for j in range(i + 1, 3):
            if abs(m[i][j] - m[j][i]) > 1e-12 * max(1.0, abs(m[i][j])):
                return f"must be symmetric: [{i}][{j}] = {m[i][j]:g} but [{j}][{i}] = {m[j][i]:g}"
    # Sylvester's criterion: every leading principal minor > 0
    d1 = m[0][0]
    d2 = m[0][0] * m[1][1] - m[0][1] * m[1][0]
    d3 = (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )
    if not (d1 > 0 and d2 > 0 and d3 > 0):
        return "must be positive definite (its leading minors are not all > 0)"
    return ""
