"""dolphin-plant identify (issue 26) on a small scale: a robot whose truth we know — the
dolphin's file with two coefficients moved — flies the start of the identification
programme in mode SYSID (the firmware's Vehicle and the plant in one process, the ground
station's link in memory), its telemetry written as the .tlog a ground station records;
identified from the default file. Then every bad input's exit code 2 and reason, and the
log readers' counts of what was wrong with a log. The full study: docs/identification.md."""

from __future__ import annotations

import csv
import json
import math
import struct
from pathlib import Path

import pytest
import tomlkit

import vehicles
from firmware_py.modes import ModeId
from groundstation.client import VehicleClient
from groundstation.link import mavlink
from sitl_plant.cli import main
from sitl_plant.identify.logs import read_csv, read_tlog
from sitl_plant.scenario import Scenario
from sitl_runner.inprocess import InMemoryTransport, InProcessSim
from vehicles.coefficients import set_coefficient

FLIGHT_S = 30.0  # the programme's first straight run (its first 20 s) and part of the second
# the robot's truth: the hull's cross-flow Cn +30 %, the fluke's lift slope −25 %
CN_FILE, SLOPE_FILE = 1.1, 3.482  # the dolphin's (its fluke's slope: Helmbold's at its AR)
TRUTH = {"hull.cross_flow_cn": CN_FILE * 1.3, "foils.fluke.lift_slope_per_rad": SLOPE_FILE * 0.75}
STREAM_INTERVAL_US = 10_000  # asked for: every link loop (50 Hz) sends the pulses and pose


def robot_file(path: Path) -> Path:
    doc = tomlkit.parse(vehicles.resolve("dolphin").read_text(encoding="utf-8"))
    for name, value in TRUTH.items():
        set_coefficient(doc, name, value)
    path.write_text(tomlkit.dumps(doc), encoding="utf-8")
    return path


def fly_sysid(vehicle: Path, seconds: float, tlog: Path) -> None:
    """Arm, enter SYSID and record the vehicle's telemetry for ``seconds`` of simulation
    (ideal sensors: the small scale tests the pipeline; the noisy study is the docs')."""
    sim = InProcessSim(
        Scenario(vehicle=str(vehicle), open_water=True, ideal_sensors=True),
        {"FENCE_ENABLE": 0},
    )
    sim.exchange()
    client = VehicleClient(InMemoryTransport(sim))
    client.wait_heartbeat(10.0)
    for msg_id in (
        mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
        mavlink.MAVLINK_MSG_ID_ATTITUDE,
        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    ):
        assert client.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, STREAM_INTERVAL_US) == 0
    ctrl = sim.vehicle.controller
    for _ in range(500):
        if ctrl.status().nav_valid:
            break
        sim.advance()
        sim.service_link()
    client.arm()
    client.set_mode("SYSID")
    sim.gcs_outbox.clear()  # the log starts in SYSID
    t_end = sim.sim_s + seconds
    with tlog.open("wb") as f:
        while sim.sim_s < t_end:
            assert ctrl.modes.id == ModeId.SYSID
            sim.advance()
            sim.service_link()
            stamp = struct.pack(">Q", round(sim.sim_s * 1e6))
            while sim.gcs_outbox:
                f.write(stamp + sim.gcs_outbox.popleft())


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("identify")
    robot = robot_file(d / "robot.toml")
    tlog = d / "flight.tlog"
    fly_sysid(robot, FLIGHT_S, tlog)
    return robot, tlog


def test_the_programme_is_flown_and_the_tlog_read(flight: tuple[Path, Path]) -> None:
    _, tlog = flight
    log = read_tlog(tlog, vehicles.load("dolphin"))
    assert log.sysid == 1
    assert log.duration_s == pytest.approx(FLIGHT_S, abs=0.5)
    assert log.pulse_rate_hz == pytest.approx(50.0, rel=0.05)
    assert log.position_source == "GLOBAL_POSITION_INT" and log.heading_source == "ATTITUDE"
    assert log.counts.clock_jumps == 0 and log.counts.pulse_gaps == 0
    # the first straight run: the gait at its amplitude, no steering offset (the tail's
    # joint, J7, swings about its trim, 1500 µs) — the programme's first manoeuvre
    first = log.pulses_us[(log.pulse_t_s > 5.0) & (log.pulse_t_s < 15.0), 6]
    assert abs(float(first.mean()) - 1500.0) < 15.0 and float(first.max() - first.min()) > 100.0


