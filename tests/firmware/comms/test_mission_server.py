"""The mission protocol through real pymavlink bytes, one scripted exchange at a time."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from firmware_py.comms.codec import mavlink
from firmware_py.comms.fence import fence_items
from firmware_py.comms.geo import global_to_ned
from firmware_py.comms.mission_server import (
    MissionServer,
    mission_current_message,
    mission_item_reached_message,
)
from firmware_py.failsafe import FenceConfig
from firmware_py.guidance.path import WaypointPath
from firmware_py.persist import ImmediateStorage
from firmware_py.tick_types import Severity
from tests.firmware.comms.wire import (
    HOME,
    VEHICLE,
    Wire,
    ack,
    clear_all,
    count,
    item_float,
    item_int,
    paper_mission,
    request_int,
    request_list,
    same_items,
    stored,
)

OTHER_GCS = (250, 1)
R = mavlink  # results and enums


class Bench:
    """A MissionServer and a pymavlink GCS, joined by ``Wire``; the clock is ``now``."""

    def __init__(self, path: Path | None = None, **kwargs: Any) -> None:
        self.wire = Wire()
        self.other = Wire(gcs=OTHER_GCS)
        self.out: list[Any] = []  # what the GCS received, decoded
        self.said: list[tuple[Severity, str]] = []
        self.missions: list[WaypointPath | None] = []
        self.waypoints_set: list[int] = []
        self.now = 0.0
        self.server = MissionServer(
            send=lambda m: self.out.append(self.wire.down(m)),
            home=lambda: HOME,
            on_mission=self.missions.append,
            say=lambda sev, text: self.said.append((sev, text)),
            path=path,
            set_current=kwargs.pop("set_current", self._set_current),
            **kwargs,
        )

    def _set_current(self, waypoint: int) -> str:
        self.waypoints_set.append(waypoint)
        return ""

    def gcs(self, msg: Any, *, other: bool = False) -> list[Any]:
        """The GCS sends ``msg``; returns the vehicle's replies."""
        wire = self.other if other else self.wire
        self.out.clear()
        assert self.server.handle(wire.up(msg), self.now)
        return list(self.out)

    def wait(self, seconds: float) -> list[Any]:
        self.out.clear()
        self.now += seconds
        self.server.poll(self.now)
        return list(self.out)

    def upload(self, messages: list[Any]) -> Any:
        """A lossless spec upload; returns the final MISSION_ACK."""
        replies = self.gcs(count(len(messages)))
        while replies and replies[-1].get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            replies = self.gcs(messages[replies[-1].seq])
        (final,) = replies
        assert final.get_type() == "MISSION_ACK"
        return final


def only(replies: list[Any], kind: str) -> Any:
    assert [r.get_type() for r in replies] == [kind], replies
    return replies[0]


def test_upload_is_count_request_item_ack_and_hands_the_path_over() -> None:
    bench = Bench()
    mission = paper_mission(20)
    req = only(bench.gcs(count(20)), "MISSION_REQUEST_INT")
    assert (req.seq, req.target_system, req.target_component, req.mission_type) == (0, 255, 190, 0)
    final = bench.upload(mission)
    assert final.type == R.MAV_MISSION_ACCEPTED
    assert (final.target_system, final.target_component) == (255, 190)
    assert same_items(bench.server.items, stored(mission))
    (path,) = bench.missions
    assert path is not None and path.n_waypoints == 20
    assert bench.said[-1] == (Severity.INFO, "mission accepted: 20 items")


def test_download_returns_exactly_what_was_uploaded() -> None:
    bench = Bench()
    mission = paper_mission(6)
    bench.upload(mission)
    listed = only(bench.gcs(request_list()), "MISSION_COUNT")
    assert listed.count == 6
    got = [only(bench.gcs(request_int(i)), "MISSION_ITEM_INT") for i in range(6)]
    assert same_items(stored(got), stored(mission))
    # a legacy MISSION_REQUEST is answered with MISSION_ITEM_INT too (spec, since deprecation)
    legacy = mavlink.MAVLink_mission_request_message(*VEHICLE, 2, 0)
    assert only(bench.gcs(legacy), "MISSION_ITEM_INT").x == mission[2].x
    assert bench.gcs(ack()) == []  # the GCS's final ACK ends the download quietly
    past = only(bench.gcs(request_int(6)), "MISSION_ACK")
    assert past.type == R.MAV_MISSION_INVALID_SEQUENCE


