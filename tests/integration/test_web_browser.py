"""The web ground station in a real browser: headless Chromium driven by Selenium.

dolphin-plant and dolphin-fw run in lockstep; ``dolphin-gcs web`` serves the page on a free
loopback port and records a .tlog; Debian's Chromium (``.ci/run`` installs it with its
driver) opens the page, and the test uses only the page's own controls: upload the paper's
mission, arm, start. It waits — bounded, on what the page drew — until the drawn vehicle
has moved along the path, while a second browser connects and goes away; then it replays
the recorded log on the same page and plays it. No console error is allowed. Screenshots
are saved as test artefacts (``build/test-artifacts/`` or ``$ROBODOLPHIN_ARTIFACTS``).

Nothing here depends on how fast or how exactly the plant swims: the mission is the
paper's path from wherever the vehicle is, and "moved along the path" means the drawn
nose has advanced at least a metre and stays near the path.
"""

from __future__ import annotations

import asyncio
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import aiohttp
import numpy as np
import pytest

from groundstation.metrics import distance_to_polyline
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port
from tests.support import wait_for

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
# Chromium as root on a machine with no network: no sandbox, no GPU, nothing that calls out
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1500,950",
)
MOVED_M = 1.0  # how far the drawn nose must advance
NEAR_PATH_M = 0.8  # and how near the path it must stay (nose L/2 ahead + tracking error)
WAIT_S = 240.0  # wall-clock bound on the whole swim (lockstep runs it in ~10–30 s)


def artefacts_dir() -> Path:
    path = Path(os.environ.get("ROBODOLPHIN_ARTIFACTS", "build/test-artifacts"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def _browser_or_skip() -> None:
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not Path(p).exists()]
    if missing and os.environ.get("CI"):
        pytest.fail(f"CI must install chromium and chromium-driver (.ci/run): {missing} missing")
    if missing:
        pytest.skip(f"no browser here: {', '.join(missing)} missing (apt-get install chromium "
                    "chromium-driver)")  # fmt: skip


class WebServer:
    """``dolphin-gcs web`` as a process; its URL from its first line."""

    def __init__(self, args: list[str], log: Path) -> None:
        self.log = log
        self.handle = open(log, "wb")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "groundstation.cli", "web", "--port", "0", *args],
            stdout=self.handle,
            stderr=subprocess.STDOUT,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        banner = wait_for(self._banner, 60.0, f"the web server's banner in {log}", self._alive)
        self.url = banner.split()[2]

    def _banner(self) -> str | None:
        for line in self.log.read_text(errors="replace").splitlines():
            if line.startswith("dolphin-gcs web: http://"):
                return line
        return None

    def _alive(self) -> None:
        if self.proc.poll() is not None:
            raise AssertionError(f"web server exited: {self.log.read_text(errors='replace')}")

    def get_json(self, path: str) -> dict:
        with urllib.request.urlopen(self.url.rstrip("/") + path, timeout=5) as response:
            return json.loads(response.read())

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            code = self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait()
        self.handle.close()
        return code


@pytest.fixture
def browser() -> Iterator[object]:
    _browser_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    options = Options()
    options.binary_location = CHROMIUM
    profile = tempfile.mkdtemp(prefix="robodolphin-chromium-")
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def _click_and_wait_answer(driver: object, button: str, action: str) -> str:
    from selenium.webdriver.common.by import By

    driver.find_element(By.ID, button).click()  # type: ignore[attr-defined]

    def answered() -> str | None:
        items = driver.find_elements(By.CSS_SELECTOR, f'#replies li[data-action="{action}"]')  # type: ignore[attr-defined]
        return items[0].text if items else None

    text = wait_for(answered, 60.0, f"the vehicle's answer to {action}")
    assert (
        driver.find_element(  # type: ignore[attr-defined]
            By.CSS_SELECTOR, f'#replies li[data-action="{action}"]'
        ).get_attribute("data-ok")
        == "true"
    ), text
    return text


def _drawn_nose(driver: object) -> tuple[float, float] | None:
    from selenium.webdriver.common.by import By

    text = driver.find_element(By.ID, "pool").get_attribute("data-drawn-nose")  # type: ignore[attr-defined]
    if not text:
        return None
    north, east = (float(v) for v in text.split(","))
    return north, east


def _console_errors(driver: object) -> list[dict]:
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]  # type: ignore[attr-defined]


async def _second_browser(url: str) -> list[str]:
    """Another page's WebSocket: take a few messages, then go away."""
    kinds: list[str] = []
    ws_url = url.replace("http://", "ws://").rstrip("/") + "/ws"
    async with aiohttp.ClientSession() as session, session.ws_connect(ws_url) as ws:
        async for msg in ws:
            kinds.append(json.loads(msg.data)["type"])
            if kinds.count("state") >= 5:
                break
    return kinds


