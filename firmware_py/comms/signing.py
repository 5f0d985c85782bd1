"""MAVLink 2 message signing on the ground-station link (https://mavlink.io/en/guide/message_signing.html).

With a key (``dolphin-fw --signing-key FILE``: a file of exactly 32 bytes) the firmware
accepts only messages signed with that key, counts the others, and signs everything it
sends. A signature is SHA-256(key ‖ packet ‖ link id ‖ timestamp) cut to 6 bytes; the
48-bit timestamp counts 10 µs since 2015-01-01 and must grow on every stream (link id,
system, component), which is what rejects a replayed packet.

``SigningParser`` is pymavlink's parser with one change to ``check_signature``: pymavlink
records a stream's timestamp *before* it checks the signature, so one forged packet with a
timestamp far in the future would make every later packet of the real ground station look
like a replay, and forged packets from made-up ids would grow its table without bound. Here
the signature is checked first, and the table keeps at most ``MAX_PEERS`` streams.
"""

from __future__ import annotations

import hashlib
import hmac
import struct
from pathlib import Path
from typing import Any

from firmware_py.comms.codec import MAX_PEERS, bounded_put, mavlink

KEY_LEN = 32
SIGNING_EPOCH_UNIX_S = 1_420_070_400  # 2015-01-01T00:00:00Z
NEW_STREAM_WINDOW = 6_000_000  # a new stream may start at most 60 s behind us [10 µs]
_TIMESTAMP = struct.Struct("<IH")


def load_key(path: Path) -> bytes:
    """The 32-byte secret key in ``path``; ValueError naming the problem otherwise."""
    data = Path(path).read_bytes()
    if len(data) != KEY_LEN:
        raise ValueError(
            f"{path}: a signing key file holds exactly {KEY_LEN} bytes, this one {len(data)} "
            "(create one with `dolphin-gcs keygen FILE`)"
        )
    return data


def timestamp_from_unix(unix_s: float) -> int:
    """The signing timestamp for a wall-clock time: 10 µs units since 2015-01-01."""
    return max(0, int((unix_s - SIGNING_EPOCH_UNIX_S) * 100_000))


class SigningParser(mavlink.MAVLink):  # type: ignore[misc]  # pymavlink is untyped
    """A pymavlink MAVLink 2 codec whose signature check resists forged timestamps."""

    def check_signature(self, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
        signing = self.signing
        key = signing.secret_key
        if key is None:
            return False
        expected = hashlib.sha256(bytes(key) + bytes(msgbuf[:-6])).digest()[:6]
        if not hmac.compare_digest(expected, bytes(msgbuf[-6:])):
            return False
        low, high = _TIMESTAMP.unpack(bytes(msgbuf[-12:-6]))
        timestamp = low + (high << 32)
        stream = (int(msgbuf[-13]), srcSystem, srcComponent)
        last = signing.stream_timestamps.get(stream)
        if last is not None and timestamp <= last:
            return False  # a replay, or a packet older than one already accepted
        if last is None and timestamp + NEW_STREAM_WINDOW < signing.timestamp:
            return False  # a new stream must not start in the past (replay of an old one)
        bounded_put(signing.stream_timestamps, stream, timestamp, MAX_PEERS)
        signing.timestamp = max(signing.timestamp, timestamp)
        return True


def enable_signing(mav: Any, key: bytes, timestamp: int, *, sign_outgoing: bool) -> None:
    """Require ``key`` on everything ``mav`` parses (no unsigned message is accepted) and,
    if ``sign_outgoing``, sign everything it packs, starting at ``timestamp``."""
    if len(key) != KEY_LEN:
        raise ValueError(f"a signing key has {KEY_LEN} bytes, got {len(key)}")
    mav.signing.secret_key = bytes(key)
    mav.signing.timestamp = timestamp
    mav.signing.link_id = 0
    mav.signing.sign_outgoing = sign_outgoing
    mav.signing.allow_unsigned_callback = None


def is_signature_rejection(msg: Any) -> bool:
    """True for pymavlink's BAD_DATA of a packet refused for its signature (unsigned,
    wrong key, replayed)."""
    return msg.get_type() == "BAD_DATA" and "signature" in str(getattr(msg, "reason", ""))
