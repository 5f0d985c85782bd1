"""The processes as processes: several vehicles on one Zenoh network, a firmware that stops
answering, and the dolphin-sitl launcher's start, stop and failure behaviour."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from sitl_runner.launcher import SitlConfig, SitlProcesses, free_tcp_port, free_udp_port
from tests.support import make_certificates, wait_for


def test_two_vehicles_on_one_zenoh_router_do_not_hear_each_other(tmp_path) -> None:
    router_port = free_tcp_port()
    router_endpoint = f"tcp/127.0.0.1:{router_port}"
    router = subprocess.Popen(
        [sys.executable, "-m", "mavzenoh.router", "--listen", router_endpoint],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    vehicles = []
    try:
        assert router.stdout is not None and b"listening" in router.stdout.readline()
        for sysid in (1, 2):
            config = SitlConfig(
                run_dir=tmp_path / f"vehicle{sysid}",
                sysid=sysid,
                zenoh_port=router_port,
                zenoh_router=router_endpoint,
                gcs_urls=(f"udpout:127.0.0.1:{free_udp_port()}",),
                duration_s=15.0,
            )
            procs = SitlProcesses(config)
            procs.start()
            vehicles.append(procs)
        for procs in vehicles:
            wait_for(procs.plant_finished, 120.0, "a plant to finish its 15 s")
        for procs in vehicles:
            assert procs.stop() == {"dolphin-plant": 0, "dolphin-fw": 0}
    finally:
        for procs in vehicles:
            procs.stop()
        router.send_signal(signal.SIGINT)
        router.wait(10)
    for procs in vehicles:
        plant = json.loads(procs.config.plant_stats.read_text())
        fw = json.loads(procs.config.fw_stats.read_text())
        c = plant["counters"]
        # every answer was for this plant's own frames, and each firmware saw only its plant
        assert c["answers"] == plant["steps"] == 750
        assert c["answers_late"] == c["answers_unexpected"] == 0
        assert plant["frames_dropped"] == 0
        assert fw["frames"]["ticks"] == 750
        assert fw["frames"]["duplicates"] == fw["frames"]["out_of_order"] == 0


def test_the_plant_stops_with_a_clear_error_when_the_firmware_goes_silent(tmp_path) -> None:
    config = SitlConfig(
        run_dir=tmp_path / "silent",
        zenoh_port=0,
        gcs_urls=(f"udpout:127.0.0.1:{free_udp_port()}",),
        peer_timeout_s=2.0,
    )
    procs = SitlProcesses(config)
    procs.start()
    try:
        assert procs.firmware is not None and procs.plant is not None
        wait_for(lambda: config.truth_log.exists() and config.truth_log.stat().st_size > 2000,
                 60.0, "the run to be under way")  # fmt: skip
        procs.firmware.kill()
        code = procs.plant.wait(timeout=30)
    finally:
        procs.stop()
    assert code == 3
    log = (config.run_dir / "plant.log").read_text()
    assert "did not answer the frame" in log and "is dolphin-fw running?" in log
    plant = json.loads(config.plant_stats.read_text())
    assert "did not answer" in plant["error"]


def _launcher(tmp_path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "sitl_runner.cli", "--run-dir", str(tmp_path / "sitl"),
         "--zenoh-port", str(free_tcp_port()),
         "--gcs", f"udpout:127.0.0.1:{free_udp_port()}",
         "--gcs", f"udpout:127.0.0.1:{free_udp_port()}", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip


def _stop_launcher(launcher: subprocess.Popen[str], run_dir) -> None:
    """After a failed test: stop the launcher as Ctrl-C would (it stops its processes),
    then kill it and whatever of its processes is left (killing only the launcher left
    the plant and the firmware running)."""
    if launcher.poll() is None:
        launcher.send_signal(signal.SIGINT)
        try:
            launcher.wait(timeout=30)
        except subprocess.TimeoutExpired:
            launcher.kill()
            launcher.wait(timeout=10)
    pids = run_dir / "pids.json"
    for pid in json.loads(pids.read_text()).values() if pids.exists() else ():
        try:  # still ours: its command line names this run's directory (pids get reused)
            ours = str(run_dir) in Path(f"/proc/{pid}/cmdline").read_bytes().decode()
        except OSError:
            continue
        if ours:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)


def test_dolphin_sitl_says_where_to_connect_and_stops_cleanly_on_ctrl_c(tmp_path) -> None:
    launcher = _launcher(tmp_path, "--speedup", "2")
    try:
        assert launcher.stdout is not None
        first = launcher.stdout.readline()
        assert "running (real time ×2)" in first
        assert "connect a ground station on UDP port" in launcher.stdout.readline()
        assert "commands on UDP port" in launcher.stdout.readline()  # the second --gcs
        wait_for(lambda: (tmp_path / "sitl" / "truth.csv").exists(), 60.0, "the plant to run")
        launcher.send_signal(signal.SIGINT)
        out, _ = launcher.communicate(timeout=30)
    finally:
        _stop_launcher(launcher, tmp_path / "sitl")
    assert launcher.returncode == 0, out
    assert "stopped" in out


def test_dolphin_sitl_exits_non_zero_when_a_process_dies(tmp_path) -> None:
    launcher = _launcher(tmp_path, "--lockstep")
    try:
        pids = tmp_path / "sitl" / "pids.json"
        wait_for(pids.exists, 60.0, "the launcher's pids.json")
        victim = json.loads(pids.read_text())["dolphin-fw"]
        subprocess.run(["kill", "-9", str(victim)], check=True)
        out, _ = launcher.communicate(timeout=60)
    finally:
        _stop_launcher(launcher, tmp_path / "sitl")
    assert launcher.returncode == 1
    assert "dolphin-fw exited with code -9" in out


def test_plant_and_firmware_over_tls_limited_to_their_key_space(tmp_path) -> None:
    certs = make_certificates(tmp_path)
    if certs is None:
        pytest.skip("openssl is not installed")
    config = SitlConfig(
        run_dir=tmp_path / "tls",
        zenoh_port=0,
        gcs_urls=(f"udpout:127.0.0.1:{free_udp_port()}",),
        duration_s=3.0,
        zenoh_acl=True,
        zenoh_tls=(certs["ca"], certs["cert"], certs["key"]),
    )
    procs = SitlProcesses(config)
    procs.start()
    try:
        wait_for(procs.plant_finished, 60.0, "the plant to finish its 3 s")
    finally:
        codes = procs.stop()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}, procs.log_tail("dolphin-plant")
    assert "tls/127.0.0.1" in (config.run_dir / "fw.log").read_text()
    plant = json.loads(config.plant_stats.read_text())
    assert plant["steps"] == plant["counters"]["answers"] == 150


@pytest.mark.parametrize("paused", [False, True])
def test_a_plant_alone_ends_with_the_peer_timeout_code(tmp_path, paused: bool) -> None:
    # Issue 14 item 8: a plant whose firmware died on start (or, held at t = 0, whose
    # launcher died) used to wait for ever.
    cmd = [
        sys.executable, "-m", "sitl_plant.cli", "run",
        "--zenoh-listen", f"tcp/127.0.0.1:{free_tcp_port()}",
        "--startup-timeout", "1.5", "--stats-json", str(tmp_path / "plant.json"),
        *(["--start-paused"] if paused else []),
    ]  # fmt: skip
    if paused:  # a firmware that answers, so that the plant reaches its hold
        config = SitlConfig(
            run_dir=tmp_path, zenoh_port=free_tcp_port(), start_paused=True,
            gcs_urls=(f"udpout:127.0.0.1:{free_udp_port()}",),
        )  # fmt: skip
        cmd[cmd.index("--zenoh-listen") + 1] = config.zenoh_endpoint()
        firmware = subprocess.Popen(config.fw_command(), stdout=subprocess.DEVNULL)
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    finally:
        if paused:
            firmware.send_signal(signal.SIGINT)
            firmware.wait(10)
    assert done.returncode == 3, done.stdout + done.stderr
    report = json.loads((tmp_path / "plant.json").read_text())
    assert report["steps"] == 0
    assert ("released" if paused else "did dolphin-fw start") in report["error"]


def test_a_zenoh_port_taken_after_it_was_chosen_is_chosen_again(tmp_path, monkeypatch) -> None:
    # Issue 14 item 13: the launcher checked a port free, then the plant bound it seconds
    # later; anything binding it in between made the run fail.
    from sitl_runner import launcher

    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    offered = [taken.getsockname()[1]]
    real = launcher.free_tcp_port
    monkeypatch.setattr(launcher, "free_tcp_port", lambda: offered.pop() if offered else real())
    config = SitlConfig(
        run_dir=tmp_path, zenoh_port=0, duration_s=2.0,
        gcs_urls=(f"udpout:127.0.0.1:{free_udp_port()}",),
    )  # fmt: skip
    try:
        with SitlProcesses(config) as procs:
            assert procs.config.zenoh_port not in (0, taken.getsockname()[1])
            wait_for(procs.plant_finished, 60.0, "the plant to run its 2 s")
            codes = procs.stop()
    finally:
        taken.close()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    assert json.loads(procs.config.plant_stats.read_text())["steps"] == 100


def test_real_time_across_the_32_bit_wrap_of_the_answer_stamp(tmp_path) -> None:
    # Issue 14 item 6, with the real processes: the plant's clock starts 4 s before
    # SERVO_OUTPUT_RAW.time_usec wraps (4294.967296 s). Before the fix every answer after
    # the wrap looked older than the last one applied: counted late, never applied.
    start_s = 4294.967296 - 4.0
    config = SitlConfig(
        run_dir=tmp_path, zenoh_port=0, realtime=True, duration_s=8.0, clock_start_s=start_s,
        gcs_urls=(f"udpout:127.0.0.1:{free_udp_port()}",),
    )  # fmt: skip
    with SitlProcesses(config) as procs:
        wait_for(procs.plant_finished, 60.0, "the plant to run its 8 s")
        codes = procs.stop()
    assert codes == {"dolphin-plant": 0, "dolphin-fw": 0}
    plant = json.loads(config.plant_stats.read_text())
    c = plant["counters"]
    assert plant["steps"] == 400 and plant["sim_s"] > 4294.967296 + 3.9
    # What the bug did: every answer after the wrap looked older than the one applied —
    # stale, never applied, each of those steps missed (with the comparison undone: 200
    # stale, 200 missed of 400). What a shared machine does: the firmware's timer ticks at
    # its own phase, so an answer may name the frame before (late, applied: latest-sample
    # semantics) or the same frame again (repeated), and jitter near the period's boundary
    # leaves some steps without a new one (missed: 78 of 400 in one run beside a busy
    # core). The old flake was both: the firmware's start-up counted against the steps
    # (now the plant's clock starts at its first answer), and a ratio of late answers
    # that depends on that phase.
    after_wrap = plant["steps"] * 4.0 / 8.0
    figures = f"{c}; pace ×{plant['pace']:.2f} (kept up: {plant['kept_up']}), " + (
        f"{plant['overruns']} late steps, period p99 {plant['period_us_p99']:.0f} µs"
    )
    print(figures)
    assert c["answers_stale"] == 0, figures
    assert c["answers"] + c["answers_late"] > after_wrap, figures
    assert c["missed"] < 0.75 * after_wrap, figures
    assert c["answers_unexpected"] == 0
