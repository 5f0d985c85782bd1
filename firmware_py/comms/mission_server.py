"""The MAVLink mission protocol, vehicle side (https://mavlink.io/en/services/mission.html).

Upload   GCS MISSION_COUNT → vehicle MISSION_REQUEST_INT(0) → GCS MISSION_ITEM_INT(0) → …
         → vehicle MISSION_ACK. The new mission replaces the old one only when every item has
         arrived and the whole mission is valid (and, with a state file, saved); any error ACK
         cancels the transfer and leaves the old mission untouched.
Download GCS MISSION_REQUEST_LIST → vehicle MISSION_COUNT → GCS MISSION_REQUEST_INT(i) →
         vehicle MISSION_ITEM_INT(i) … → GCS MISSION_ACK. The vehicle is passive here.
Clear    MISSION_CLEAR_ALL → MISSION_ACK. Set current: MISSION_SET_CURRENT → MISSION_CURRENT.

Robustness (issue 7): a stalled upload is re-requested every ``timeout_s`` up to
``max_retries`` times, then cancelled (MISSION_ACK OPERATION_CANCELLED to the GCS); an item
out of order makes the vehicle re-request the one it expects; duplicates are ignored (a GCS
resending the last item a while after our request gets that request again); a seq
past the count is MAV_MISSION_INVALID_SEQUENCE; if the final ACK is lost and the GCS resends
the last item, the same ACK is sent again.

Which request message to send: the spec (and MAVSDK, which answers a legacy MISSION_REQUEST
with MISSION_ACK UNSUPPORTED) wants MISSION_REQUEST_INT, and MAVProxy (1.8.75), QGC and
dolphin-gcs answer it. Every upload starts with MISSION_REQUEST_INT and re-requests _INT
through all ``max_retries`` retries: a lost packet is the likely cause of silence, and the
legacy request invites float MISSION_ITEMs (float32 degrees: ~0.2 m here, in a 2 m pool).
Only a GCS that never answered an _INT request in this transfer is then asked
``max_retries`` more times with the legacy MISSION_REQUEST; nothing of that is remembered
for the next upload (issue 14, item 2). A GCS that answers a legacy request with
MISSION_ACK UNSUPPORTED (MAVSDK) is never asked with it again. Items are accepted in
either form; float MISSION_ITEMs with global coordinates are accepted with a STATUSTEXT
warning. Downloads always answer with MISSION_ITEM_INT, also for a
legacy MISSION_REQUEST, as the spec asks since MISSION_ITEM was deprecated.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from firmware_py.comms.codec import (
    MavMessage,
    Peer,
    Say,
    Send,
    addressed_to,
    bounded_put,
    mavlink,
    peer_of,
)
from firmware_py.comms.fence import FENCE_READ_ONLY
from firmware_py.comms.geo import Home
from firmware_py.comms.mission import (
    GLOBAL_FRAMES,
    ItemError,
    MissionFileError,
    MissionItem,
    MissionPlan,
    build_plan,
    check_item,
    item_from_message,
    load_mission,
    mission_to_json,
)
from firmware_py.depth import DepthFence
from firmware_py.guidance.path import WaypointPath
from firmware_py.persist import ImmediateStorage, Storage
from firmware_py.tick_types import Severity

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
DEFAULT_CAPACITY = 1000  # mission items; a 10 m sine path needs tens
DEFAULT_TIMEOUT_S = 1.5  # the spec's default item timeout
DEFAULT_MAX_RETRIES = 5
UINT16_MAX = 65535

MissionCallback = Callable[[WaypointPath | None], None]
FenceItems = Callable[[], tuple[MissionItem, ...]]  # the fence as served now (comms/fence.py)
SetCurrent = Callable[[int], str]  # path waypoint index → "" or the reason it was refused


@dataclass
class _Upload:
    peer: Peer
    count: int
    use_int: bool  # which request message we currently send
    answered: bool = False  # the GCS has answered an _INT request in this transfer
    items: list[MissionItem] = field(default_factory=list)
    last_request_s: float = 0.0
    retries: int = 0
    float_items: int = 0  # items that came as float MISSION_ITEM in global frames

    @property
    def expected(self) -> int:
        return len(self.items)


@dataclass(frozen=True)
class _Finished:
    """The last upload's outcome, to answer a GCS that resends its last item."""

    peer: Peer
    count: int
    result: int


