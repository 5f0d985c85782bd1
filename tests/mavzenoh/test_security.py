"""Zenoh hardening on loopback (issue 7): access control limits a session's links to the
vehicle's key space; TLS links work with the right certificate authority and not without."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from mavzenoh import FrameLink, VehicleKeys, ZenohEndpoints
from mavzenoh.cli import add_zenoh_arguments, endpoints_from_args
from mavzenoh.config import TlsFiles, config_items, key_space_acl, tls_config
from tests.support import free_port, make_certificates, wait_for

V1, V2 = VehicleKeys(1), VehicleKeys(2)
ALLOWED, DENIED = V1.sensors, (V2.sensors, "elsewhere/sensors")


def deliveries(listen_extra: dict, connect_extra: dict, scheme: str = "tcp") -> list[str]:
    """Publish on an allowed and on denied keys from a connecting session; which keys reach
    the listening one (it subscribes to each key itself)."""
    port = free_port()
    endpoint = f"{scheme}/127.0.0.1:{port}"
    listen = ZenohEndpoints(listen=(endpoint,), extra=listen_extra)
    connect = ZenohEndpoints(connect=(endpoint,), extra=connect_extra)
    with (
        FrameLink(listen, [], [ALLOWED, *DENIED]) as plant,
        FrameLink(connect, [ALLOWED, *DENIED], []) as fw,
    ):
        # the first publication crosses once the subscription has propagated
        wait_for(
            lambda: plant.recv(0.01), 10.0, "the allowed key", poll=lambda: fw.send(ALLOWED, b"x")
        )
        for key in DENIED:
            fw.send(key, b"y")
        fw.send(ALLOWED, b"z")  # sent after the others: once it is here, they had their chance
        got = [wait_for(lambda: plant.recv(0.05), 5.0, "the last frame")]
        while (item := plant.recv(0.2)) is not None:
            got.append(item)
    return sorted({key for key, _ in got})


def test_without_access_control_every_key_crosses() -> None:
    assert deliveries({}, {}) == sorted([ALLOWED, *DENIED])


def test_access_control_lets_only_the_vehicles_key_space_through() -> None:
    acl = key_space_acl([V1.space])
    assert deliveries(acl, {}) == [ALLOWED]  # enforced by the receiving side
    assert deliveries({}, acl) == [ALLOWED]  # and by the sending side


def test_the_acl_config_denies_by_default_and_keeps_scouting_off() -> None:
    items = config_items(ZenohEndpoints(listen=("tcp/127.0.0.1:1",), extra=key_space_acl(["a/**"])))
    acl = items["access_control"]
    assert acl["enabled"] and acl["default_permission"] == "deny"
    assert acl["rules"][0]["key_exprs"] == ["a/**"]
    assert items["scouting/multicast/enabled"] is False


@pytest.fixture(scope="module")
def certificates(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    made = make_certificates(tmp_path_factory.mktemp("tls"))
    if made is None:
        pytest.skip("openssl is not installed")
    return made


def test_tls_links_carry_frames_with_the_right_authority(certificates: dict[str, Path]) -> None:
    c = certificates
    both = tls_config(TlsFiles(c["ca"], c["cert"], c["key"]))  # mutual TLS
    assert both["transport/link/tls"]["enable_mtls"] is True
    assert ALLOWED in deliveries(both, both, scheme="tls")


@pytest.mark.parametrize("peer", ["another authority", "no certificate"])
def test_tls_refuses_a_peer_it_cannot_verify(certificates: dict[str, Path], peer: str) -> None:
    c = certificates
    port = free_port()
    endpoint = f"tls/127.0.0.1:{port}"
    server = ZenohEndpoints(
        listen=(endpoint,), extra=tls_config(TlsFiles(c["ca"], c["cert"], c["key"]))
    )
    files = TlsFiles(c["other-ca"]) if peer == "another authority" else TlsFiles(c["ca"])
    stranger = ZenohEndpoints(connect=(endpoint,), extra=tls_config(files))
    with FrameLink(server, [], [ALLOWED]) as plant, FrameLink(stranger, [ALLOWED], []) as fw:
        for _ in range(15):  # ~1.5 s of attempts
            fw.send(ALLOWED, b"x")
            assert plant.recv(0.1) is None
        assert fw.peers() == 0


def cli_endpoints(*argv: str, role: str = "listen") -> ZenohEndpoints:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sysid", type=int, default=3)
    add_zenoh_arguments(parser, default_role="listen")
    return endpoints_from_args(parser.parse_args(argv), role)  # type: ignore[arg-type]


def test_the_command_line_options(tmp_path: Path) -> None:
    acl = cli_endpoints("--zenoh-acl").extra["access_control"]
    assert acl["rules"][0]["key_exprs"] == ["robodolphin/3/**"]
    pem = tmp_path / "x.pem"
    ep = cli_endpoints("--zenoh-tls-ca", str(pem), "--zenoh-tls-cert", str(pem),
                       "--zenoh-tls-key", str(pem))  # fmt: skip
    assert ep.listen == ("tls/127.0.0.1:7450",)
    assert ep.extra["transport/link/tls"]["root_ca_certificate"] == str(pem)
    with pytest.raises(ValueError, match="must be tls/"):
        cli_endpoints("--zenoh-tls-ca", str(pem), "--zenoh-connect", "tcp/127.0.0.1:1")
    with pytest.raises(ValueError, match="need --zenoh-tls-ca"):
        cli_endpoints("--zenoh-connect", "tls/127.0.0.1:1")
    with pytest.raises(ValueError, match="needs --zenoh-tls-cert"):
        cli_endpoints("--zenoh-tls-ca", str(pem))
