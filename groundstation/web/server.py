"""The web ground station's server: the page, ``GET /api/state`` and one WebSocket per
browser (aiohttp, on its own asyncio loop; messages in docs/web.md).

Each browser gets a ``Browser``: a sender task with an outbox for the messages that must
all arrive in order (hello, mission, history, replies) and a single slot for the latest
state, so a slow browser skips states instead of queueing them, and one that goes away
costs nothing — its task ends and nothing else waits for it. A browser whose outbox still
fills up is dropped.

Two sources feed the browsers:

* ``LiveSource`` — the vehicle thread (``live.py``) publishes states at the page's rate;
  they are encoded once and offered to every browser; commands are queued for the vehicle
  thread and each answer goes back to the browser that asked.
* ``ReplaySource`` — a .tlog read into states (``replay.py``); each browser has its own
  player (play, pause, seek, speed), so several people can look at different moments.

Cross-site requests: a WebSocket whose Origin is not this server is refused, so a page of
another site open in the same browser cannot command the vehicle.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections import deque
from pathlib import Path
from typing import Any

from aiohttp import WSCloseCode, WSMsgType, web

from groundstation.web.live import ACTIONS, LiveOptions, LiveVehicle
from groundstation.web.replay import Replay, load_replay
from groundstation.web.state import SCHEMA_VERSION, History

STATIC_DIR = Path(__file__).parent / "static"
OUTBOX_LIMIT = 256  # messages waiting for one browser before it is dropped
REPLAY_SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)


def encode(message: dict[str, Any]) -> str:
    return json.dumps(message, separators=(",", ":"), allow_nan=False)


class Browser:
    """One connected page: ordered outbox + latest-state slot, drained by ``sender``."""

    def __init__(self, ws: web.WebSocketResponse) -> None:
        self.ws = ws
        self.outbox: deque[str] = deque()
        self.state: str | None = None
        self.wake = asyncio.Event()
        self.dropped = False

    def send(self, message: dict[str, Any] | str) -> None:
        if len(self.outbox) >= OUTBOX_LIMIT:
            self.dropped = True
        else:
            self.outbox.append(message if isinstance(message, str) else encode(message))
        self.wake.set()

    def offer_state(self, text: str) -> None:
        self.state = text
        self.wake.set()

    async def sender(self) -> None:
        while not self.dropped and not self.ws.closed:
            await self.wake.wait()
            self.wake.clear()
            while self.outbox and not self.ws.closed:
                await self.ws.send_str(self.outbox.popleft())
            if self.state is not None and not self.ws.closed:
                text, self.state = self.state, None
                await self.ws.send_str(text)
        if self.dropped:
            await self.ws.close(message=b"too slow")


class LiveSource:
    """A live vehicle for every browser (module docstring)."""

    kind = "live"

    def __init__(self, options: LiveOptions) -> None:
        self.options = options
        self.browsers: set[Browser] = set()
        self.history = History()
        self.latest: dict[str, Any] | None = None
        self.mission: dict[str, Any] | None = None
        self.status: dict[str, Any] | None = None
        self.loop: asyncio.AbstractEventLoop | None = None
        self.vehicle = LiveVehicle(options, self._publish_threadsafe)

    def hello(self) -> dict[str, Any]:
        return {
            "type": "hello",
            "schema": SCHEMA_VERSION,
            "source": "live",
            "connect": self.options.url,
            "rate_hz": self.options.rate_hz,
            "actions": list(ACTIONS),
            "replay": None,
        }

    async def start(self) -> None:
        self.loop = asyncio.get_running_loop()
        self.vehicle.start()

    async def stop(self) -> None:
        await asyncio.to_thread(self.vehicle.stop)

    def _publish_threadsafe(self, message: dict[str, Any]) -> None:
        loop = self.loop
        if loop is not None and not loop.is_closed():
            with contextlib.suppress(RuntimeError):  # the loop closed meanwhile
                loop.call_soon_threadsafe(self._publish, message)

    def _publish(self, message: dict[str, Any]) -> None:
        kind = message["type"]
        if kind == "state":
            self.latest = message
            self.history.add(message)
            text = encode(message)
            for b in self.browsers:
                b.offer_state(text)
            return
        if kind == "mission":
            self.mission = message
        elif kind == "status":
            self.status = message
        text = encode(message)
        for b in self.browsers:
            b.send(text)

    def attach(self, browser: Browser) -> None:
        self.browsers.add(browser)
        browser.send(self.hello())
        for message in (self.status, self.mission, self.history.message(), self.latest):
            if message is not None:
                browser.send(message)

    def detach(self, browser: Browser) -> None:
        self.browsers.discard(browser)

    def handle(self, browser: Browser, message: dict[str, Any]) -> None:
        if message.get("type") != "command":
            browser.send(_error(message, "live view: only commands are accepted"))
            return
        loop = self.loop
        assert loop is not None

        def reply(answer: dict[str, Any]) -> None:  # on the vehicle thread
            with contextlib.suppress(RuntimeError):
                loop.call_soon_threadsafe(browser.send, answer)

        self.vehicle.submit(message, reply)

    def latest_state(self) -> dict[str, Any] | None:
        return self.latest

    def browser_count(self) -> int:
        return len(self.browsers)


class Player:
    """One browser's place in a replay."""

    def __init__(self, replay: Replay, browser: Browser, rate_hz: float) -> None:
        self.replay = replay
        self.browser = browser
        self.period_s = 1.0 / rate_hz
        self.t_s = 0.0
        self.playing = False
        self.speed = 1.0
        self.task: asyncio.Task[None] | None = None

    def frame(self) -> dict[str, Any]:
        index = self.replay.index_at(self.t_s)
        state = dict(self.replay.frames[index])
        state["replay"] = {
            "t_s": round(self.t_s, 3),
            "duration_s": round(self.replay.duration_s, 3),
            "playing": self.playing,
            "speed": self.speed,
        }
        return state

    def seek(self, t_s: float) -> None:
        self.t_s = min(max(t_s, 0.0), self.replay.duration_s)
        self.browser.send(self.replay.history_until(self.replay.index_at(self.t_s)))
        self.browser.offer_state(encode(self.frame()))

    async def run(self) -> None:
        loop = asyncio.get_running_loop()
        last = loop.time()
        while not self.browser.ws.closed:
            await asyncio.sleep(self.period_s)  # the replay's frame clock
            now = loop.time()
            if self.playing:
                self.t_s += (now - last) * self.speed
                if self.t_s >= self.replay.duration_s:
                    self.t_s, self.playing = self.replay.duration_s, False
                self.browser.offer_state(encode(self.frame()))
            last = now