def test_two_coefficients_from_a_short_log(flight: tuple[Path, Path], tmp_path: Path) -> None:
    _, tlog = flight
    out, report = tmp_path / "fitted.toml", tmp_path / "report"
    names = ",".join(TRUTH)
    argv = ["identify", "--log", str(tlog), "--fit", names, "--out", str(out)]
    argv += ["--report", str(report), "--workers", "1", "--bootstrap", "50"]
    assert main(argv) == 0
    data = json.loads((report / "report.json").read_text(encoding="utf-8"))
    fits = {c["name"]: c for c in data["coefficients"]}
    for name, c in fits.items():  # the figures of docs/identification.md (pytest -s)
        print(
            f"\n{name}: truth {TRUTH[name]:.4g}, fitted {c['first_fit']:.4g} ± {c['std']:.2g} "
            f"({100 * (c['first_fit'] / TRUTH[name] - 1):+.1f} %), identifiable "
            f"{c['identifiable']} {c['reason']}"
        )
    held = data["held_out"]
    print(f"cost: file {data['cost']['file']:.4g}; held out {held['file']} → {held['fitted']}")
    # the straight runs determine the thrust: the lift slope, fitted with the cross-flow Cn,
    # is the truth's within 10 % and within its standard error of it ...
    slope = fits["foils.fluke.lift_slope_per_rad"]
    truth = TRUTH["foils.fluke.lift_slope_per_rad"]
    assert abs(slope["first_fit"] - truth) < 0.1 * truth
    assert abs(slope["first_fit"] - truth) < 2.0 * slope["std"]
    # ... the cross-flow drag, which a straight run hardly excites, much less well
    cn = fits["hull.cross_flow_cn"]
    assert cn["std"] / cn["first_fit"] > 2.0 * slope["std"] / slope["first_fit"]
    # the fit explains the log: its cost (the profile's through the fit) falls tenfold
    # from the file's
    assert min(cost for _, cost in slope["profile"]) < 0.1 * data["cost"]["file"]
    # what is called identifiable is the truth's within 10 %; the fitted file loads and says
    # where it came from
    for name, c in fits.items():
        if c["identifiable"]:
            assert abs(c["value"] - TRUTH[name]) < 0.1 * TRUTH[name], name
    fitted = tomlkit.parse(out.read_text(encoding="utf-8"))
    provenance = fitted["identification"]["provenance"]  # type: ignore[index]
    assert str(tlog) in str(provenance["log"])  # type: ignore[index]
    assert vehicles.load(str(out)).length_m == vehicles.load("dolphin").length_m
    assert (report / "tracks.png").stat().st_size > 0


# -- bad input: each a clear error, exit 2, nothing written --------------------------------


def write_csv(path: Path, rows: list[dict[str, float]]) -> Path:
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def csv_rows(times: list[float]) -> list[dict[str, float]]:
    """A dolphin swimming north at 0.3 m/s, its joints beating at 0.6 Hz."""
    channels = vehicles.load("dolphin").channels
    rows = []
    for t in times:
        row = {"time_s": t, "x_m": 0.3 * t, "y_m": 0.0, "heading_deg": 0.0}
        for c in channels:
            row[f"ch{c}_us"] = 1500.0 + 200.0 * math.sin(2 * math.pi * 0.6 * t)
        rows.append(row)
    return rows


def test_bad_inputs_exit_2_with_the_reason(
    flight: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, tlog = flight
    short = write_csv(tmp_path / "short.csv", csv_rows([k * 0.02 for k in range(100)]))
    garbage = tmp_path / "garbage.tlog"
    garbage.write_bytes(b"\x00not a log" * 50)
    bounds = tmp_path / "bad_bounds.toml"
    text = vehicles.resolve("dolphin").read_text(encoding="utf-8")
    bounds.write_text(text.replace("lower = 0.4\nupper = 2.0", "lower = 2.0\nupper = 0.4"))
    assert "lower = 2.0\nupper = 0.4" in bounds.read_text()
    cases = [
        (["--log", str(tmp_path / "none.tlog")], "no such log"),
        (["--log", str(garbage)], "not a MAVLink log"),
        (["--log", str(tlog), "--sysid", "7"], "a log of another vehicle"),
        (["--log", str(short)], "shorter than one segment"),
        (["--log", str(tlog), "--fit", "hull.no_such_thing"], "hull.no_such_thing"),
        (["--log", str(tlog), "--vehicle", str(bounds)], "lower"),
    ]
    out = tmp_path / "fitted.toml"
    for extra, reason in cases:
        argv = ["identify", "--fit", "hull.cross_flow_cn", "--out", str(out), *extra]
        if "--fit" in extra:
            argv[1:3] = []
        with pytest.raises(SystemExit) as stop:
            raise SystemExit(main(argv))
        err = capsys.readouterr().err
        assert stop.value.code == 2, (extra, err)
        assert reason in err, (extra, err)
        assert "Traceback" not in err
        assert not out.exists()


# -- the log readers: what was wrong with a log, counted, not fatal -------------------------


def test_a_csv_logs_gaps_and_clock_jumps_are_counted(tmp_path: Path) -> None:
    times = [k * 0.02 for k in range(1000)]  # 20 s at 50 Hz
    times = times[:300] + times[350:]  # a 1 s gap at 6 s
    times = times[:600] + [t - 30.0 for t in times[600:]]  # the clock jumps back 30 s
    rows = csv_rows(times)
    rows[100]["x_m"] = "oops"  # type: ignore[assignment]
    path = write_csv(tmp_path / "log.csv", rows)
    log = read_csv(path, vehicles.load("dolphin"))
    assert log.counts.clock_jumps == 1
    assert log.counts.pulse_gaps == 1 and log.counts.pose_gaps == 1
    assert log.counts.bad_records == 1
    assert log.position_source == "CSV x_m, y_m" and log.heading_source == "CSV heading_deg"


def test_a_csv_without_pulses_is_refused_with_the_reason(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rows = [{k: v for k, v in r.items() if k != "ch3_us"} for r in csv_rows([0.0, 0.02, 0.04])]
    path = write_csv(tmp_path / "no_pulses.csv", rows)
    argv = ["identify", "--log", str(path), "--fit", "hull.cross_flow_cn", "--out", "x.toml"]
    assert main(argv) == 2
    assert "ch3_us missing" in capsys.readouterr().err
