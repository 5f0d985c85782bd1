"""The web ground station's server, replay and animation, on a recorded run.

The run is real: the paper's mission flown in-process with a ground station that logs a
.tlog on the simulated clock (sitl_runner/animation.py), 20 simulated seconds of it. The
browser itself is tested in tests/integration/test_web_browser.py."""

from __future__ import annotations

import asyncio
import json
import math
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import aiohttp
import numpy as np
import pytest
from aiohttp.test_utils import TestClient, TestServer
from PIL import Image

from firmware_py.comms.geo import Home
from groundstation.animate import mission_window, render, run_source
from groundstation.body import BodyGeometry, drawing
from groundstation.cli import main
from groundstation.mission import sine_mission, write_wpl
from groundstation.tlog import read_tlog
from groundstation.web.live import LiveOptions
from groundstation.web.replay import load_replay
from groundstation.web.server import LiveSource, ReplaySource, build_app
from sitl_runner.animation import record_inprocess
from sitl_runner.run import RunSpec

HOME = Home(47.397742, 8.545594, 488.0)  # the firmware's default HOME_*
REQUIRED = ("sysid", "mode", "armed", "x_m", "y_m", "heading_deg", "xte_m",
            "mission_current", "mission_count", "joint_deg")  # fmt: skip


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_inprocess(RunSpec(timeout_s=20.0), tmp_path_factory.mktemp("run") / "run")


def test_a_replay_is_the_live_view_on_the_vehicles_clock(run_dir: Path) -> None:
    replay = load_replay(run_dir / "gcs.tlog", rate_hz=20.0)
    assert replay.mission["count"] == 31 and len(replay.mission["items"]) == 31
    assert replay.mission["pool"] == {"x_m": [0.0, 15.0], "y_m": [0.0, 2.0]}  # the fence
    times = np.array(replay.times_s)
    assert np.all(np.diff(times) == pytest.approx(0.05, abs=1e-9))  # 20 Hz of vehicle time
    assert 19.0 < replay.duration_s < 22.0  # the 20 s mission, and what came before it
    drawn = [f for f in replay.frames if f["body"] is not None]
    assert len(drawn) > 0.9 * len(replay.frames)
    for frame in replay.frames:
        json.dumps(frame, allow_nan=False)  # valid JSON, no NaN
        assert all(name in frame for name in REQUIRED)
    auto = [f for f in drawn if f["mode"] == "AUTO"]
    assert auto and auto[-1]["armed"] and auto[-1]["mission_current"] >= 1
    assert auto[-1]["geometry_source"] == "vehicle"  # the parameters were in the log
    # the body of a frame is the drawing of that frame's pose and joint angles
    f = auto[-1]
    again = drawing(
        f["joint_deg"], BodyGeometry(), f["x_m"], f["y_m"], math.radians(f["heading_deg"])
    )
    np.testing.assert_allclose(f["body"]["spine"], again["spine"], atol=2e-4)
    # the body swims: the tail joints move between frames 0.2 s apart
    tails = np.array([g["joint_deg"][6] for g in auto[-40:]])
    assert np.ptp(tails) > 20.0
    # the history follows the frames and moves along the path
    history = replay.history_until(len(replay.frames) - 1)
    xs = [x for x in history["x_m"] if x is not None]
    assert len(history["t_s"]) > 100 and max(xs) - min(xs) > 1.0


Scenario = Callable[[TestClient], Awaitable[None]]


def _with_server(source: ReplaySource | LiveSource, scenario: Scenario) -> None:
    async def run() -> None:
        async with TestClient(TestServer(build_app(source))) as client:
            await scenario(client)

    asyncio.run(run())


async def _next(
    ws: aiohttp.ClientWebSocketResponse, kind: str, seen: list[dict[str, Any]] | None = None
) -> dict[str, Any]:
    """The next message of ``kind`` within 30 s; the others go to ``seen``."""
    async with asyncio.timeout(30.0):
        while True:
            message = json.loads((await ws.receive()).data)
            if message["type"] == kind:
                return message
            if seen is not None:
                seen.append(message)