class ReplaySource:
    """A .tlog for every browser, each with its own player (module docstring)."""

    kind = "replay"

    def __init__(self, path: Path, rate_hz: float = 20.0) -> None:
        self.path = path
        self.rate_hz = rate_hz
        self.replay: Replay | None = None
        self.players: dict[Browser, Player] = {}

    def hello(self) -> dict[str, Any]:
        replay = self.replay
        assert replay is not None
        return {
            "type": "hello",
            "schema": SCHEMA_VERSION,
            "source": "replay",
            "connect": None,
            "rate_hz": self.rate_hz,
            "actions": [],
            "replay": {
                "file": self.path.name,
                "duration_s": round(replay.duration_s, 3),
                "frames": len(replay.frames),
                "speeds": list(REPLAY_SPEEDS),
                "notes": replay.notes,
            },
        }

    async def start(self) -> None:
        self.replay = await asyncio.to_thread(load_replay, self.path, self.rate_hz)

    async def stop(self) -> None:
        for player in self.players.values():
            if player.task is not None:
                player.task.cancel()

    def attach(self, browser: Browser) -> None:
        assert self.replay is not None
        player = Player(self.replay, browser, self.rate_hz)
        self.players[browser] = player
        browser.send(self.hello())
        browser.send(self.replay.mission)
        player.seek(self.replay.first_drawn_s)
        player.task = asyncio.get_running_loop().create_task(player.run())

    def detach(self, browser: Browser) -> None:
        player = self.players.pop(browser, None)
        if player is not None and player.task is not None:
            player.task.cancel()

    def handle(self, browser: Browser, message: dict[str, Any]) -> None:
        player = self.players.get(browser)
        if player is None:
            return
        if message.get("type") != "replay":
            browser.send(_error(message, "replay: there is no vehicle to command"))
            return
        action = message.get("action")
        try:
            if action == "play":
                if player.t_s >= player.replay.duration_s:
                    player.seek(0.0)
                player.playing = True
            elif action == "pause":
                player.playing = False
            elif action == "seek":
                player.seek(float(message["t_s"]))
            elif action == "speed":
                speed = float(message["speed"])
                if speed not in REPLAY_SPEEDS:
                    raise ValueError(f"speed must be one of {REPLAY_SPEEDS}")
                player.speed = speed
            else:
                raise ValueError(f"unknown replay action {action!r}")
        except (KeyError, TypeError, ValueError) as exc:
            browser.send(_error(message, str(exc)))
            return
        browser.offer_state(encode(player.frame()))

    def browser_count(self) -> int:
        return len(self.players)

    def latest_state(self) -> dict[str, Any] | None:
        if self.replay is None:
            return None
        moved = [p for p in self.players.values() if p.t_s > 0.0]
        return moved[-1].frame() if moved else self.replay.frames[0]


