"""The mission protocol (https://mavlink.io/en/services/mission.html), as a GCS.

Upload: MISSION_COUNT, then each MISSION_REQUEST_INT / MISSION_REQUEST answered with
MISSION_ITEM_INT; on ``timeout_s`` of silence the GCS resends its last message
(MISSION_COUNT, or the last item) up to ``retries`` times, then cancels (MISSION_ACK
OPERATION_CANCELLED). Success is reported only for MISSION_ACK ACCEPTED after the last item;
any other ACK raises ``MissionError`` with the vehicle's result name — the vehicle keeps its
previous mission. Download: MISSION_REQUEST_LIST, MISSION_REQUEST_INT per item, MISSION_ACK.
"""

from __future__ import annotations

from collections.abc import Sequence

from groundstation.client.core import UINT16_MAX, ClientCore, Progress
from groundstation.client.errors import MissionError, VehicleTimeout, enum_name
from groundstation.link import MavMessage, mavlink
from groundstation.mission import GLOBAL_FRAMES, LOCAL_SCALE, Waypoint

MISSION = mavlink.MAV_MISSION_TYPE_MISSION


def item_from_message(msg: MavMessage) -> Waypoint:
    """A downloaded MISSION_ITEM_INT (or legacy float MISSION_ITEM) as a ``Waypoint``."""
    frame = int(msg.frame)
    if msg.get_type() == "MISSION_ITEM_INT":
        x, y = int(msg.x), int(msg.y)
    else:
        scale = 1e7 if frame in GLOBAL_FRAMES else LOCAL_SCALE
        x, y = round(float(msg.x) * scale), round(float(msg.y) * scale)
    return Waypoint(
        lat_e7=x,
        lon_e7=y,
        alt_m=float(msg.z),
        radius_m=float(msg.param2),
        hold_s=float(msg.param1),
        pass_radius_m=float(msg.param3),
        yaw_deg=float(msg.param4),
        frame=frame,
        command=int(msg.command),
        autocontinue=int(msg.autocontinue),
    )