def test_empty_vehicle_lists_zero_items() -> None:
    assert only(Bench().gcs(request_list()), "MISSION_COUNT").count == 0


def test_legacy_float_items_from_an_old_gcs_are_accepted() -> None:
    bench = Bench()
    floats = [item_float(i, HOME.lat_deg + i * 2e-5, HOME.lon_deg) for i in range(3)]
    assert bench.upload(floats).type == R.MAV_MISSION_ACCEPTED
    assert bench.server.plan is not None
    assert bench.server.plan.path.points[2][0] == pytest.approx(
        2 * 2e-5 * HOME.m_per_deg_lat, abs=0.5
    )


def test_count_zero_clears_the_mission() -> None:
    bench = Bench()
    bench.upload(paper_mission(4))
    assert only(bench.gcs(count(0)), "MISSION_ACK").type == R.MAV_MISSION_ACCEPTED
    assert bench.server.plan is None and bench.missions[-1] is None


def test_clear_all_clears_and_acks() -> None:
    bench = Bench()
    bench.upload(paper_mission(4))
    assert only(bench.gcs(clear_all()), "MISSION_ACK").type == R.MAV_MISSION_ACCEPTED
    assert bench.server.plan is None and bench.missions[-1] is None


def test_count_over_capacity_is_no_space() -> None:
    bench = Bench(capacity=10)
    assert only(bench.gcs(count(11)), "MISSION_ACK").type == R.MAV_MISSION_NO_SPACE
    assert not bench.server.receiving
    assert "10 fit" in bench.said[-1][1]


POOL = FenceConfig(enabled=True, x_min_m=0.0, x_max_m=15.0, y_min_m=0.0, y_max_m=2.0)


def download(bench: Bench, mission_type: int) -> list[Any]:
    """The spec's download of ``mission_type``: the items, then our MISSION_ACK."""
    reply = only(bench.gcs(request_list(mission_type=mission_type)), "MISSION_COUNT")
    assert reply.mission_type == mission_type
    items = [
        only(bench.gcs(request_int(seq, mission_type=mission_type)), "MISSION_ITEM_INT")
        for seq in range(reply.count)
    ]
    assert bench.gcs(ack(mission_type=mission_type)) == []
    return items


def test_the_pool_is_served_as_a_fence_polygon() -> None:
    bench = Bench(fence=lambda: fence_items(POOL, HOME))
    items = download(bench, R.MAV_MISSION_TYPE_FENCE)
    assert [i.command for i in items] == [R.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION] * 4
    assert all(i.param1 == 4 and i.mission_type == R.MAV_MISSION_TYPE_FENCE for i in items)
    corners = [global_to_ned(HOME, i.x / 1e7, i.y / 1e7) for i in items]
    expected = [(0.0, 0.0), (15.0, 0.0), (15.0, 2.0), (0.0, 2.0)]  # SW, NW, NE, SE
    assert np.allclose(corners, expected, atol=0.02)  # 1e-7 deg ≈ 1 cm
    off = Bench(fence=lambda: fence_items(replace(POOL, enabled=False), HOME))
    assert download(off, R.MAV_MISSION_TYPE_FENCE) == []


def test_rally_is_an_empty_list_and_fence_uploads_are_refused_with_a_reason() -> None:
    bench = Bench(fence=lambda: fence_items(POOL, HOME))
    assert download(bench, R.MAV_MISSION_TYPE_RALLY) == []
    reply = only(bench.gcs(count(0, mission_type=R.MAV_MISSION_TYPE_RALLY)), "MISSION_ACK")
    assert (reply.type, reply.mission_type) == (R.MAV_MISSION_ACCEPTED, R.MAV_MISSION_TYPE_RALLY)
    for msg in (
        count(3, mission_type=R.MAV_MISSION_TYPE_RALLY),
        count(4, mission_type=R.MAV_MISSION_TYPE_FENCE),
        clear_all(mission_type=R.MAV_MISSION_TYPE_FENCE),
    ):
        bench.said.clear()
        reply = only(bench.gcs(msg), "MISSION_ACK")
        assert reply.mission_type == msg.mission_type
        assert reply.type in (R.MAV_MISSION_DENIED, R.MAV_MISSION_UNSUPPORTED)
        assert any("refused" in text for _, text in bench.said), bench.said
    assert not bench.server.receiving
    assert len(download(bench, R.MAV_MISSION_TYPE_FENCE)) == 4  # unchanged


