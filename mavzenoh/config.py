"""The project's one Zenoh configuration builder.

Zenoh's defaults are unsafe on our machines: peers scout by UDP multicast (224.0.0.224:7446)
and gossip, and a peer with no listen endpoint listens on ``tcp/[::]:0`` — every interface.
Every session the project opens is built here, with multicast and gossip scouting off and
explicit ``tcp/127.0.0.1:PORT`` endpoints (an empty listen list means "listen nowhere").
Endpoints off loopback are refused unless the user named them (``allow_remote=True``).
"""

from __future__ import annotations

import ipaddress
import json
from dataclasses import dataclass, field
from typing import Any

LOOPBACK_HOSTS = ("127.0.0.1", "::1", "localhost")
_SCHEMES = ("tcp", "tls")


def tcp_endpoint(port: int, host: str = "127.0.0.1") -> str:
    """``tcp/127.0.0.1:PORT`` (IPv6 hosts are bracketed)."""
    if not 0 < port < 65536:
        raise ValueError(f"port must be 1–65535, got {port}")
    shown = f"[{host}]" if ":" in host else host
    return f"tcp/{shown}:{port}"


def endpoint_host(endpoint: str) -> str:
    """Host part of a Zenoh locator such as ``tcp/127.0.0.1:7447`` or ``tcp/[::1]:7447``."""
    scheme, sep, rest = endpoint.partition("/")
    if not sep or scheme not in _SCHEMES:
        raise ValueError(f"endpoint {endpoint!r}: expected tcp/HOST:PORT or tls/HOST:PORT")
    address = rest.split("?", 1)[0].split("#", 1)[0]
    if address.startswith("["):
        host, _, port = address[1:].partition("]:")
    else:
        host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"endpoint {endpoint!r}: expected HOST:PORT")
    return host


def is_loopback(endpoint: str) -> bool:
    host = endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass(frozen=True)
class ZenohEndpoints:
    """Where a session listens and what it connects to."""

    mode: str = "peer"  # "peer", "client" or "router"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    allow_remote: bool = False  # only when the user passed non-loopback endpoints explicitly
    extra: dict[str, Any] = field(default_factory=dict)  # further keys, e.g. TLS or ACL

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client", "router"):
            raise ValueError(f"Zenoh mode must be peer, client or router, got {self.mode!r}")
        if not (self.listen or self.connect):
            raise ValueError("a Zenoh session needs a listen or a connect endpoint")
        for endpoint in self.listen + self.connect:
            if not self.allow_remote and not is_loopback(endpoint):
                raise ValueError(
                    f"endpoint {endpoint!r} is not on loopback; pass it explicitly to allow it"
                )


def config_items(ep: ZenohEndpoints) -> dict[str, Any]:
    """The configuration as key → value, exactly as it is inserted (tests inspect this)."""
    items: dict[str, Any] = {
        "mode": ep.mode,
        "scouting/multicast/enabled": False,
        "scouting/gossip/enabled": False,
        "listen/endpoints": list(ep.listen),
        "connect/endpoints": list(ep.connect),
        # Reconnect quickly when the peer starts after us (the default backs off to 4 s).
        "connect/retry": {
            "period_init_ms": 100,
            "period_max_ms": 1000,
            "period_increase_factor": 1.5,
        },
    }
    for key in ("scouting/multicast/enabled", "scouting/gossip/enabled"):
        if ep.extra.get(key):
            raise ValueError(f"{key} may not be turned on")
    items.update(ep.extra)
    return items


def session_config(ep: ZenohEndpoints) -> Any:
    """A ``zenoh.Config`` for ``ep`` (imported lazily: tests of the builder need no Zenoh)."""
    import zenoh

    config = zenoh.Config()
    for key, value in config_items(ep).items():
        config.insert_json5(key, json.dumps(value))
    return config
