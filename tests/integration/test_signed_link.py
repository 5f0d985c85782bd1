"""Only the right ground station (issue 7): dolphin-fw with ``--signing-key`` over real UDP.
A key made by ``dolphin-gcs keygen`` signs the ground station's messages (the groundstation
package's client and the dolphin-gcs command line); unsigned messages, messages signed with
another key and a replayed signed message change nothing and are counted; telemetry goes on."""

from __future__ import annotations

import json
import os
import signal
import socket
import stat
import subprocess
import sys
from pathlib import Path

from groundstation import cli
from groundstation.client import VehicleClient
from groundstation.link import UdpTransport, mavlink, read_signing_key
from groundstation.mission import sine_mission
from sitl_runner.launcher import free_tcp_port, free_udp_port

DOLPHIN_GCS = [sys.executable, "-m", "groundstation.cli"]


def test_a_signed_link_obeys_only_its_key_holder(tmp_path: Path) -> None:
    key_file, other_key_file = tmp_path / "vehicle.key", tmp_path / "other.key"
    assert cli.main(["keygen", str(key_file)]) == 0
    assert cli.main(["keygen", str(other_key_file), "--passphrase", "not the key"]) == 0
    assert cli.main(["keygen", str(key_file)]) == 2  # never overwritten
    assert stat.S_IMODE(key_file.stat().st_mode) == 0o600 and key_file.stat().st_size == 32
    key = read_signing_key(key_file)

    port = free_udp_port()
    url = f"udpin:127.0.0.1:{port}"
    stats = tmp_path / "fw-stats.json"
    fw = subprocess.Popen(
        [sys.executable, "-m", "firmware_py.app.main", "--gcs", f"udpout:127.0.0.1:{port}",
         "--zenoh-connect", f"tcp/127.0.0.1:{free_tcp_port()}", "--state-dir",
         str(tmp_path / "state"), "--signing-key", str(key_file), "--stats-json", str(stats)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )  # fmt: skip
    attacker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sent: list[bytes] = []
        with UdpTransport(
            url, signing_key=key, hooks=[lambda raw, way: way == "tx" and sent.append(raw)]
        ) as link:
            client = VehicleClient(link)
            client.wait_heartbeat(30.0)
            assert client.param_set("LOS_DELTA_L", 2.0).value == 2.0
            captured = next(raw for raw in reversed(sent) if raw[7] == 23)  # the PARAM_SET
            home = client.home_position()
            client.upload_mission(sine_mission(1.0, 1.0, 0.0, home, n_points=6))
            assert client.param_set("LOS_DELTA_L", 2.5).value == 2.5
            # somebody else on the link: unsigned, signed with another key, and a replay
            (vehicle,) = link.conn.clients
            unsigned = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
            forger = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
            forger.signing.secret_key = read_signing_key(other_key_file)
            forger.signing.sign_outgoing = True
            forger.signing.timestamp = 2**40
            for mav in (unsigned, forger):
                for msg in (
                    mavlink.MAVLink_param_set_message(1, 1, b"LOS_DELTA_L", 4.0, 9),
                    mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
                    mavlink.MAVLink_mission_clear_all_message(1, 1, 0),
                ):
                    attacker.sendto(bytes(msg.pack(mav)), vehicle)
            attacker.sendto(captured, vehicle)  # LOS_DELTA_L = 2.0, signed, played back
            # the key holder is still obeyed, and nothing of the rest happened
            assert client.param_get("LOS_DELTA_L").value == 2.5
            assert len(client.download_mission()) == 6
            client.pump(1.5)  # telemetry goes on, every packet signed with the key
            assert client.armed is False and link.bad_packets == 0
        # the command line, with the key
        done = subprocess.run(
            [*DOLPHIN_GCS, "param", "set", "WP_RADIUS", "0.4", "--connect", url,
             "--signing-key", str(key_file)],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
    finally:
        attacker.close()
        fw.send_signal(signal.SIGINT)
        out, _ = fw.communicate(timeout=30)
    assert fw.returncode == 0, out
    assert b", signed;" in out
    counts = json.loads(stats.read_text())
    assert counts["signing"] is True
    assert counts["gcs_signature_rejected"] >= 7  # 6 forged or unsigned + the replay
    print(f"\nsigned link: {counts['gcs_signature_rejected']} messages refused")
