"""The ground-station endpoint: routes decoded messages to the protocol servers.

The firmware process owns the UDP link and the clock; it calls ``handle(msg, now_s)`` for
every decoded message and ``poll(now_s)`` once per loop (timeouts, the paced parameter
stream). ``handle`` never raises: a well-formed message with odd values (NaN, huge numbers,
wrong targets, unknown ids) is answered per the spec or ignored, and should a handler still
fail, the error is counted (``errors``, ``last_error``) and the loop goes on.

It also tracks ground-station heartbeats (MAV_TYPE_GCS) for the GCS-lost failsafe, and
refuses MAVLink FTP at once (``ftp.FtpRefuser``) so that a GCS trying it falls back without
waiting for its timeouts.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from firmware_py.comms.codec import (
    MavMessage,
    Peer,
    Say,
    Send,
    StatusTextSender,
    bounded_put,
    peer_of,
)
from firmware_py.comms.commands import CommandHandler
from firmware_py.comms.fence import fence_items
from firmware_py.comms.ftp import FtpRefuser
from firmware_py.comms.geo import Home
from firmware_py.comms.mission_server import MissionServer, SetCurrent
from firmware_py.comms.param_server import ParamServer
from firmware_py.comms.streams import StreamRates
from firmware_py.controller import Controller
from firmware_py.params import ParamFileError
from firmware_py.persist import Storage, remove_stale_temporaries

log = logging.getLogger(__name__)

MISSION_FILE = "mission.json"
PARAMS_FILE = "params.json"
MAV_TYPE_GCS = 6
MAX_TYPES_COUNTED = 64  # distinct keys of ``by_type``; past it, new types count as "OTHER"


@dataclass
class EndpointCounters:
    received: int = 0
    unhandled: int = 0  # message types no server handles (telemetry from other systems, …)
    own_echo: int = 0  # messages carrying our own system and component id
    gcs_heartbeats: int = 0
    # per message type; every UNKNOWN_<msgid> (ids no dialect knows, which pymavlink
    # cannot CRC-check) under "UNKNOWN", and at most MAX_TYPES_COUNTED keys
    by_type: dict[str, int] = field(default_factory=dict)

    def count_type(self, kind: str) -> None:
        key = "UNKNOWN" if kind.startswith("UNKNOWN_") else kind
        if key not in self.by_type and len(self.by_type) >= MAX_TYPES_COUNTED - 1:
            key = "OTHER"
        self.by_type[key] = self.by_type.get(key, 0) + 1


class GcsEndpoint:
    """One vehicle's MAVLink ground-station services.

    Build it with ``GcsEndpoint.create`` for a controller, or from the servers for tests.
    """

    def __init__(
        self,
        *,
        mission: MissionServer,
        params: ParamServer,
        commands: CommandHandler,
        ftp: FtpRefuser | None = None,
        sysid: int = 1,
        compid: int = 1,
    ) -> None:
        self.mission = mission
        self.params = params
        self.commands = commands
        self.ftp = ftp
        self.rates = commands.rates
        self.sysid, self.compid = sysid, compid
        self.counters = EndpointCounters()
        self.errors = 0
        self.last_error = ""
        self.gcs_last_seen_s: dict[Peer, float] = {}

    @classmethod
    def create(
        cls,
        controller: Controller,
        send: Send,
        *,
        state_dir: Path | None = None,
        sysid: int = 1,
        compid: int = 1,
        say: Say | None = None,
        set_current: SetCurrent | None = None,
        extra_message: Callable[[int], MavMessage | None] | None = None,
        rates: StreamRates | None = None,
        storage: Storage | None = None,
    ) -> GcsEndpoint:
        """The endpoint for ``controller``: missions go to ``controller.set_mission``, home
        comes from its HOME_* parameters, state files live in ``state_dir``.

        say : where STATUSTEXT goes; default sends at once through ``send``. Passing
            ``controller.say`` routes everything through the controller's event queue.
        """
        say = say if say is not None else StatusTextSender(send)

        def home() -> Home:
            return Home.from_params(controller.params.values())

        mission_path = state_dir / MISSION_FILE if state_dir is not None else None
        params_path = state_dir / PARAMS_FILE if state_dir is not None else None
        mission = MissionServer(
            send=send,
            home=home,
            on_mission=controller.set_mission,
            say=say,
            path=mission_path,
            sysid=sysid,
            compid=compid,
            set_current=set_current,
            storage=storage,
            fence=lambda: fence_items(controller.config.fence, home()),
            depth_fence=lambda: controller.config.depth.fence,
        )
        params = ParamServer(
            controller.params, send=send, say=say, path=params_path, sysid=sysid,
            compid=compid, storage=storage,
        )  # fmt: skip
        commands = CommandHandler(
            controller,
            send=send,
            say=say,
            rates=rates if rates is not None else StreamRates(),
            home=home,
            mission=mission,
            sysid=sysid,
            compid=compid,
            extra_message=extra_message,
        )
        ftp = FtpRefuser(send, sysid=sysid, compid=compid)
        return cls(
            mission=mission,
            params=params,
            commands=commands,
            ftp=ftp,
            sysid=sysid,
            compid=compid,
        )

    def load_state(self) -> list[str]:
        """Parameters, then the mission (its conversion needs the saved home), from the state
        files; returns warnings. Missing files are not an error (first start)."""
        warnings: list[str] = []
        for state_file in (self.params.path, self.mission.path):
            if state_file is not None:
                for name in remove_stale_temporaries(state_file):
                    warnings.append(f"removed {name}, left by a write that was cut short")
        path = self.params.path
        if path is not None and path.exists():
            try:
                warnings += self.params.store.load(path)
            except ParamFileError as exc:
                warnings.append(f"parameters not loaded, defaults kept: {exc}")
        if reason := self.mission.load():
            warnings.append(reason)
        return warnings

    # -- the loop's two calls ---------------------------------------------------------------
    def handle(self, msg: MavMessage, now_s: float) -> None:
        """Route one decoded message. Never raises."""
        try:
            self._route(msg, now_s)
        except Exception as exc:  # the loop must survive a handler bug; tests assert 0
            self.errors += 1
            self.last_error = f"{type(exc).__name__}: {exc}"
            log.exception("GCS message handler failed")

    def poll(self, now_s: float) -> None:
        """Timeouts and paced streams; call every loop. Never raises."""
        try:
            self.mission.poll(now_s)
            self.params.poll(now_s)
        except Exception as exc:
            self.errors += 1
            self.last_error = f"{type(exc).__name__}: {exc}"
            log.exception("GCS poll failed")

    # -- ground-station liveness ------------------------------------------------------------
    @property
    def gcs_last_heartbeat_s(self) -> float | None:
        """When any ground station last sent a heartbeat [s, the caller's clock]."""
        return max(self.gcs_last_seen_s.values(), default=None)

    def gcs_heartbeat_age_s(self, now_s: float) -> float:
        """Seconds since the last GCS heartbeat; infinite before the first one."""
        last = self.gcs_last_heartbeat_s
        return float("inf") if last is None else now_s - last

    def _route(self, msg: MavMessage, now_s: float) -> None:
        kind = msg.get_type()
        self.counters.received += 1
        self.counters.count_type(kind)
        peer = peer_of(msg)
        if peer == Peer(self.sysid, self.compid):
            self.counters.own_echo += 1
            return
        if kind == "HEARTBEAT":
            if int(msg.type) == MAV_TYPE_GCS:
                self.counters.gcs_heartbeats += 1
                bounded_put(self.gcs_last_seen_s, peer, now_s)
            return
        for server in (self.mission, self.params, self.commands):
            if server.handle(msg, now_s):
                return
        if self.ftp is not None and self.ftp.handle(msg, now_s):
            return
        self.counters.unhandled += 1