Source = LiveSource | ReplaySource


def _error(message: dict[str, Any], text: str) -> dict[str, Any]:
    return {
        "type": "reply",
        "id": message.get("id"),
        "action": message.get("action"),
        "ok": False,
        "text": text,
    }


def _same_origin(request: web.Request) -> bool:
    origin = request.headers.get("Origin")
    return origin is None or origin in (f"http://{request.host}", f"https://{request.host}")


def build_app(source: Source) -> web.Application:
    app = web.Application()
    sockets: set[web.WebSocketResponse] = set()

    async def index(request: web.Request) -> web.StreamResponse:
        return web.FileResponse(STATIC_DIR / "index.html")

    async def api_state(request: web.Request) -> web.Response:
        state = source.latest_state()
        if state is None:
            return web.json_response({"error": "no vehicle yet"}, status=503)
        return web.json_response(state, dumps=encode)

    async def api_server(request: web.Request) -> web.Response:
        return web.json_response(
            {"schema": SCHEMA_VERSION, "source": source.kind, "browsers": source.browser_count()}
        )

    async def websocket(request: web.Request) -> web.StreamResponse:
        if not _same_origin(request):
            raise web.HTTPForbidden(text="WebSocket from another origin")
        # timeout bounds the close handshake: a page that has already gone never answers
        # the server's close frame, and at shutdown aiohttp's default 10 s outlasted a stop
        ws = web.WebSocketResponse(heartbeat=10.0, max_msg_size=1 << 20, timeout=2.0)
        await ws.prepare(request)
        sockets.add(ws)
        browser = Browser(ws)
        source.attach(browser)
        sender = asyncio.get_running_loop().create_task(browser.sender())
        try:
            async for msg in ws:
                if msg.type != WSMsgType.TEXT:
                    continue
                try:
                    data = json.loads(msg.data)
                except ValueError:
                    browser.send({"type": "reply", "ok": False, "text": "not JSON"})
                    continue
                if isinstance(data, dict):
                    source.handle(browser, data)
        finally:
            sockets.discard(ws)
            source.detach(browser)
            browser.wake.set()
            sender.cancel()
            with contextlib.suppress(asyncio.CancelledError, ConnectionError):
                await sender
        return ws

    async def on_startup(app: web.Application) -> None:
        await source.start()

    async def on_shutdown(app: web.Application) -> None:
        for ws in list(sockets):  # or the server would wait for the pages to leave
            await ws.close(code=WSCloseCode.GOING_AWAY, message=b"server stopping")

    async def on_cleanup(app: web.Application) -> None:
        await source.stop()

    app.router.add_get("/", index)
    app.router.add_get("/api/state", api_state)
    app.router.add_get("/api/server", api_server)
    app.router.add_get("/ws", websocket)
    app.router.add_static("/static/", STATIC_DIR)
    app.on_startup.append(on_startup)
    app.on_shutdown.append(on_shutdown)
    app.on_cleanup.append(on_cleanup)
    return app


async def serve(source: Source, host: str, port: int, ready: Any = None) -> None:
    """Serve until cancelled; ``ready(url)`` is called once the port is bound."""
    # shutdown_timeout bounds the wait for handlers still running at Ctrl-C (a page's
    # websocket): aiohttp's default 60 s made a stop look like a hang
    runner = web.AppRunner(build_app(source), handle_signals=False, shutdown_timeout=2.0)
    await runner.setup()
    try:
        site = web.TCPSite(runner, host, port)
        await site.start()
        server = site._server
        sockets = getattr(server, "sockets", None) or []
        bound = sockets[0].getsockname()[1] if sockets else port
        if ready is not None:
            ready(f"http://{host}:{bound}/")
        await asyncio.Event().wait()  # until cancelled (Ctrl-C)
    finally:
        await runner.cleanup()
