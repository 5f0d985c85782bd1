"""Tracking figures from synthetic logs whose answer is known, and the plots."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from groundstation.link import mavlink
from groundstation.mission import waypoints_from_ned, write_wpl
from groundstation.plot import plot_error, plot_report, plot_trajectories
from groundstation.report import ESTIMATE_NOTE, analyse_tlog, format_report
from tests.groundstation.synth import HOME, SynthLog

LINE = waypoints_from_ned(HOME, [(0.0, 1.0), (5.0, 1.0), (10.0, 1.0)], radius_m=0.3)
OFFSETS = [0.1, -0.2, 0.3, 0.0, -0.1]  # east offsets from the line during the run [m]
E7_TOL = 0.015  # positions and waypoints travel as 1e-7° (≈ 1 cm)
START = mavlink.MAV_CMD_MISSION_START


def run_log(
    path: Path, *, reach: bool = True, leave_at: float | None = None, auto_hb_at: float = 3.5
) -> Path:
    log = SynthLog(path)
    log.heartbeat(0.0)
    log.home(0.1)
    log.upload(1.0, LINE)
    refused = waypoints_from_ned(HOME, [(0.0, 0.0), (3.0, 3.0)])
    log.upload(1.5, refused, result=mavlink.MAV_MISSION_INVALID_PARAM5_X)  # not the mission
    log.position(2.0, 0.0, 3.0, boot_s=20.0)  # before the start: not counted
    log.command_ack(3.0, START)
    log.heartbeat(auto_hb_at, mode=3, armed=True)
    for i, offset in enumerate(OFFSETS):
        t = 4.0 + i
        if leave_at is not None and t > leave_at:
            break
        log.position(t, 2.0 * i, 1.0 + offset, boot_s=10.0 * t)  # vehicle clock ×10
    if leave_at is not None:
        log.heartbeat(leave_at, mode=16, armed=True)
    if reach:
        log.reached(8.5, 1)
        log.reached(9.0, 2)
    log.position(10.0, 10.0, 6.0, boot_s=100.0)  # after the last waypoint: not counted
    return log.close()


def test_completed_run(tmp_path: Path) -> None:
    rep = analyse_tlog(run_log(tmp_path / "run.tlog"))
    assert rep.mission == LINE and rep.mission_source == "uploaded"
    assert rep.home_source == "HOME_POSITION" and rep.position_source == "GLOBAL_POSITION_INT"
    assert rep.started and rep.start_event == "MAV_CMD_MISSION_START accepted"
    assert rep.completed and rep.end_event == "last MISSION_ITEM_REACHED"
    assert rep.samples == 5
    assert rep.error_m == pytest.approx(np.abs(OFFSETS), abs=E7_TOL)
    assert rep.rmse_m == pytest.approx(math.sqrt(np.mean(np.square(OFFSETS))), abs=E7_TOL)
    assert rep.mae_m == pytest.approx(np.mean(np.abs(OFFSETS)), abs=E7_TOL)
    assert rep.max_m == pytest.approx(0.3, abs=E7_TOL)
    assert rep.duration_s == pytest.approx(40.0)  # vehicle clock, samples 4 s … 8 s at ×10
    assert rep.wall_s == pytest.approx(5.99)  # log clock: ACK at 3.01 s → reached at 9 s
    assert rep.t_s == pytest.approx([0, 10, 20, 30, 40])
    assert len(rep.all_xy) == 7 and ESTIMATE_NOTE in rep.notes
    d = rep.to_dict()
    assert {"rmse_m", "mae_m", "completed", "duration_s", "samples"} <= d.keys()
    assert d["completed"] is True and d["error_of"] == "reported (estimated) position"
    text = format_report(rep)
    assert "RMSE" in text and "completed  yes" in text and "estimated" in text


def test_a_gap_in_the_log_does_not_move_the_start(tmp_path: Path) -> None:
    # separate dolphin-gcs commands appending to one log: the first AUTO heartbeat comes
    # seconds after the MISSION_START ack
    rep = analyse_tlog(run_log(tmp_path / "gap.tlog", auto_hb_at=6.0))
    assert rep.start_event == "MAV_CMD_MISSION_START accepted" and rep.samples == 5


def test_start_by_do_set_mode_auto(tmp_path: Path) -> None:
    log = SynthLog(tmp_path / "mode.tlog")
    log.heartbeat(0.0, mode=16, armed=True)
    log.home(0.1)
    log.upload(1.0, LINE)
    log.gcs_sends(
        3.0, mavlink.MAVLink_command_long_message(1, 1, 176, 0, 1, 3, 0, 0, 0, 0, 0)
    )  # DO_SET_MODE custom AUTO
    log.vehicle_sends(3.01, mavlink.MAVLink_command_ack_message(176, 0, 0, 0, 255, 190))
    log.position(4.0, 5.0, 1.2)
    log.heartbeat(4.5, mode=3, armed=True)
    log.reached(5.0, 2)
    rep = analyse_tlog(log.close())
    assert rep.start_event == "DO_SET_MODE AUTO accepted" and rep.completed
    assert rep.error_m == pytest.approx([0.2], abs=E7_TOL)


def test_run_that_leaves_auto_is_not_completed(tmp_path: Path) -> None:
    rep = analyse_tlog(run_log(tmp_path / "left.tlog", reach=False, leave_at=6.5))
    assert not rep.completed and rep.end_event == "left AUTO"
    assert rep.samples == 3
    assert rep.error_m == pytest.approx(np.abs(OFFSETS[:3]), abs=E7_TOL)


def test_run_without_the_end_runs_to_the_end_of_the_log(tmp_path: Path) -> None:
    rep = analyse_tlog(run_log(tmp_path / "open.tlog", reach=False))
    assert not rep.completed and rep.end_event == "end of log"
    assert rep.samples == 6  # the last position too


def test_downloaded_mission_and_start_from_the_heartbeat(tmp_path: Path) -> None:
    # a recording that began during the run: the vehicle is in AUTO, then the mission is
    # downloaded (as dolphin-gcs record does first)
    log = SynthLog(tmp_path / "dl.tlog")
    log.heartbeat(0.0, mode=3, armed=True)
    log.gcs_sends(0.1, mavlink.MAVLink_mission_request_list_message(1, 1, 0))
    log.vehicle_sends(0.12, mavlink.MAVLink_mission_count_message(255, 190, len(LINE), 0))
    for seq, it in enumerate(LINE):
        log.vehicle_sends(
            0.14 + 0.02 * seq,
            mavlink.MAVLink_mission_item_int_message(
                255, 190, seq, it.frame, 16, 0, 1, 0, 0.3, 0, math.nan, it.lat_e7, it.lon_e7,
                0, 0,
            ),
        )  # fmt: skip
    log.position(1.0, 4.0, 1.25)
    log.reached(2.0, 2)
    rep = analyse_tlog(log.close())
    assert rep.mission_source == "downloaded" and rep.mission == LINE
    assert rep.start_event == "HEARTBEAT in AUTO" and rep.completed
    assert rep.error_m == pytest.approx([0.25], abs=E7_TOL)
    assert rep.home_source == "waypoint 0"  # no HOME_POSITION: origin at waypoint 0


def test_no_start_means_no_figures(tmp_path: Path) -> None:
    log = SynthLog(tmp_path / "idle.tlog")
    log.heartbeat(0.0)
    log.upload(1.0, LINE)
    log.position(2.0, 1.0, 1.0)
    rep = analyse_tlog(log.close())
    assert not rep.started and rep.samples == 0 and math.isnan(rep.rmse_m)
    assert any("no mission start" in n for n in rep.notes)
    assert rep.to_dict()["rmse_m"] is None


def test_a_given_mission_replaces_the_logs(tmp_path: Path) -> None:
    shifted = waypoints_from_ned(HOME, [(0.0, 1.1), (10.0, 1.1)])
    rep = analyse_tlog(run_log(tmp_path / "run.tlog"), mission=shifted)
    assert rep.mission_source == "given"
    assert rep.error_m == pytest.approx(np.abs(np.array(OFFSETS) - 0.1), abs=E7_TOL)
    write_wpl(tmp_path / "m.wpl", shifted)  # the CLI reads it from a file (test_cli)


def test_plot_report_writes_a_png(tmp_path: Path) -> None:
    rep = analyse_tlog(run_log(tmp_path / "run.tlog"))
    out = plot_report(rep, tmp_path / "fig.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_functions_draw_on_a_given_axes() -> None:
    fig, (top, bottom) = plt.subplots(2, 1)
    path = np.array([[0.0, 1.0], [10.0, 1.0]])
    plot_trajectories(top, path, {"a": np.array([[0, 1.1], [5, 0.9]]), "b": []}, title="t")
    plot_error(bottom, [0, 1, 2], [0.1, 0.2, 0.0], label="err")
    assert top.yaxis_inverted()  # east points down the page, north to the right
    assert len(top.lines) == 3  # path, waypoints, "a" ("b" is empty)
    assert top.get_xlim()[0] < 0.0 and top.get_xlim()[1] > 15.0  # the pool is in view
    plt.close(fig)