def test_without_a_fence_its_requests_are_unsupported() -> None:
    bench = Bench()
    for msg in (count(3, mission_type=1), request_list(mission_type=1), clear_all(mission_type=1)):
        reply = only(bench.gcs(msg), "MISSION_ACK")
        assert (reply.type, reply.mission_type) == (R.MAV_MISSION_UNSUPPORTED, 1)


def test_a_fence_download_ack_does_not_cancel_a_mission_upload() -> None:
    bench = Bench(fence=lambda: fence_items(POOL, HOME))
    only(bench.gcs(count(3)), "MISSION_REQUEST_INT")
    assert bench.gcs(ack(R.MAV_MISSION_ERROR, mission_type=R.MAV_MISSION_TYPE_FENCE)) == []
    assert bench.server.receiving


def test_messages_for_another_vehicle_are_ignored() -> None:
    bench = Bench()
    for target in ((2, 1), (1, 2)):
        assert bench.gcs(count(3, target=target)) == []
        assert bench.gcs(request_list(target=target)) == []
    assert not bench.server.receiving
    assert only(bench.gcs(count(3, target=(0, 0))), "MISSION_REQUEST_INT")  # broadcast is fine


class TestBadUploadsKeepTheOldMission:
    def setup_method(self) -> None:
        self.bench = Bench()
        self.old = paper_mission(5)
        self.bench.upload(self.old)
        self.bench.missions.clear()

    def assert_old_kept(self) -> None:
        assert same_items(self.bench.server.items, stored(self.old))
        assert self.bench.missions == []  # the controller was never told anything
        assert not self.bench.server.receiving

    @pytest.mark.parametrize(
        ("bad", "code"),
        [
            (item_float(1, math.nan, 8.5), R.MAV_MISSION_INVALID_PARAM5_X),
            (item_float(1, 47.39, math.inf), R.MAV_MISSION_INVALID_PARAM6_Y),
            (item_int(1, 473977420, 85455940, command=22), R.MAV_MISSION_UNSUPPORTED),
            (item_int(1, 473977420, 85455940, frame=8), R.MAV_MISSION_UNSUPPORTED_FRAME),
        ],
    )
    def test_an_invalid_item_cancels_with_its_error(self, bad: Any, code: int) -> None:
        new = paper_mission(4)
        self.bench.gcs(count(4))
        self.bench.gcs(new[0])
        reply = only(self.bench.gcs(bad), "MISSION_ACK")
        assert reply.type == code
        self.assert_old_kept()
        assert "old mission kept" in self.bench.said[-1][1]
        # and the rest of the transfer is not taken for a new one
        assert self.bench.gcs(new[2]) == []
        self.assert_old_kept()

    def test_a_seq_past_the_count_is_invalid_sequence(self) -> None:
        self.bench.gcs(count(3))
        reply = only(self.bench.gcs(item_int(3, 473977420, 85455940)), "MISSION_ACK")
        assert reply.type == R.MAV_MISSION_INVALID_SEQUENCE
        self.assert_old_kept()

    def test_a_count_over_the_capacity_is_no_space(self) -> None:
        reply = only(self.bench.gcs(count(1001)), "MISSION_ACK")
        assert reply.type == R.MAV_MISSION_NO_SPACE
        self.assert_old_kept()

    def test_duplicated_and_reordered_items_then_a_nan_one_keep_the_old_mission(self) -> None:
        new = paper_mission(4)
        self.bench.gcs(count(4))
        self.bench.gcs(new[0])
        self.bench.gcs(new[0])  # duplicated
        self.bench.gcs(new[2])  # ahead of the one expected
        self.bench.gcs(new[1])
        reply = only(self.bench.gcs(item_float(2, math.nan, math.nan)), "MISSION_ACK")
        assert reply.type == R.MAV_MISSION_INVALID_PARAM5_X
        self.assert_old_kept()

    def test_a_mission_of_one_waypoint_is_invalid(self) -> None:
        reply = self.bench.upload(paper_mission(2)[:1])
        assert reply.type == R.MAV_MISSION_INVALID
        self.assert_old_kept()

    def test_an_upload_abandoned_halfway_times_out_after_the_retries(self) -> None:
        new = paper_mission(6)
        self.bench.gcs(count(6))
        self.bench.gcs(new[0])
        self.bench.gcs(new[1])
        # the GCS answered _INT requests: every retry is _INT (item 2), then it is cancelled
        kinds = ["_INT"] * 5
        for kind in kinds:
            assert self.bench.wait(1.0) == []  # not yet
            req = only(self.bench.wait(0.5), "MISSION_REQUEST" + kind)
            assert req.seq == 2  # the one it still waits for
        cancel = only(self.bench.wait(1.5), "MISSION_ACK")
        assert cancel.type == R.MAV_MISSION_OPERATION_CANCELLED
        self.assert_old_kept()
        assert "timed out" in self.bench.said[-1][1]

    def test_the_gcs_cancelling_keeps_the_old_mission(self) -> None:
        self.bench.gcs(count(6))
        self.bench.gcs(paper_mission(6)[0])
        assert self.bench.gcs(ack(R.MAV_MISSION_OPERATION_CANCELLED)) == []
        self.assert_old_kept()

    def test_another_gcs_cannot_cut_in(self) -> None:
        new = paper_mission(3)
        self.bench.gcs(count(3))
        assert (
            only(self.bench.gcs(count(2), other=True), "MISSION_ACK").type == R.MAV_MISSION_DENIED
        )
        assert only(self.bench.gcs(new[0], other=True), "MISSION_ACK").type == R.MAV_MISSION_DENIED
        denied = only(self.bench.gcs(clear_all(), other=True), "MISSION_ACK")
        assert denied.type == R.MAV_MISSION_DENIED
        assert (
            only(self.bench.gcs(request_list(), other=True), "MISSION_ACK").type
            == R.MAV_MISSION_DENIED
        )
        # the first GCS finishes undisturbed
        for i in range(2):
            assert only(self.bench.gcs(new[i]), "MISSION_REQUEST_INT").seq == i + 1
        assert only(self.bench.gcs(new[2]), "MISSION_ACK").type == R.MAV_MISSION_ACCEPTED