def test_replay_server_gives_each_browser_its_own_player(run_dir: Path) -> None:
    async def scenario(client: TestClient) -> None:
        page = await client.get("/")
        assert page.status == 200 and "app.js" in await page.text()
        assert (await client.get("/static/app.js")).status == 200
        a = await client.ws_connect("/ws")
        b = await client.ws_connect("/ws")
        hello = await _next(a, "hello")
        assert hello["source"] == "replay" and hello["replay"]["duration_s"] > 19.0
        assert (await _next(a, "mission"))["count"] == 31
        first = await _next(a, "state")
        assert first["body"] is not None and first["replay"]["t_s"] == first["t_s"]
        assert (await (await client.get("/api/server")).json())["browsers"] == 2

        await a.send_json({"type": "replay", "action": "seek", "t_s": 15.0})
        history = await _next(a, "history")
        seek = await _next(a, "state")
        assert seek["replay"]["t_s"] == 15.0 and history["t_s"][-1] <= 15.0
        await a.send_json({"type": "replay", "action": "speed", "speed": 3})
        refused = await _next(a, "reply")
        assert refused["ok"] is False and "speed" in refused["text"]
        await a.send_json({"type": "command", "action": "arm", "id": 7})
        refused = await _next(a, "reply")
        assert refused == {"type": "reply", "id": 7, "action": "arm", "ok": False,
                           "text": "replay: there is no vehicle to command"}  # fmt: skip
        await a.send_json({"type": "replay", "action": "speed", "speed": 16})
        await a.send_json({"type": "replay", "action": "play"})
        while (state := await _next(a, "state"))["replay"]["t_s"] < 16.0:
            pass
        assert state["replay"]["playing"] and state["replay"]["speed"] == 16.0
        # b's player did not move
        await b.send_json({"type": "replay", "action": "pause"})
        assert (await _next(b, "state"))["replay"]["t_s"] == first["replay"]["t_s"]
        await b.close()
        for _ in range(100):  # the server notices at once; bounded wait for it
            if (await (await client.get("/api/server")).json())["browsers"] == 1:
                break
            await asyncio.sleep(0.01)
        assert (await (await client.get("/api/server")).json())["browsers"] == 1
        api = await (await client.get("/api/state")).json()
        assert all(name in api for name in REQUIRED) and len(api["joint_deg"]) == 9
        await a.close()
        # a page of another site may not open the WebSocket
        refused_ws = await client.get(
            "/ws",
            headers={
                "Origin": "http://example.invalid",
                "Upgrade": "websocket",
                "Connection": "Upgrade",
                "Sec-WebSocket-Version": "13",
                "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
            },
        )
        assert refused_ws.status == 403

    _with_server(ReplaySource(run_dir / "gcs.tlog"), scenario)


def test_animation_of_a_run_directory(run_dir: Path, tmp_path: Path) -> None:
    source = run_source(run_dir)
    assert source.tlog.name == "gcs.tlog" and source.truth_csv is not None
    seen: list[tuple[int, int]] = []
    gif = tmp_path / "run.gif"
    frames = render(source, gif, fps=5, speed=8.0, progress=lambda d, n: seen.append((d, n)))
    replay = load_replay(source.tlog, rate_hz=5 / 8.0)
    first, last = mission_window(replay)
    assert frames == last - first + 1 >= 10
    assert replay.frames[first]["mode"] == "AUTO"  # the video starts with the mission
    assert seen[-1] == (frames, frames) and len(seen) == frames
    with Image.open(gif) as image:
        assert image.n_frames == frames and image.size == (1000, 640)
    mp4 = tmp_path / "run.mp4"
    assert render(source, mp4, fps=5, speed=8.0) == frames
    assert mp4.read_bytes()[4:8] == b"ftyp"  # an MP4 container, written by ffmpeg


