import pytest

from mavzenoh import FrameLink, VehicleKeys, ZenohEndpoints
from mavzenoh.config import config_items, endpoint_host, is_loopback, tcp_endpoint
from tests.support import free_port, wait_for


def test_every_config_turns_scouting_off_and_names_its_endpoints() -> None:
    ep = ZenohEndpoints(listen=("tcp/127.0.0.1:7447",), connect=("tcp/[::1]:7448",))
    items = config_items(ep)
    assert items["scouting/multicast/enabled"] is False
    assert items["scouting/gossip/enabled"] is False
    assert items["listen/endpoints"] == ["tcp/127.0.0.1:7447"]
    assert items["connect/endpoints"] == ["tcp/[::1]:7448"]
    # a connecting-only session listens nowhere (Zenoh's default would be tcp/[::]:0)
    assert config_items(ZenohEndpoints(connect=("tcp/127.0.0.1:1",)))["listen/endpoints"] == []


def test_scouting_cannot_be_turned_back_on() -> None:
    ep = ZenohEndpoints(listen=("tcp/127.0.0.1:7447",), extra={"scouting/multicast/enabled": True})
    with pytest.raises(ValueError, match="may not"):
        config_items(ep)


@pytest.mark.parametrize(
    ("endpoint", "loopback"),
    [
        ("tcp/127.0.0.1:7447", True),
        ("tcp/[::1]:7447", True),
        ("tcp/localhost:7447", True),
        ("tcp/0.0.0.0:7447", False),
        ("tcp/[::]:0", False),
        ("tcp/192.168.1.2:7447", False),
    ],
)
def test_loopback_detection(endpoint: str, loopback: bool) -> None:
    assert is_loopback(endpoint) is loopback


def test_off_loopback_endpoints_need_an_explicit_allow() -> None:
    with pytest.raises(ValueError, match="not on loopback"):
        ZenohEndpoints(listen=("tcp/0.0.0.0:7447",))
    ZenohEndpoints(listen=("tcp/192.168.1.2:7447",), allow_remote=True)
    with pytest.raises(ValueError, match="expected"):
        endpoint_host("udp/127.0.0.1:7447")
    assert tcp_endpoint(7447, "::1") == "tcp/[::1]:7447"


def test_frames_cross_between_two_sessions_and_stay_in_their_namespace() -> None:
    port = free_port()
    a_keys, b_keys = VehicleKeys(1), VehicleKeys(2)
    listen = ZenohEndpoints(listen=(tcp_endpoint(port),))
    connect = ZenohEndpoints(connect=(tcp_endpoint(port),))
    with (
        FrameLink(listen, [a_keys.sensors, b_keys.sensors], []) as plant,
        FrameLink(connect, [], [a_keys.sensors]) as fw,
    ):
        # Publications before the subscription has propagated are lost; retry until one lands.
        wait_for(
            lambda: fw.recv(0.01),
            10.0,
            "the first frame",
            poll=lambda: plant.send(a_keys.sensors, b"hello"),
        )
        while fw.recv_nowait() is not None:
            pass
        plant.send(b_keys.sensors, b"for vehicle 2")
        plant.send(a_keys.sensors, b"for vehicle 1")
        key, payload = wait_for(lambda: fw.recv(0.05), 5.0, "vehicle 1's frame")
        assert (key, payload) == (a_keys.sensors, b"for vehicle 1")
        assert fw.recv(0.05) is None


def test_a_stalled_consumer_never_blocks_the_other_subscription() -> None:
    # Given one ring nobody drains, when far more payloads arrive than it holds,
    # then the payloads for the other key still get through and the overflow is counted.
    port = free_port()
    listen = ZenohEndpoints(listen=(tcp_endpoint(port),))
    connect = ZenohEndpoints(connect=(tcp_endpoint(port),))
    with (
        FrameLink(listen, ["t/flood", "t/ping"], []) as src,
        FrameLink(connect, [], ["t/flood"], capacity=8) as stalled,
        FrameLink(connect, [], ["t/ping"]) as live,
    ):
        wait_for(lambda: live.recv(0.01), 10.0, "ping link", poll=lambda: src.send("t/ping", b"p"))
        wait_for(
            lambda: stalled.queue.received,
            10.0,
            "flood link",
            poll=lambda: src.send("t/flood", b"f"),
        )
        for _ in range(5000):
            src.send("t/flood", b"x" * 64)
        src.send("t/ping", b"still here")
        wait_for(
            lambda: (item := live.recv(0.05)) is not None and item[1] == b"still here",
            10.0,
            "the ping behind the flood",
        )
        wait_for(lambda: stalled.queue.overflowed > 0, 10.0, "the ring to overflow")
        assert stalled.counters()["overflowed"] == stalled.overflowed == stalled.queue.overflowed
        assert len(stalled.queue) == 8