def test_out_of_order_items_are_re_requested_and_duplicates_ignored() -> None:
    bench = Bench()
    mission = paper_mission(4)
    bench.gcs(count(4))
    assert only(bench.gcs(mission[0]), "MISSION_REQUEST_INT").seq == 1
    assert only(bench.gcs(mission[2]), "MISSION_REQUEST_INT").seq == 1  # ahead: ask again
    assert bench.gcs(mission[0]) == []  # a duplicate
    assert only(bench.gcs(mission[1]), "MISSION_REQUEST_INT").seq == 2
    bench.gcs(mission[2])
    assert only(bench.gcs(mission[3]), "MISSION_ACK").type == R.MAV_MISSION_ACCEPTED
    assert same_items(bench.server.items, stored(mission))
    assert (bench.server.counters.out_of_order, bench.server.counters.duplicates) == (1, 1)


def test_a_gcs_resending_the_last_item_gets_the_next_request_again() -> None:
    # the vehicle's request for item 2 was lost; the GCS times out and resends item 1
    bench = Bench()
    mission = paper_mission(4)
    bench.gcs(count(4))
    bench.gcs(mission[0])
    bench.gcs(mission[1])
    assert bench.gcs(mission[1]) == []  # at once: a duplicated packet, not a resend
    bench.now += 1.0
    assert only(bench.gcs(mission[1]), "MISSION_REQUEST_INT").seq == 2


def test_a_lost_final_ack_is_sent_again_when_the_last_item_comes_again() -> None:
    bench = Bench()
    mission = paper_mission(3)
    bench.upload(mission)
    assert only(bench.gcs(mission[2]), "MISSION_ACK").type == R.MAV_MISSION_ACCEPTED
    assert bench.gcs(mission[1]) == []  # other stale items are just ignored
    assert len(bench.missions) == 1  # and nothing is applied twice


