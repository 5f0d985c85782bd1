"""Mission upload over a lossy link (issue 7): the outcome is the exact new mission or a
clean failure that leaves the old one — never anything else.

Both directions drop, duplicate and delay packets (the jitter reorders them) on a seeded
random generator and simulated time; both sides run the spec's 1.5 s timeout with 5 retries.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import Any

import pytest

from firmware_py.comms.codec import mavlink, new_mavlink
from firmware_py.comms.mission_server import MissionServer
from tests.firmware.comms.wire import (
    GCS,
    HOME,
    VEHICLE,
    LossyPipe,
    UploadClient,
    paper_mission,
    same_items,
    stored,
)

DT_S = 0.005
SEEDS = range(50)


@dataclass
class Outcome:
    client_result: int | None  # the final MISSION_ACK the client saw, None if it gave up
    new: bool  # the vehicle holds exactly the new mission
    old: bool  # the vehicle holds exactly the old mission
    applied: int  # missions handed to the controller during the run


def run_upload(
    seed: int, drop: float, dup: float = 0.05, jitter_s: float = 0.08, **client_kwargs: Any
) -> Outcome:
    rng = random.Random(seed)
    up = LossyPipe(rng, drop, dup, jitter_s=jitter_s)  # GCS → vehicle
    down = LossyPipe(rng, drop, dup, jitter_s=jitter_s)  # vehicle → GCS
    gcs_tx, gcs_rx = new_mavlink(*GCS), new_mavlink(*GCS)
    vehicle_tx, vehicle_rx = new_mavlink(*VEHICLE), new_mavlink(*VEHICLE)
    now = 0.0
    applied: list[Any] = []
    server = MissionServer(
        send=lambda m: down.push(m.pack(vehicle_tx), now),
        home=lambda: HOME,
        on_mission=applied.append,
        say=lambda severity, text: None,
    )
    old, new = paper_mission(8), paper_mission(20, radius=0.25)
    # the old mission, uploaded over a clean link
    clean = UploadClient(
        old, lambda m: server.handle(vehicle_rx.parse_buffer(m.pack(gcs_tx))[0], 0)
    )
    server_out: list[Any] = []
    server._send = server_out.append
    clean.start(0.0)
    while server_out:
        clean.on_message(server_out.pop(0), 0.0)
    assert clean.result == mavlink.MAV_MISSION_ACCEPTED
    server._send = lambda m: down.push(m.pack(vehicle_tx), now)
    applied.clear()

    client = UploadClient(new, lambda m: up.push(m.pack(gcs_tx), now), **client_kwargs)
    client.start(now)
    end = 120.0
    while now < end:
        for data in up.pop_due(now):
            for msg in vehicle_rx.parse_buffer(data) or []:
                server.handle(msg, now)
        server.poll(now)
        for data in down.pop_due(now):
            for msg in gcs_rx.parse_buffer(data) or []:
                client.on_message(msg, now)
        client.poll(now)
        if client.done and not server.receiving and end == 120.0:
            end = now + 12.0  # let stragglers (duplicates, late packets) arrive and settle
        now += DT_S
    assert not server.receiving
    return Outcome(
        client_result=client.result,
        new=same_items(server.items, stored(new)),
        old=same_items(server.items, stored(old)),
        applied=len(applied),
    )


def check(outcome: Outcome) -> None:
    assert outcome.new or outcome.old, "the vehicle holds a mission nobody uploaded"
    if outcome.client_result == mavlink.MAV_MISSION_ACCEPTED:
        assert outcome.new, "the GCS was told ACCEPTED but the vehicle has another mission"
    if outcome.old:
        assert outcome.applied == 0
    else:
        assert outcome.applied == 1  # applied once, atomically


@pytest.mark.parametrize("drop", [0.1, 0.3])
def test_upload_over_a_lossy_link_is_exact_or_cleanly_refused(drop: float) -> None:
    outcomes = [run_upload(seed, drop) for seed in SEEDS]
    for outcome in outcomes:
        check(outcome)
    succeeded = sum(o.client_result == mavlink.MAV_MISSION_ACCEPTED for o in outcomes)
    # The retries carry the uploads through: all of them at 10 %; at 30 % a 20-item upload
    # fails when one exchange (p = 0.49 per try) fails six times running (≈ 1.5 % per item).
    assert succeeded >= (len(SEEDS) if drop == 0.1 else 0.8 * len(SEEDS)), succeeded


@pytest.mark.parametrize(
    ("kwargs", "share"),
    [
        # An old GCS that answers legacy requests only: it gets them once every _INT retry
        # has gone unanswered, so its uploads fail sooner under loss.
        ({"answers": ("MISSION_REQUEST",)}, 0.9),
        # MAVSDK-like: _INT only, answers legacy requests with MISSION_ACK UNSUPPORTED
        ({"nack_legacy": True}, 1.0),
    ],
)
def test_stock_gcs_behaviours_survive_ten_percent_loss(
    kwargs: dict[str, Any], share: float
) -> None:
    outcomes = [run_upload(seed, 0.1, **kwargs) for seed in range(30)]
    for outcome in outcomes:
        check(outcome)
    succeeded = sum(o.client_result == mavlink.MAV_MISSION_ACCEPTED for o in outcomes)
    assert succeeded >= share * len(outcomes), succeeded


def test_a_link_that_dies_leaves_the_old_mission() -> None:
    outcome = run_upload(0, drop=1.0)
    assert outcome.client_result is None and outcome.old and outcome.applied == 0