@dataclass
class MissionCounters:
    uploads_accepted: int = 0
    uploads_failed: int = 0
    timeouts: int = 0
    re_requests: int = 0
    out_of_order: int = 0
    duplicates: int = 0
    ignored: int = 0  # not addressed to us, not in a transfer, other GCS, …


class MissionServer:
    """The vehicle's mission store and its MAVLink protocol.

    Parameters
    ----------
    send : sends one pymavlink message to the ground station link.
    home : the current home position (read when a mission is accepted or loaded).
    on_mission : receives the accepted mission's path (None when cleared); the firmware
        passes ``controller.set_mission``.
    say : STATUSTEXT for refusals and failures (``StatusTextSender(send)`` or controller.say).
    path : the state file; None keeps the mission in memory only.
    set_current : moves guidance to a path waypoint (MISSION_SET_CURRENT); None = unsupported.
    fence : the fence items to serve (mission type FENCE, read only); None: no fence, its
        requests are MAV_MISSION_UNSUPPORTED. Rally points are served as an empty list.
    """

    def __init__(
        self,
        *,
        send: Send,
        home: Callable[[], Home],
        on_mission: MissionCallback,
        say: Say,
        path: Path | None = None,
        sysid: int = 1,
        compid: int = 1,
        capacity: int = DEFAULT_CAPACITY,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        max_retries: int = DEFAULT_MAX_RETRIES,
        set_current: SetCurrent | None = None,
        storage: Storage | None = None,
        fence: FenceItems | None = None,
        depth_fence: Callable[[], DepthFence] | None = None,
    ) -> None:
        if not 0 < capacity <= UINT16_MAX:
            raise ValueError(f"capacity must be 1…{UINT16_MAX}, got {capacity}")
        self._send = send
        self._home = home
        self._on_mission = on_mission
        self._say = say
        self._path = path
        self._storage = storage if storage is not None else ImmediateStorage()
        self.sysid, self.compid = sysid, compid
        self.capacity = capacity
        self.timeout_s = timeout_s
        self.max_retries = max_retries
        self._set_current = set_current
        self._fence = fence
        self._depth_fence = depth_fence  # the vehicle's depth fence, checked at upload
        self.plan: MissionPlan | None = None
        self.counters = MissionCounters()
        self._upload: _Upload | None = None
        self._finished: _Finished | None = None
        self._fixed_kind: dict[Peer, bool] = {}  # the only kind a GCS accepts (from a NACK)

    # -- state ------------------------------------------------------------------------------
    @property
    def items(self) -> tuple[MissionItem, ...]:
        return self.plan.items if self.plan is not None else ()

    @property
    def receiving(self) -> bool:
        return self._upload is not None

    @property
    def path(self) -> Path | None:
        """The state file (None: nothing persists)."""
        return self._path

    def load(self) -> str:
        """Load the state file (if any) and hand its mission to ``on_mission``. Returns "" or
        the reason nothing was loaded; a damaged file is left in place for inspection."""
        if self._path is None or not self._path.exists():
            return ""
        try:
            items = load_mission(self._path)
        except MissionFileError as exc:
            return str(exc)
        if not items:
            return ""
        fence = self._depth_fence() if self._depth_fence is not None else None
        plan = build_plan(items, self._home(), fence)
        if isinstance(plan, ItemError):
            return f"saved mission not loaded: {plan.reason}"
        self.plan = plan
        self._on_mission(plan.path)
        return ""

    # -- input ------------------------------------------------------------------------------
    def handle(self, msg: MavMessage, now_s: float) -> bool:
        """Process one message; True if it belonged to the mission protocol."""
        handler = self._HANDLERS.get(msg.get_type())
        if handler is None:
            return False
        if not addressed_to(msg, self.sysid, self.compid):
            self.counters.ignored += 1
            return True
        handler(self, msg, now_s)
        return True

    def poll(self, now_s: float) -> None:
        """Re-request or cancel a stalled upload; call every loop (or every few)."""
        upload = self._upload
        if upload is None or now_s - upload.last_request_s < self.timeout_s:
            return
        if upload.retries >= self.max_retries and not self._fall_back(upload):
            self.counters.timeouts += 1
            self._fail(upload, mavlink.MAV_MISSION_OPERATION_CANCELLED, "timed out")
            return
        self._retry(upload, now_s)

    def _fall_back(self, upload: _Upload) -> bool:
        """After every _INT retry: a GCS that never answered one may know only the legacy
        request; it gets ``max_retries`` of those. True if the upload goes on."""
        if not upload.use_int or upload.answered or upload.peer in self._fixed_kind:
            return False
        upload.use_int = False
        upload.retries = 0
        return True

    def _retry(self, upload: _Upload, now_s: float) -> None:
        upload.retries += 1
        self.counters.re_requests += 1
        self._request(upload, now_s)

    # -- upload -----------------------------------------------------------------------------
    def _on_count(self, msg: MavMessage, now_s: float) -> None:
        peer = peer_of(msg)
        mission_type = int(getattr(msg, "mission_type", MISSION))
        if mission_type != MISSION:
            self._refuse_plan_upload(peer, mission_type, int(msg.count))
            return
        if self._upload is not None and self._upload.peer != peer:
            self._ack(peer, mavlink.MAV_MISSION_DENIED)
            self._say(Severity.WARNING, "mission upload refused: another upload in progress")
            return
        # The same GCS starting again restarts its upload. If it had answered none of our
        # requests, its restart is one more retry of the same attempt (a GCS that knows only
        # the legacy request resends MISSION_COUNT on the spec's timeout too).
        restarted = self._upload
        self._upload = None
        count = int(msg.count)
        if count > self.capacity:
            self._ack(peer, mavlink.MAV_MISSION_NO_SPACE)
            self._say(Severity.WARNING, f"mission refused: {count} items, {self.capacity} fit")
            self.counters.uploads_failed += 1
            return
        if count == 0:
            self._finish(peer, 0, None)
            return
        upload = _Upload(peer=peer, count=count, use_int=True)
        if restarted is not None and not restarted.items and not restarted.answered:
            upload.use_int = restarted.use_int
            upload.retries = restarted.retries + 1
            if upload.retries >= self.max_retries:
                self._fall_back(upload)
        self._upload = upload
        self._finished = None
        self._request(upload, now_s)

    def _refuse_plan_upload(self, peer: Peer, mission_type: int, count: int) -> None:
        """Fence and rally uploads: the fence is read only (the FENCE_* parameters); rally
        points are not supported, so only an empty list (what there is) is accepted."""
        if mission_type == RALLY and count == 0:
            self._ack(peer, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        elif mission_type == FENCE and self._fence is not None:
            self._ack(peer, mavlink.MAV_MISSION_DENIED, mission_type)
            self._say(Severity.WARNING, f"fence upload refused: {FENCE_READ_ONLY}")
        else:
            self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
            what = "rally points are" if mission_type == RALLY else f"type {mission_type} is"
            self._say(Severity.WARNING, f"upload refused: {what} not supported")

    def _plan_items(self, mission_type: int) -> tuple[MissionItem, ...] | None:
        """What a download of ``mission_type`` serves; None when it is not supported."""
        if mission_type == MISSION:
            return self.items
        if mission_type == FENCE and self._fence is not None:
            return self._fence()
        if mission_type == RALLY:
            return ()
        return None

    def _on_item(self, msg: MavMessage, now_s: float) -> None:
        peer = peer_of(msg)
        upload = self._upload
        uploading = upload is not None and upload.peer == peer
        if int(msg.current) in (2, 3) and not uploading:
            # a guided "go to" / "change altitude" (MAVProxy `guided`), not a mission item
            self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED)
            return
        if int(getattr(msg, "mission_type", MISSION)) != MISSION:
            self.counters.ignored += 1
            return
        seq = int(msg.seq)
        if upload is None:
            done = self._finished
            if done is not None and done.peer == peer and seq == done.count - 1:
                self._ack(peer, done.result)  # our final ACK was lost; say it again
            else:
                self.counters.ignored += 1
            return
        if peer != upload.peer:
            self._ack(peer, mavlink.MAV_MISSION_DENIED)
            return
        if seq < upload.expected:
            self.counters.duplicates += 1
            # The GCS resending the item we have means it missed our request for the next
            # one; ask again at once, unless we just did (a duplicated packet, not a resend).
            stale = now_s - upload.last_request_s >= self.timeout_s / 2
            if seq == upload.expected - 1 and stale and upload.retries < self.max_retries:
                self._retry(upload, now_s)
            return
        if seq >= upload.count:
            self._fail(
                upload,
                mavlink.MAV_MISSION_INVALID_SEQUENCE,
                f"item {seq} is past the count {upload.count}",
            )
            return
        if seq > upload.expected:
            self.counters.out_of_order += 1
            self._request(upload, now_s)  # not an error: ask again for the one we expect
            return
        item = item_from_message(msg)
        if isinstance(item, ItemError):
            self._fail(upload, item.result, item.reason)
            return
        if error := check_item(item):
            self._fail(upload, error.result, error.reason)
            return
        upload.items.append(item)
        upload.retries = 0
        upload.answered = upload.answered or upload.use_int
        if msg.get_type() == "MISSION_ITEM" and item.frame in GLOBAL_FRAMES:
            upload.float_items += 1
        if upload.expected < upload.count:
            self._request(upload, now_s)
            return
        fence = self._depth_fence() if self._depth_fence is not None else None
        plan = build_plan(tuple(upload.items), self._home(), fence)
        if isinstance(plan, ItemError):
            self._fail(upload, plan.result, plan.reason)
            return
        self._finish(peer, upload.count, plan)
        if upload.float_items:
            self._say(
                Severity.WARNING,
                f"mission: {upload.float_items} float MISSION_ITEM (float32 degrees, "
                "~0.2 m error): use MISSION_ITEM_INT",
            )

    def _on_gcs_ack(self, msg: MavMessage, now_s: float) -> None:
        upload = self._upload
        if upload is None or peer_of(msg) != upload.peer:
            return  # the end of a download, or someone else's
        if int(getattr(msg, "mission_type", MISSION)) != MISSION:
            return  # the end of a fence or rally download during our upload
        result = int(msg.type)
        if result == mavlink.MAV_MISSION_UNSUPPORTED:
            # MAVSDK's answer to a legacy MISSION_REQUEST: "use MISSION_REQUEST_INT". It may
            # arrive late, for an earlier request, so it only ever moves us to _INT.
            bounded_put(self._fixed_kind, upload.peer, True)
            if not upload.use_int:
                upload.use_int = True
                self._request(upload, now_s)
        elif result != mavlink.MAV_MISSION_ACCEPTED:
            self._upload = None  # the GCS cancelled (or gave up); nothing changes
            self.counters.uploads_failed += 1
            self._say(Severity.WARNING, "mission upload cancelled by the ground station")

    def _request(self, upload: _Upload, now_s: float) -> None:
        upload.last_request_s = now_s
        cls = (
            mavlink.MAVLink_mission_request_int_message
            if upload.use_int
            else mavlink.MAVLink_mission_request_message
        )
        self._send(cls(upload.peer.sysid, upload.peer.compid, upload.expected, MISSION))

    def _fail(self, upload: _Upload, result: int, reason: str) -> None:
        self._upload = None
        self._finished = _Finished(upload.peer, upload.count, result)
        self.counters.uploads_failed += 1
        self._ack(upload.peer, result)
        self._say(Severity.WARNING, f"mission refused, old mission kept: {reason}")

    def _finish(self, peer: Peer, count: int, plan: MissionPlan | None) -> None:
        """Persist ``plan`` (None: clear); once it is on disk make it the mission and ACK the
        GCS (the write runs on the storage's thread: the ACK means "saved")."""
        self._upload = None
        self._finished = None  # a resend of the last item waits for the ACK below
        self._replace(plan, lambda reason: self._saved(peer, count, plan, reason))

    def _replace(self, plan: MissionPlan | None, then: Callable[[str], None]) -> None:
        """Persist ``plan``; once it is on disk make it the mission. ``then`` gets "" or the
        reason it was not (the old mission stays)."""

        def saved(error: str) -> None:
            if not error:
                self.plan = plan
                self._on_mission(plan.path if plan else None)
            then(f"cannot save it: {error}" if error else "")

        if self._path is None:
            saved("")
        else:
            self._storage.submit(self._path, mission_to_json(plan.items if plan else ()), saved)

    def _saved(self, peer: Peer, count: int, plan: MissionPlan | None, reason: str) -> None:
        result = mavlink.MAV_MISSION_ERROR if reason else mavlink.MAV_MISSION_ACCEPTED
        self._finished = _Finished(peer, count, result)
        self._ack(peer, result)
        if reason:
            self.counters.uploads_failed += 1
            self._say(Severity.ERROR, f"mission refused, old mission kept: {reason}")
        else:
            self.counters.uploads_accepted += 1
            text = f"mission accepted: {count} items" if plan else "mission cleared"
            self._say(Severity.INFO, text)

    def _ack(self, peer: Peer, result: int, mission_type: int = MISSION) -> None:
        self._send(
            mavlink.MAVLink_mission_ack_message(peer.sysid, peer.compid, result, mission_type)
        )

    # -- download, clear, set current -------------------------------------------------------
    def _on_request_list(self, msg: MavMessage, now_s: float) -> None:
        peer = peer_of(msg)
        mission_type = int(getattr(msg, "mission_type", MISSION))
        items = self._plan_items(mission_type)
        if items is None:
            self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
        elif self._upload is not None and mission_type == MISSION:
            self._ack(peer, mavlink.MAV_MISSION_DENIED)  # mid-upload, the list is changing
        else:
            count = mavlink.MAVLink_mission_count_message(
                peer.sysid, peer.compid, len(items), mission_type
            )
            self._send(count)

    def _on_request(self, msg: MavMessage, now_s: float) -> None:
        peer = peer_of(msg)
        mission_type = int(getattr(msg, "mission_type", MISSION))
        seq = int(msg.seq)
        items = self._plan_items(mission_type)
        if items is None:
            self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
        elif self._upload is not None and mission_type == MISSION:
            self._ack(peer, mavlink.MAV_MISSION_DENIED)
        elif not 0 <= seq < len(items):
            self._ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE, mission_type)
        else:
            self._send(items[seq].to_message(peer.sysid, peer.compid, mission_type))

    def _on_clear_all(self, msg: MavMessage, now_s: float) -> None:
        peer = peer_of(msg)
        mission_type = int(getattr(msg, "mission_type", MISSION))
        if mission_type in (FENCE, RALLY):
            self._refuse_plan_upload(peer, mission_type, 0)  # clearing is an empty upload
        elif mission_type not in (MISSION, mavlink.MAV_MISSION_TYPE_ALL):
            self._ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
        elif self._upload is not None:
            self._ack(peer, mavlink.MAV_MISSION_DENIED, mission_type)
            self._say(Severity.WARNING, "mission clear refused: an upload is in progress")
        else:
            self._replace(None, lambda reason: self._cleared(peer, mission_type, reason))

    def _cleared(self, peer: Peer, mission_type: int, reason: str) -> None:
        result = mavlink.MAV_MISSION_ERROR if reason else mavlink.MAV_MISSION_ACCEPTED
        self._ack(peer, result, mission_type)
        self._say(Severity.INFO if not reason else Severity.ERROR, reason or "mission cleared")

    def set_current(self, seq: int) -> tuple[int, str]:
        """Make mission item ``seq`` the current target: (MAV_RESULT, reason)."""
        if self._set_current is None:
            return mavlink.MAV_RESULT_UNSUPPORTED, "setting the current item is not supported"
        plan = self.plan
        waypoint = plan.waypoint_of_seq(seq) if plan is not None else None
        if plan is None or waypoint is None:
            return mavlink.MAV_RESULT_DENIED, f"no mission item {seq}"
        if reason := self._set_current(waypoint):
            return mavlink.MAV_RESULT_FAILED, reason
        return mavlink.MAV_RESULT_ACCEPTED, ""

    def current_message(self, seq: int) -> MavMessage:
        """MISSION_CURRENT right after a set-current (the telemetry stream sends the rest)."""
        plan = self.plan
        waypoint = plan.waypoint_of_seq(seq) if plan is not None else None
        return mission_current_message(plan, waypoint)

    def _on_set_current(self, msg: MavMessage, now_s: float) -> None:
        seq = int(msg.seq)
        result, reason = self.set_current(seq)
        if result == mavlink.MAV_RESULT_ACCEPTED:
            self._send(self.current_message(seq))
        else:
            self._say(Severity.WARNING, f"set current refused: {reason}")

    def _on_partial(self, msg: MavMessage, now_s: float) -> None:
        mission_type = int(getattr(msg, "mission_type", MISSION))
        self._ack(peer_of(msg), mavlink.MAV_MISSION_UNSUPPORTED, mission_type)
        self._say(Severity.WARNING, "partial mission transfers are not supported")

    _HANDLERS: ClassVar[dict[str, Callable[[MissionServer, MavMessage, float], None]]] = {
        "MISSION_COUNT": _on_count,
        "MISSION_ITEM_INT": _on_item,
        "MISSION_ITEM": _on_item,
        "MISSION_ACK": _on_gcs_ack,
        "MISSION_REQUEST_LIST": _on_request_list,
        "MISSION_REQUEST_INT": _on_request,
        "MISSION_REQUEST": _on_request,
        "MISSION_CLEAR_ALL": _on_clear_all,
        "MISSION_SET_CURRENT": _on_set_current,
        "MISSION_WRITE_PARTIAL_LIST": _on_partial,
        "MISSION_REQUEST_PARTIAL_LIST": _on_partial,
    }