def test_a_new_count_from_the_same_gcs_restarts_its_upload() -> None:
    bench = Bench()
    first, second = paper_mission(4), paper_mission(3, radius=0.5)
    bench.gcs(count(4))
    bench.gcs(first[0])
    assert only(bench.gcs(count(3)), "MISSION_REQUEST_INT").seq == 0
    assert bench.upload(second).type == R.MAV_MISSION_ACCEPTED
    assert same_items(bench.server.items, stored(second))


def test_a_guided_goto_item_is_not_a_mission_upload() -> None:
    bench = Bench()
    goto = item_float(0, 47.39, 8.54)
    goto.current = 2  # MAVProxy's "guided": a MISSION_ITEM with current = 2
    assert only(bench.gcs(goto), "MISSION_ACK").type == R.MAV_MISSION_UNSUPPORTED
    assert bench.server.plan is None


def test_partial_transfers_are_unsupported() -> None:
    partial = mavlink.MAVLink_mission_write_partial_list_message(*VEHICLE, 1, 1, 0)
    assert only(Bench().gcs(partial), "MISSION_ACK").type == R.MAV_MISSION_UNSUPPORTED


class TestStockGroundStations:
    def test_a_gcs_that_answers_only_legacy_requests_gets_them_after_every_int_retry(
        self,
    ) -> None:
        # Older MAVProxy serves only MISSION_REQUEST (1.8.75 serves both), with
        # MISSION_ITEM_INT in the legacy frame numbers and degrees × 1e7
        bench = Bench()
        mission = [
            item_int(i, m.x, m.y, frame=R.MAV_FRAME_GLOBAL_RELATIVE_ALT)
            for i, m in enumerate(paper_mission(5))
        ]
        assert bench.gcs(clear_all())[0].type == R.MAV_MISSION_ACCEPTED
        only(bench.gcs(count(5)), "MISSION_REQUEST_INT")  # ignored
        for _ in range(5):
            only(bench.wait(1.5), "MISSION_REQUEST_INT")  # ignored
        req = only(bench.wait(1.5), "MISSION_REQUEST")  # the fallback, for this upload
        while req.get_type() == "MISSION_REQUEST":
            (req,) = bench.gcs(mission[req.seq])
        assert req.type == R.MAV_MISSION_ACCEPTED
        # nothing remembered: the next upload starts with _INT again
        assert only(bench.gcs(count(5)), "MISSION_REQUEST_INT").seq == 0

    def test_mavsdk_refuses_legacy_requests_with_unsupported(self) -> None:
        # MAVSDK (mavlink_mission_transfer_client.cpp) answers MISSION_REQUEST from a non-
        # ArduPilot vehicle with MISSION_ACK UNSUPPORTED and keeps waiting for _INT requests
        bench = Bench()
        mission = paper_mission(4)
        bench.gcs(count(4))
        for _ in range(5):
            only(bench.wait(1.5), "MISSION_REQUEST_INT")  # as if all of them were lost
        only(bench.wait(1.5), "MISSION_REQUEST")
        req = only(bench.gcs(ack(R.MAV_MISSION_UNSUPPORTED)), "MISSION_REQUEST_INT")
        assert bench.server.receiving
        # from now on it never alternates for this GCS
        assert only(bench.wait(1.5), "MISSION_REQUEST_INT").seq == req.seq
        while req.get_type() == "MISSION_REQUEST_INT":
            (req,) = bench.gcs(mission[req.seq])
        assert req.type == R.MAV_MISSION_ACCEPTED


def test_set_current_moves_guidance_and_reports_mission_current() -> None:
    bench = Bench()
    bench.upload(paper_mission(5))
    current = mavlink.MAVLink_mission_set_current_message(*VEHICLE, 3)
    reply = only(bench.gcs(current), "MISSION_CURRENT")
    assert (reply.seq, reply.total) == (3, 5)
    assert bench.waypoints_set == [3]
    bad = mavlink.MAVLink_mission_set_current_message(*VEHICLE, 9)
    assert bench.gcs(bad) == []
    assert "no mission item 9" in bench.said[-1][1]


