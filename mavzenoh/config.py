"""The project's one Zenoh configuration builder.

Zenoh's defaults are unsafe on our machines: peers scout by UDP multicast (224.0.0.224:7446)
and gossip, and a peer with no listen endpoint listens on ``tcp/[::]:0`` — every interface.
Every session the project opens is built here, with multicast and gossip scouting off and
explicit ``tcp/127.0.0.1:PORT`` endpoints (an empty listen list means "listen nowhere").
Endpoints off loopback are refused unless the user named them (``allow_remote=True``).

Two optional hardenings go in ``ZenohEndpoints.extra`` (``cli.py`` turns the command-line
options into them):

* ``key_space_acl(["robodolphin/1/**"])`` — Zenoh access control: only those key
  expressions pass this session's links, in both directions; every other publication,
  subscription or query is denied (``default_permission: deny``). A vehicle's processes
  then carry nothing but their own key space, whatever else shares the Zenoh network.
* ``tls_config(TlsFiles(ca, cert, key))`` — mutual TLS on ``tls/HOST:PORT`` endpoints:
  each side presents its certificate, which must chain to ``ca`` (the listener's must also
  name the host it is reached by); a peer without a certificate from that authority cannot
  connect at all.
"""

from __future__ import annotations

import ipaddress
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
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


# Every message kind Zenoh's access control knows (Zenoh 1.x): a key-space rule covers all.
ACL_MESSAGES = (
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "declare_queryable",
    "reply",
    "liveliness_token",
    "declare_liveliness_subscriber",
    "liveliness_query",
)


def key_space_acl(key_exprs: Sequence[str]) -> dict[str, Any]:
    """Extra configuration: allow ``key_exprs`` (e.g. ``robodolphin/1/**``) on every link of
    the session, both ways, and deny everything else. A subscription to a wider expression
    (``robodolphin/**``, ``**``) is denied too: it would match keys outside the space."""
    if not key_exprs:
        raise ValueError("an access-control key space needs at least one key expression")
    return {
        "access_control": {
            "enabled": True,
            "default_permission": "deny",
            "rules": [
                {
                    "id": "key-space",
                    "permission": "allow",
                    "flows": ["ingress", "egress"],
                    "messages": list(ACL_MESSAGES),
                    "key_exprs": list(key_exprs),
                }
            ],
            "subjects": [{"id": "every-peer"}],  # no attributes: matches every link
            "policies": [{"rules": ["key-space"], "subjects": ["every-peer"]}],
        }
    }


@dataclass(frozen=True)
class TlsFiles:
    """PEM files for Zenoh's TLS links."""

    ca: Path  # the certificate authority the peer's certificate must chain to
    cert: Path | None = None  # our certificate (signed by ``ca``)
    key: Path | None = None  # its private key

    def __post_init__(self) -> None:
        if (self.cert is None) != (self.key is None):
            raise ValueError("a TLS certificate needs its key, and a key its certificate")


def tls_config(tls: TlsFiles) -> dict[str, Any]:
    """Extra configuration for ``tls/`` endpoints (Zenoh's ``transport/link/tls``). With a
    certificate the link is mutual TLS (``enable_mtls``, both ways): only peers holding a
    certificate from ``ca`` connect. Without one, the session can only connect, and only
    to a listener that does not ask for one."""
    body: dict[str, Any] = {"root_ca_certificate": str(tls.ca)}
    if tls.cert is not None and tls.key is not None:
        body.update(
            listen_certificate=str(tls.cert),
            listen_private_key=str(tls.key),
            connect_certificate=str(tls.cert),
            connect_private_key=str(tls.key),
            enable_mtls=True,
        )
    return {"transport/link/tls": body}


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
