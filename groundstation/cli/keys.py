"""keygen: a MAVLink 2 signing key file for the vehicle and its ground stations."""

from __future__ import annotations

import argparse
from pathlib import Path

from groundstation.cli.common import EXIT_OK, Adder, UsageError
from groundstation.link import SIGNING_KEY_LEN, write_signing_key


def cmd_keygen(args: argparse.Namespace) -> int:
    """A new 32-byte signing key: random, or SHA-256 of a passphrase (what MAVProxy's
    ``signing key PASSPHRASE`` and ``signing setup PASSPHRASE`` derive, so that the same
    passphrase gives the same key there)."""
    import hashlib
    import os

    if args.passphrase is not None:
        key = hashlib.sha256(args.passphrase.encode("ascii")).digest()
    else:
        key = os.urandom(SIGNING_KEY_LEN)
    try:
        write_signing_key(args.file, key)
    except FileExistsError:
        raise UsageError(f"{args.file} exists; a key is never overwritten") from None
    except (OSError, UnicodeError) as exc:
        raise UsageError(str(exc)) from None
    print(f"signing key written to {args.file} (mode 0600)")
    print(f"vehicle: dolphin-fw --signing-key {args.file}; ground station: --signing-key")
    return EXIT_OK


def register(add: Adder, conn: argparse.ArgumentParser) -> None:
    """Add keygen to ``dolphin-gcs`` (``conn``: the connection options)."""
    p = add(
        "keygen",
        cmd_keygen,
        "Create a MAVLink 2 signing key file (32 bytes, mode 0600) for dolphin-fw "
        "--signing-key and the --signing-key of every vehicle command.",
    )
    p.add_argument("file", type=Path, metavar="FILE", help="the key file to create")
    p.add_argument(
        "--passphrase",
        metavar="TEXT",
        help="derive the key as SHA-256(TEXT), as MAVProxy's `signing key TEXT` does "
        "(default: 32 random bytes)",
    )