class MissionProtocol(ClientCore):
    """Upload, download and clear the vehicle's mission (the module docstring)."""

    def _mission_reply(self, msg: MavMessage) -> bool:
        return bool(int(getattr(msg, "mission_type", MISSION) or 0) == MISSION)

    def _download_reply(self, msg: MavMessage) -> bool:
        """A reply to a download request: an ACCEPTED MISSION_ACK never is one (the vehicle
        answers with MISSION_COUNT / MISSION_ITEM_INT, or an error ACK) — it is a late or
        repeated answer to an earlier upload, which a lossy link delivers."""
        if not self._mission_reply(msg):
            return False
        return not (
            msg.get_type() == "MISSION_ACK" and int(msg.type) == mavlink.MAV_MISSION_ACCEPTED
        )

    def _mission_ack(self, result: int) -> None:
        ts, tc = self._require_target()
        self.send(mavlink.MAVLink_mission_ack_message(ts, tc, result, MISSION))

    def _mission_refused(self, what: str, ack: MavMessage) -> MissionError:
        result = int(ack.type)
        reason = self._reason_after(self.statustext_count)
        name = enum_name("MAV_MISSION_RESULT", result)
        text = f"{what} refused by the vehicle: {name}" + (f" ({reason})" if reason else "")
        return MissionError(text, result, reason)

    def upload_mission(
        self,
        items: Sequence[Waypoint],
        progress: Progress | None = None,
        timeout_s: float = 1.5,
        retries: int = 5,
    ) -> None:
        """Upload ``items`` as the vehicle's mission (seq = position; item 0 current).

        Returns once the vehicle has answered MISSION_ACK ACCEPTED after the last item.
        Raises ``MissionError`` (the vehicle refused: its result name, and its STATUSTEXT
        reason when it gives one) or ``VehicleTimeout`` (no answer within ``retries``
        resends ``timeout_s`` apart; the transfer is then cancelled). In both cases the
        vehicle keeps its previous mission, as the protocol guarantees.
        """
        ts, tc = self._require_target()
        count = len(items)
        if count > UINT16_MAX:
            raise ValueError(f"{count} items: MISSION_COUNT holds at most {UINT16_MAX}")
        count_msg = mavlink.MAVLink_mission_count_message(ts, tc, count, MISSION)
        self.send(count_msg)
        silent = 0
        last_sent: int | None = None
        sent_last_item = count == 0
        answered = 0
        max_answers = (count + 1) * (retries + 2)
        kinds = ("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK")
        while True:
            msg = self.wait_message(kinds, timeout_s, self._mission_reply)
            if msg is None:
                silent += 1
                if silent > retries:
                    self._mission_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)
                    done = 0 if last_sent is None else last_sent
                    raise VehicleTimeout(
                        f"mission upload timed out at item {done}/{count} after {retries} "
                        "retries; the vehicle keeps its previous mission"
                    )
                if last_sent is None:
                    self.send(count_msg)
                else:
                    self.send(self._item_message(items, last_sent))
                continue
            silent = 0
            if msg.get_type() == "MISSION_ACK":
                if int(msg.type) == mavlink.MAV_MISSION_ACCEPTED:
                    if sent_last_item:
                        if progress is not None:
                            progress(count, count)
                        return
                    continue  # an ACCEPTED from an earlier transfer: not ours
                raise self._mission_refused("mission upload", msg)
            seq = int(msg.seq)
            if not 0 <= seq < count:
                continue  # a request we cannot answer; the vehicle will time out or re-ask
            answered += 1
            if answered > max_answers:
                self._mission_ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)
                raise MissionError(
                    "mission upload cancelled: the vehicle kept re-requesting items",
                    mavlink.MAV_MISSION_OPERATION_CANCELLED,
                )
            if progress is not None:
                progress(seq, count)
            self.send(self._item_message(items, seq))
            last_sent = seq
            sent_last_item = sent_last_item or seq == count - 1

    def _item_message(self, items: Sequence[Waypoint], seq: int) -> MavMessage:
        ts, tc = self._require_target()
        it = items[seq]
        return mavlink.MAVLink_mission_item_int_message(
            ts,
            tc,
            seq,
            it.frame,
            it.command,
            1 if seq == 0 else 0,
            it.autocontinue,
            it.hold_s,
            it.radius_m,
            it.pass_radius_m,
            it.yaw_deg,
            it.lat_e7,
            it.lon_e7,
            it.alt_m,
            MISSION,
        )

    def download_mission(self, timeout_s: float = 1.5, retries: int = 5) -> list[Waypoint]:
        """The vehicle's mission (MISSION_REQUEST_LIST, MISSION_REQUEST_INT per item,
        MISSION_ACK). Raises ``MissionError`` / ``VehicleTimeout``."""
        ts, tc = self._require_target()
        reply = self._ask(
            mavlink.MAVLink_mission_request_list_message(ts, tc, MISSION),
            ("MISSION_COUNT", "MISSION_ACK"),
            "mission download",
            timeout_s,
            retries,
            self._download_reply,
        )
        if reply.get_type() == "MISSION_ACK":
            raise self._mission_refused("mission download", reply)
        items: list[Waypoint] = []
        for seq in range(int(reply.count)):

            def wanted(m: MavMessage, seq: int = seq) -> bool:
                if not self._download_reply(m):
                    return False
                return m.get_type() == "MISSION_ACK" or int(m.seq) == seq

            msg = self._ask(
                mavlink.MAVLink_mission_request_int_message(ts, tc, seq, MISSION),
                ("MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK"),
                f"mission download (item {seq})",
                timeout_s,
                retries,
                wanted,
            )
            if msg.get_type() == "MISSION_ACK":
                raise self._mission_refused("mission download", msg)
            items.append(item_from_message(msg))
        self._mission_ack(mavlink.MAV_MISSION_ACCEPTED)
        return items

    def clear_mission(self, timeout_s: float = 1.5, retries: int = 5) -> None:
        """MISSION_CLEAR_ALL; raises ``MissionError`` unless ACCEPTED."""
        ts, tc = self._require_target()
        ack = self._ask(
            mavlink.MAVLink_mission_clear_all_message(ts, tc, MISSION),
            "MISSION_ACK",
            "mission clear",
            timeout_s,
            retries,
            self._mission_reply,
        )
        if int(ack.type) != mavlink.MAV_MISSION_ACCEPTED:
            raise self._mission_refused("mission clear", ack)