def test_animate_command(run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "v.gif"
    code = main(
        ["animate", str(run_dir / "gcs.tlog"), "-o", str(out), "--fps", "4", "--speed", "10"]
    )
    assert code == 0 and out.stat().st_size > 0
    captured = capsys.readouterr()
    assert "video written to" in captured.out and "frames" in captured.err
    assert main(["animate", str(run_dir), "-o", str(tmp_path / "v.avi")]) == 2
    assert main(["animate", str(tmp_path), "-o", str(out)]) == 2  # no .tlog in it
    assert "one .tlog" in capsys.readouterr().err


def test_live_commands_answer_with_the_vehicles_words(sitl_vehicle: Any, tmp_path: Path) -> None:
    """Through the page's WebSocket, against the real processes: a refused parameter comes
    back with the vehicle's reason, an accepted one changes the body that is drawn, a bad
    mission file is refused before anything is sent; the session is recorded."""
    tlog = tmp_path / "live.tlog"
    source = LiveSource(LiveOptions(url=sitl_vehicle.url, tlog=tlog))

    seen: list[dict[str, Any]] = []  # what came while the test waited for answers

    async def command(ws: aiohttp.ClientWebSocketResponse, n: int, **body: Any) -> dict[str, Any]:
        await ws.send_json({"type": "command", "id": n, **body})
        while (reply := await _next(ws, "reply", seen))["id"] != n:
            pass
        return reply

    async def scenario(client: TestClient) -> None:
        ws = await client.ws_connect("/ws")
        assert (await _next(ws, "hello"))["source"] == "live"
        while "connected" not in (await _next(ws, "status"))["text"]:
            pass
        # the body is drawn once SERVO_OUTPUT_RAW has come (its stream is asked for on
        # connect): the first states may be without it; 30 s each, at most 50 of them
        for _ in range(50):
            state = await _next(ws, "state")
            if state["body"] is not None:
                break
        assert state["geometry_source"] == "vehicle" and state["body"] is not None
        width = _hull_width(state["body"])
        assert width == pytest.approx(0.132, rel=0.02)

        refused = await command(ws, 1, action="param_set", name="VEH_J3_STA", value=0.25)
        assert refused["ok"] is False and "increase strictly" in refused["text"]
        accepted = await command(ws, 2, action="param_set", name="veh_width", value=0.2)
        assert accepted == {"type": "reply", "id": 2, "action": "param_set", "ok": True,
                            "text": "VEH_WIDTH = 0.2"}  # fmt: skip
        state = await _next(ws, "state")
        assert _hull_width(state["body"]) == pytest.approx(0.2, rel=0.02)
        bad = await command(ws, 3, action="upload_wpl", text="not a mission", filename="x")
        assert bad["ok"] is False and "QGC WPL 110" in bad["text"]
        write_wpl(tmp_path / "five.waypoints", sine_mission(1.0, 1.0, 0.0, HOME, n_points=5))
        text = (tmp_path / "five.waypoints").read_text()
        good = await command(ws, 6, action="upload_wpl", text=text, filename="five.waypoints")
        assert good["ok"] and good["text"] == "mission uploaded: 5 items from five.waypoints"
        (mission,) = [m for m in seen if m["type"] == "mission"]  # before its reply
        first = mission["items"][0]
        assert mission["count"] == 5 and first["seq"] == 0
        # about the vehicle's home, whose float32 parameters resolve ~7 mm
        assert (first["x_m"], first["y_m"]) == pytest.approx((1.0, 1.0), abs=0.01)
        unknown = await command(ws, 4, action="fly")
        assert unknown["ok"] is False and "unknown action" in unknown["text"]
        hold = await command(ws, 5, action="hold")
        assert hold["ok"] is True and hold["text"] == "mode HOLD"
        await ws.close()

    _with_server(source, scenario)
    kinds = {r.kind for r in read_tlog(tlog)}
    assert {"PARAM_VALUE", "SERVO_OUTPUT_RAW", "COMMAND_LONG", "HEARTBEAT"} <= kinds


def _hull_width(body: dict[str, Any]) -> float:
    """The widest the drawn hull is across, from its outline [m]."""
    outline = np.array(body["outline"])
    n = len(outline) // 2
    return float(np.max(np.linalg.norm(outline[:n] - outline[::-1][:n], axis=1)))


def test_a_taken_port_is_shown_on_the_page() -> None:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        url = f"udpin:127.0.0.1:{taken.getsockname()[1]}"

        async def scenario(client: TestClient) -> None:
            ws = await client.ws_connect("/ws")
            while "cannot open" not in (status := await _next(ws, "status"))["text"]:
                pass
            assert url in status["text"]
            assert (await client.get("/api/state")).status == 503  # no vehicle
            await ws.close()

        _with_server(LiveSource(LiveOptions(url=url)), scenario)
