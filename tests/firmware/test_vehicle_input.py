"""Ground-station input between link loops: a mission upload is answered message by message
as the datagrams arrive (Vehicle.service_gcs_input), not one message per 20 ms link loop,
and the firmware's main loop wakes for either input (InputWait)."""

from __future__ import annotations

import select
from collections import deque
from typing import Any

from firmware_py.app.main import InputWait
from firmware_py.app.vehicle import Vehicle, VehicleOptions
from firmware_py.comms.codec import mavlink, new_mavlink
from firmware_py.persist import WriterThread
from mavzenoh.link import RingQueue
from tests.firmware.comms.wire import GCS, count, paper_mission
from tests.firmware.vehicle_bench import VehicleBench


class GroundStation:
    """Packs what a GCS sends into datagrams and parses what the vehicle sends back."""

    def __init__(self) -> None:
        self.tx = new_mavlink(*GCS)
        self.rx = new_mavlink(*GCS)
        self.inbox: deque[bytes] = deque()  # GCS → vehicle datagrams, not yet read
        self.received: list[Any] = []

    def send(self, msg: Any) -> None:
        self.inbox.append(bytes(msg.pack(self.tx)))

    def recv_all(self) -> list[bytes]:
        out = list(self.inbox)
        self.inbox.clear()
        return out

    def on_datagram(self, data: bytes) -> None:
        self.received += self.rx.parse_buffer(data) or []

    def last(self, kind: str) -> Any:
        return next(m for m in reversed(self.received) if m.get_type() == kind)


def test_a_mission_upload_is_answered_between_link_loops() -> None:
    gcs = GroundStation()
    vehicle = Vehicle(VehicleOptions(), gcs.on_datagram, lambda _b: None, recv_gcs=gcs.recv_all)
    items = paper_mission(40)
    gcs.send(count(len(items)))
    now = 0.0
    for _ in range(len(items) + 1):
        vehicle.service_gcs_input(now)
        now += 1e-4  # 0.1 ms per round trip: far less than a link period
        reply = gcs.received[-1]
        if reply.get_type() != "MISSION_REQUEST_INT":
            break
        gcs.send(items[reply.seq])
    ack = gcs.last("MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert len(vehicle.endpoint.mission.items) == 40
    assert vehicle.link.report().loops == 0  # no link loop ran: the input was served at once


class StubZenoh:
    """The part of FrameLink that InputWait uses, on a real RingQueue."""

    def __init__(self) -> None:
        self.queue = RingQueue(8)

    def wakeup_fd(self) -> int:
        return self.queue.wakeup_fd()

    def clear_wakeup(self) -> None:
        self.queue.clear_wakeup()

    def recv_nowait(self) -> tuple[str, bytes] | None:
        return self.queue.get_nowait()


class StubUdp:
    def __init__(self) -> None:
        import socket

        self.rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.rx.bind(("127.0.0.1", 0))
        self.tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def filenos(self) -> list[int]:  # as UdpLinks: one socket here
        return [self.rx.fileno()]

    def close(self) -> None:
        self.rx.close()
        self.tx.close()


def readable(fd: int) -> bool:
    return bool(select.select([fd], [], [], 0.0)[0])


def test_the_ring_queue_wakeup_fd_is_readable_while_payloads_wait() -> None:
    queue = RingQueue(4)
    fd = queue.wakeup_fd()
    assert not readable(fd)
    queue.put("k", b"1")
    queue.put("k", b"2")  # one wake-up byte for both
    assert readable(fd)
    queue.clear_wakeup()
    assert not readable(fd)
    assert queue.get_nowait() == ("k", b"1") and queue.get_nowait() == ("k", b"2")
    queue.put("k", b"3")
    assert readable(fd)
    queue.close()


def test_input_wait_returns_for_a_frame_or_a_datagram_and_says_which(tmp_path) -> None:
    zenoh, udp = StubZenoh(), StubUdp()
    storage = WriterThread()
    inputs = InputWait(zenoh, udp, storage)  # type: ignore[arg-type]
    try:
        assert inputs.wait(0.0) is False  # nothing: back at the deadline
        zenoh.queue.put("sensors", b"frame")
        assert inputs.wait(5.0) is False  # a frame is waiting: at once
        assert zenoh.recv_nowait() == ("sensors", b"frame")
        udp.tx.sendto(b"datagram", udp.rx.getsockname())
        assert inputs.wait(5.0) is True  # the ground station spoke
        udp.rx.recv(64)
        assert inputs.wait(0.0) is False
        done: list[str] = []
        storage.submit(tmp_path / "params.json", b"{}", done.append)
        assert inputs.wait(5.0) is True  # a save finished: its acknowledgement is due
        storage.poll()
        assert done == [""] and inputs.wait(0.0) is False
    finally:
        storage.close()
        inputs.close()
        udp.close()
        zenoh.queue.close()


def test_sensor_frames_still_tick_when_input_is_served_early() -> None:
    gcs = GroundStation()
    servo: list[bytes] = []
    vehicle = Vehicle(VehicleOptions(), gcs.on_datagram, servo.append, recv_gcs=gcs.recv_all)
    from sitl_plant.hil import HilEncoder
    from sitl_plant.sensors import SensorSample

    encoder = HilEncoder(1)
    for k in range(3):
        sample = SensorSample(k * 20_000, (0.0, 0.0, 0.0), (0.3, 0.0, 0.36), None)
        vehicle.on_sensor_payload(encoder.sensors(sample))
        vehicle.service_gcs_input(k * 0.02)
    assert vehicle.frames.counters.ticks == 3 and len(servo) == 3


def test_hil_frames_of_another_system_are_counted_not_flown() -> None:
    # Issue 14 item 5: the firmware accepted HIL frames whatever their system id.
    bench = VehicleBench()
    other = VehicleBench()
    other.plant_tx.srcSystem = 2  # another vehicle's plant on the same key space
    before = bench.vehicle.frames.counters.ticks
    bench.vehicle.on_sensor_payload(other.payload(0, 5.0, 1.0, 0.0))
    assert bench.vehicle.frames.counters.ticks == before
    assert bench.vehicle.frames.counters.other_system == 2  # its HIL_GPS and HIL_SENSOR
    bench.vehicle.on_sensor_payload(bench.payload(0, 5.0, 1.0, 0.0))
    assert bench.vehicle.frames.counters.ticks == before + 1