def test_set_current_without_a_hook_is_unsupported() -> None:
    bench = Bench(set_current=None)
    bench.upload(paper_mission(3))
    result, reason = bench.server.set_current(1)
    assert result == R.MAV_RESULT_UNSUPPORTED and "not supported" in reason


def test_telemetry_builders_map_waypoints_to_seqs() -> None:
    bench = Bench()
    assert bench.wire.down(mission_current_message(None, None)).total == 65535
    bench.upload(paper_mission(5))
    plan = bench.server.plan
    msg = bench.wire.down(mission_current_message(plan, 2, R.MISSION_STATE_ACTIVE, 1))
    assert (msg.seq, msg.total, msg.mission_state, msg.mission_mode) == (2, 5, 3, 1)
    assert plan is not None
    assert bench.wire.down(mission_item_reached_message(plan, 4)).seq == 4


class TestPersistence:
    def test_accepted_mission_is_saved_and_loaded_at_start(self, tmp_path: Path) -> None:
        path = tmp_path / "mission.json"
        mission = paper_mission(6)
        Bench(path).upload(mission)
        restarted = Bench(path)
        assert restarted.server.load() == ""
        assert same_items(restarted.server.items, stored(mission))
        assert restarted.missions[0] is not None and restarted.missions[0].n_waypoints == 6

    def test_cleared_mission_stays_cleared(self, tmp_path: Path) -> None:
        path = tmp_path / "mission.json"
        bench = Bench(path)
        bench.upload(paper_mission(6))
        bench.gcs(clear_all())
        restarted = Bench(path)
        assert restarted.server.load() == "" and restarted.server.plan is None

    def test_a_torn_file_loads_nothing_and_says_why(self, tmp_path: Path) -> None:
        path = tmp_path / "mission.json"
        Bench(path).upload(paper_mission(6))
        path.write_bytes(path.read_bytes()[:100])  # torn by something outside our writer
        restarted = Bench(path)
        assert "damaged" in restarted.server.load()
        assert restarted.server.plan is None and restarted.missions == []
        assert path.exists()  # left for inspection

    def test_a_failed_save_refuses_the_mission_and_keeps_the_old_one(
        self, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
    ) -> None:
        path = tmp_path / "mission.json"
        bench = Bench(path)
        old = paper_mission(4)
        bench.upload(old)

        def disk_full(path: Path, data: bytes) -> None:
            raise OSError(28, "No space left on device")

        monkeypatch.setattr(bench.server, "_storage", ImmediateStorage(disk_full))
        reply = bench.upload(paper_mission(7))
        monkeypatch.undo()
        assert reply.type == R.MAV_MISSION_ERROR
        assert "No space left" in bench.said[-1][1]
        assert same_items(bench.server.items, stored(old))
        restarted = Bench(path)
        restarted.server.load()
        assert same_items(restarted.server.items, stored(old))


def test_one_lost_request_does_not_put_a_gcs_on_float_items_for_good() -> None:
    # Issue 14 item 2: after a lost first MISSION_REQUEST_INT the server fell back to the
    # legacy MISSION_REQUEST, remembered that for the GCS and took float MISSION_ITEMs
    # (~0.2 m error at these latitudes, in a 2 m pool) from it from then on.
    bench = Bench()
    mission = paper_mission(4)
    only(bench.gcs(count(4)), "MISSION_REQUEST_INT")  # lost on the way
    for _ in range(bench.server.max_retries):  # every retry asks for _INT again first
        req = only(bench.wait(1.5), "MISSION_REQUEST_INT")
    while req.get_type() == "MISSION_REQUEST_INT":
        (req,) = bench.gcs(mission[req.seq])
    assert req.type == R.MAV_MISSION_ACCEPTED
    # nothing remembered: the next upload starts with _INT, and float items never came
    assert only(bench.gcs(count(4)), "MISSION_REQUEST_INT").seq == 0
    assert not any("float" in text for _, text in bench.said)


def test_float_items_are_accepted_with_a_warning() -> None:
    bench = Bench()
    floats = [item_float(i, HOME.lat_deg + i * 2e-5, HOME.lon_deg) for i in range(3)]
    assert bench.upload(floats).type == R.MAV_MISSION_ACCEPTED
    warnings = [text for sev, text in bench.said if sev == Severity.WARNING]
    assert any("3 float MISSION_ITEM" in text for text in warnings)