def mission_current_message(
    plan: MissionPlan | None,
    target_waypoint: int | None,
    state: int = mavlink.MISSION_STATE_UNKNOWN,
    mission_mode: int = 0,
) -> MavMessage:
    """MISSION_CURRENT for the telemetry task.

    target_waypoint : the path waypoint guidance heads for (active segment + 1); None before
        the mission starts (reports item 0).
    state : MISSION_STATE (NOT_STARTED, ACTIVE, PAUSED, COMPLETE); NO_MISSION is set here
        when there is no mission.
    mission_mode : 1 when the vehicle is in its mission mode (AUTO), 2 when suspended, 0
        unknown.
    """
    if plan is None:
        return mavlink.MAVLink_mission_current_message(
            0, UINT16_MAX, mavlink.MISSION_STATE_NO_MISSION, mission_mode
        )
    seq = plan.seq_of_waypoint(target_waypoint) if target_waypoint is not None else 0
    return mavlink.MAVLink_mission_current_message(seq, plan.count, state, mission_mode)


def mission_item_reached_message(plan: MissionPlan, waypoint: int) -> MavMessage:
    """MISSION_ITEM_REACHED for path waypoint ``waypoint`` (controller.reached holds those)."""
    return mavlink.MAVLink_mission_item_reached_message(plan.seq_of_waypoint(waypoint))
