"""dolphin-gcs without a vehicle: help texts, usage errors, exit codes, offline report and
plot, the parameter documentation and the monitor's text."""

from __future__ import annotations

import json
import math
import socket
from pathlib import Path

import pytest

from groundstation.cli import main
from groundstation.link import mavlink
from groundstation.monitor import format_snapshot, take_snapshot
from groundstation.paramdoc import load_param_doc, parse_param_doc
from tests.groundstation.synth import SynthLog
from tests.groundstation.test_client import session
from tests.groundstation.test_report import run_log
from tests.support import free_port

VEHICLE_COMMANDS = [
    ["upload"], ["download"], ["clear"], ["arm"], ["disarm"], ["mode"], ["start"],
    ["param", "get"], ["param", "set"], ["param", "list"], ["monitor"], ["record"],
]  # fmt: skip
LOG_COMMANDS = [["report"], ["plot"]]
LIVE_VIEWS = [["monitor"], ["record"]]  # on the vehicle's first output; commands on its second


@pytest.mark.parametrize("words", [*VEHICLE_COMMANDS, *LOG_COMMANDS, ["param"], []])
def test_every_command_has_help(words: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main([*words, "--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: dolphin-gcs {' '.join(words)}".rstrip())
    if words in VEHICLE_COMMANDS:
        port = 14550 if words in LIVE_VIEWS else 14551
        assert "--connect URL" in out and f"udpin:127.0.0.1:{port}" in out and "--timeout" in out


def test_upload_help_shows_the_papers_defaults(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["upload", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    for text in (
        "--mission FILE, --wpl FILE",
        "(default 0.5 m × L / 0.758 m)",  # the paper's, in the vehicle's body lengths
        "(default 3)",
        "(default 10 m × L / 0.758 m)",
    ):
        assert text in out


def test_the_mission_file_is_mission_everywhere_and_wpl_its_alias(tmp_path: Path) -> None:
    from groundstation.cli import build_parser
    from sitl_runner.cli import build_parser as sitl_parser

    f = str(tmp_path / "m.waypoints")
    for parser, words in (
        (build_parser(), ["upload"]),
        (build_parser(), ["report", "x.tlog"]),
        (build_parser(), ["plot", "x.tlog", "-o", "x.png"]),
        (sitl_parser(), ["run"]),
    ):
        for option in ("--mission", "--wpl"):
            assert parser.parse_args([*words, option, f]).mission == Path(f)


@pytest.mark.parametrize(
    "argv",
    [[], ["fly"], ["upload", "--points", "1"], ["mode"], ["param", "set", "X"],
     ["record"], ["plot", "x.tlog"], ["arm", "--timeout", "-1"]],
)  # fmt: skip
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert "usage:" in capsys.readouterr().err


def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.wpl"
    bad.write_text("not a mission\n")
    for argv in (
        ["monitor", "--connect", "udpin:127.0.0.255:14550"],
        ["monitor", "--connect", "udpin:192.168.1.2:14550"],  # needs --allow-remote
        ["upload", "--mission", str(bad)],
        ["report", str(tmp_path / "missing.tlog")],
        ["record", str(tmp_path / "x.tlog"), "--stream-hz", "0"],
    ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("dolphin-gcs: error: ") and err.count("\n") == 1


def test_no_vehicle_exits_3(capsys: pytest.CaptureFixture[str]) -> None:
    port = free_port(socket.SOCK_DGRAM)
    url = f"udpin:127.0.0.1:{port}"
    assert main(["arm", "--connect", url, "--timeout", "0.3"]) == 3
    err = capsys.readouterr().err
    assert err == f"dolphin-gcs: error: no heartbeat from a vehicle within 0.3 s on {url}\n"


def test_report_and_plot_offline(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = run_log(tmp_path / "run.tlog")
    assert main(["report", str(log)]) == 0
    assert "RMSE" in capsys.readouterr().out
    assert main(["report", str(log), "--json"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["completed"] is True and figures["samples"] == 5
    assert figures["rmse_m"] == pytest.approx(0.1732, abs=0.015)
    assert main(["plot", str(log), "-o", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").stat().st_size > 10_000


def test_report_with_a_given_mission_and_home(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tests.groundstation.test_report import test_a_given_mission_replaces_the_logs

    test_a_given_mission_replaces_the_logs(tmp_path)  # writes m.wpl
    log = run_log(tmp_path / "run.tlog")
    argv = ["report", str(log), "--json", "--mission", str(tmp_path / "m.wpl")]
    assert main([*argv, "--home", "47.397742,8.545594,488"]) == 0
    assert json.loads(capsys.readouterr().out)["mission_source"] == "given"


def test_report_without_a_run_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log = SynthLog(tmp_path / "idle.tlog")
    log.heartbeat(0.0)
    assert main(["report", str(log.close())]) == 1
    assert "no mission start" in capsys.readouterr().err


def test_param_doc_from_the_checkout() -> None:
    docs = load_param_doc()
    assert docs["VEH_LENGTH"].unit == "m" and docs["VEH_LENGTH"].range == "0.1 … 10.0"
    assert docs["SCHED_LOOP_HZ"].type == "int"
    assert "|ALOS sideslip" in docs["LOS_BETA_MAX"].description  # an escaped pipe
    assert load_param_doc(Path("/nonexistent/parameters.md")) == {}
    assert parse_param_doc("| name | type |\n|---|---|\nno table\n") == {}


def test_monitor_snapshot_text() -> None:
    link, client, clock = session()
    client.home_position()
    assert "mission   —" in format_snapshot(take_snapshot(client, None, clock.t))
    current = mavlink.MAVLink_mission_current_message(0, 65535, 1, 0)  # NO_MISSION
    link.inbox.append(link.gcs.parse(link.vehicle.pack(current)))
    client.pump(1.5)
    snap = take_snapshot(client, None, clock.t)
    text = format_snapshot(snap)
    assert "mode      STANDBY   armed no   status STANDBY" in text
    assert "mission   no mission" in text and "heartbeat" in text and "(ok)" in text
    assert "lost (0.0 %)" in text
    late = format_snapshot(take_snapshot(client, None, clock.t + 10.0))
    assert "(LOST)" in late
    assert "depth     —   climb —" in text  # nothing of the depth streams yet


def test_monitor_shows_depth_as_ardusub_reports_it() -> None:
    # Given the vehicle 0.25 m down (relative_alt −250 mm), rising, pitched up, its Bar30
    link, client, _ = session()
    for msg in (
        mavlink.MAVLink_global_position_int_message(0, 0, 0, 487_750, -250, 0, 0, -5, 0),
        mavlink.MAVLink_vfr_hud_message(0.2, 0.2, 90, 0, -0.25, 0.05),
        mavlink.MAVLink_attitude_message(0, 0.0, math.radians(5.0), 0.0, 0.0, 0.0, 0.0),
        mavlink.MAVLink_scaled_pressure2_message(0, 1037.7, 0.0, 2000, 0),
    ):
        link.inbox.append(link.gcs.parse(link.vehicle.pack(msg)))
    client.pump(0.5)
    text = format_snapshot(take_snapshot(client, None, 0.5))
    # then the monitor shows a depth (+ down), the climb, pitch and the pressure
    assert "depth     0.25 m   climb +0.05 m/s   roll +0.0°   pitch +5.0°" in text
    assert "pressure 1037.7 hPa" in text