def test_the_page_flies_and_replays_the_mission(browser: object, tmp_path: Path) -> None:
    from selenium.webdriver.common.by import By

    driver = browser
    port = free_udp_port()
    procs = SitlProcesses(
        SitlConfig(run_dir=tmp_path / "sitl", zenoh_port=0, gcs_urls=(f"udpout:127.0.0.1:{port}",))
    )
    procs.start()
    tlog = tmp_path / "web.tlog"
    web = None
    try:
        web = WebServer(["--connect", f"udpin:127.0.0.1:{port}", "--record", str(tlog)],
                        tmp_path / "web.log")  # fmt: skip
        driver.get(web.url)  # type: ignore[attr-defined]
        wait_for(
            lambda: (
                "connected to vehicle" in driver.find_element(By.ID, "status").text  # type: ignore[attr-defined]
                and _drawn_nose(driver)
            ),
            90.0,
            "the page to show the connected vehicle",
            procs.check_alive,
        )
        state = web.get_json("/api/state")
        for field in ("sysid", "mode", "armed", "x_m", "y_m", "heading_deg", "xte_m",
                      "mission_current", "mission_count", "joint_deg"):  # fmt: skip
            assert field in state, field
        assert len(state["joint_deg"]) == 9 and state["geometry_source"] == "vehicle"

        assert "31 items" in _click_and_wait_answer(driver, "btn-upload-paper", "upload_paper")
        _click_and_wait_answer(driver, "btn-arm", "arm")
        start = _drawn_nose(driver)
        assert start is not None
        _click_and_wait_answer(driver, "btn-start", "start")

        kinds = asyncio.run(_second_browser(web.url))  # watches, then disconnects
        assert kinds[0] == "hello" and "mission" in kinds and kinds.count("state") == 5
        wait_for(lambda: web.get_json("/api/server")["browsers"] == 1, 10.0, "one browser left")

        def moved() -> float | None:
            nose = _drawn_nose(driver)
            if nose is None:
                return None
            advance = math.dist(nose, start)
            return advance if advance >= MOVED_M else None

        wait_for(moved, WAIT_S, f"the drawn vehicle to move {MOVED_M} m", procs.check_alive)

        def progressed() -> Any:
            # MISSION_CURRENT streams at 2 Hz: in lockstep the vehicle may pass items 1–3
            # between two of them, so the page's progress is waited for, not sampled
            page = driver.execute_script("return window.dolphinPage;")  # type: ignore[attr-defined]
            return page if page["state"]["mission_current"] >= 2 else None

        page = wait_for(progressed, WAIT_S, "the page to show item 2 or later", procs.check_alive)
        path = np.array([[w["x_m"], w["y_m"]] for w in page["mission"]["items"]])
        nose = np.array([_drawn_nose(driver)])
        assert float(distance_to_polyline(path, nose)[0]) < NEAR_PATH_M
        assert page["state"]["mode"] == "AUTO"
        assert page["state"]["armed"] is True and len(page["state"]["body"]["spine"]) == 9
        assert page["history"]["x_m"], "the track is drawn from the history"
        driver.save_screenshot(str(artefacts_dir() / "web-live.png"))  # type: ignore[attr-defined]
        assert _console_errors(driver) == []
        driver.get("about:blank")  # type: ignore[attr-defined]  # before its server goes
        assert web.stop() == 0
        web = None

        # the same page, the recorded flight
        web = WebServer(["--tlog", str(tlog)], tmp_path / "replay.log")
        driver.get(web.url)  # type: ignore[attr-defined]
        wait_for(
            lambda: driver.find_element(By.ID, "replay").is_displayed() and _drawn_nose(driver),  # type: ignore[attr-defined]
            60.0,
            "the replay bar and the first frame",
        )
        first = _drawn_nose(driver)
        driver.find_element(By.CSS_SELECTOR, '#speed option[value="16"]').click()  # type: ignore[attr-defined]
        driver.find_element(By.ID, "btn-play").click()  # type: ignore[attr-defined]
        wait_for(
            lambda: (
                int(driver.find_element(By.ID, "slider").get_attribute("value")) > 0  # type: ignore[attr-defined]
                and first is not None
                and math.dist(_drawn_nose(driver) or first, first) >= MOVED_M
            ),
            60.0,
            "the replay to play the swim",
        )
        driver.save_screenshot(str(artefacts_dir() / "web-replay.png"))  # type: ignore[attr-defined]
        assert _console_errors(driver) == []
    finally:
        if web is not None:
            web.stop()
        procs.stop()
