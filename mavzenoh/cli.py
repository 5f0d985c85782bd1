"""The Zenoh options both processes take, and the endpoints they mean.

The plant listens and the firmware connects by default, on ``DEFAULT_ENDPOINT``; either can
take explicit ``--zenoh-listen`` / ``--zenoh-connect`` endpoints, and ``--zenoh-mode client``
when they meet at a Zenoh router (several vehicles on one network).

Hardening (docs/reliability.md): ``--zenoh-acl`` lets only the vehicle's own
key space (``robodolphin/<sysid>/**``) through this process's Zenoh links;
``--zenoh-tls-ca CA.pem`` with ``--zenoh-tls-cert``/``--zenoh-tls-key`` runs the links over
TLS (the default endpoint becomes ``tls/127.0.0.1:7450``; ``tcp/`` endpoints are refused).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Literal

from mavzenoh.config import TlsFiles, ZenohEndpoints, key_space_acl, tls_config
from mavzenoh.keys import VehicleKeys

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7450"
DEFAULT_TLS_ENDPOINT = "tls/127.0.0.1:7450"
Role = Literal["listen", "connect"]


def add_zenoh_arguments(parser: argparse.ArgumentParser, default_role: Role) -> None:
    for role in ("listen", "connect"):
        default = f"; default {DEFAULT_ENDPOINT}" if role == default_role else ""
        parser.add_argument(
            f"--zenoh-{role}",
            action="append",
            metavar="ENDPOINT",
            help=f"Zenoh endpoint to {role} {'on' if role == 'listen' else 'to'} "
            f"(repeatable){default}",
        )
    parser.add_argument(
        "--zenoh-mode",
        choices=("peer", "client"),
        default="peer",
        help="client when connecting to a Zenoh router (several vehicles on one network)",
    )
    parser.add_argument(
        "--zenoh-acl",
        action="store_true",
        help="Zenoh access control: only this vehicle's keys (robodolphin/<sysid>/**) cross "
        "this process's links, everything else is denied",
    )
    parser.add_argument(
        "--zenoh-tls-ca",
        type=Path,
        metavar="PEM",
        help="run the Zenoh links over TLS, trusting this certificate authority",
    )
    parser.add_argument(
        "--zenoh-tls-cert", type=Path, metavar="PEM", help="TLS: our certificate (to listen)"
    )
    parser.add_argument("--zenoh-tls-key", type=Path, metavar="PEM", help="TLS: its private key")


def endpoints_from_args(
    args: argparse.Namespace, default_role: Role, allow_remote: bool = False
) -> ZenohEndpoints:
    """The endpoints given, or the default one in ``default_role`` when none is given, with
    the access control and TLS asked for. Raises ``ValueError`` for an endpoint off loopback
    unless ``allow_remote``, and for TLS options that do not fit the endpoints."""
    extra: dict[str, Any] = {}
    tls = None
    if args.zenoh_tls_ca is not None:
        tls = TlsFiles(args.zenoh_tls_ca, args.zenoh_tls_cert, args.zenoh_tls_key)
        extra.update(tls_config(tls))
    elif args.zenoh_tls_cert is not None or args.zenoh_tls_key is not None:
        raise ValueError("--zenoh-tls-cert/--zenoh-tls-key need --zenoh-tls-ca")
    if args.zenoh_acl:
        extra.update(key_space_acl([VehicleKeys(args.sysid).space]))
    default = DEFAULT_TLS_ENDPOINT if tls is not None else DEFAULT_ENDPOINT
    listen = tuple(args.zenoh_listen or ())
    connect = tuple(args.zenoh_connect or ())
    if not (listen or connect):
        listen, connect = ((default,), ()) if default_role == "listen" else ((), (default,))
    schemes = {endpoint.partition("/")[0] for endpoint in listen + connect}
    if tls is not None and schemes != {"tls"}:
        raise ValueError("with --zenoh-tls-ca every Zenoh endpoint must be tls/HOST:PORT")
    if tls is None and "tls" in schemes:
        raise ValueError("tls/ endpoints need --zenoh-tls-ca (and a certificate to listen)")
    if tls is not None and listen and tls.cert is None:
        raise ValueError("listening over TLS needs --zenoh-tls-cert and --zenoh-tls-key")
    return ZenohEndpoints(
        mode=args.zenoh_mode,
        listen=listen,
        connect=connect,
        allow_remote=allow_remote,
        extra=extra,
    )
