"""pymavlink at the edge: the dialect, typing aliases and the few wire-level conversions.

pymavlink is untyped, so every message object is ``Any``; this module keeps that contained:
the helpers here return plain Python types.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from pymavlink.dialects.v20 import common as mavlink

from firmware_py.controller import Severity

__all__ = [
    "MavMessage",
    "Peer",
    "Say",
    "Send",
    "StatusTextSender",
    "addressed_to",
    "ascii_bytes",
    "bounded_put",
    "discard_partial",
    "float32",
    "float_bits_as_int32",
    "int32_as_float_bits",
    "mavlink",
    "new_mavlink",
    "peer_of",
    "statustext_messages",
    "text_field",
]

MavMessage = Any  # a pymavlink MAVLink_message
Send = Callable[[MavMessage], None]

STATUSTEXT_LEN = 50  # STATUSTEXT.text is char[50]
PARAM_ID_LEN = 16


@dataclass(frozen=True)
class Peer:
    """Who sent a message (the MAVLink header's system and component id)."""

    sysid: int
    compid: int


def peer_of(msg: MavMessage) -> Peer:
    return Peer(int(msg.get_srcSystem()), int(msg.get_srcComponent()))


K = TypeVar("K")
V = TypeVar("V")
MAX_PEERS = 32  # per-GCS memory is kept for this many peers at most (a flood cannot grow it)


def bounded_put(table: dict[K, V], key: K, value: V, limit: int = MAX_PEERS) -> None:
    """``table[key] = value``, forgetting the least recently written keys beyond ``limit``."""
    table.pop(key, None)
    table[key] = value
    while len(table) > limit:
        del table[next(iter(table))]


def new_mavlink(sysid: int, compid: int) -> Any:
    """A MAVLink 2 codec for the ``common`` dialect (no file: pack/parse only)."""
    return mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)


def discard_partial(mav: Any) -> int:
    """Forget the bytes of an unfinished packet left in ``mav``'s parse buffer; returns how
    many. Called after each datagram (UDP) or payload (Zenoh): a packet never spans two, so
    a truncated or garbled one must not swallow the start of the next, valid one."""
    left = len(mav.buf) - mav.buf_index
    if left:
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
    return int(left)


def addressed_to(msg: MavMessage, sysid: int, compid: int) -> bool:
    """True when the message's target is us or broadcast (0); messages without targets
    (HEARTBEAT, ...) are for everyone."""
    target_system = int(getattr(msg, "target_system", 0))
    target_component = int(getattr(msg, "target_component", 0))
    return target_system in (0, sysid) and target_component in (0, compid)


def text_field(raw: object) -> str:
    """A char[] field as str: pymavlink gives str (or bytes), NUL-terminated or not."""
    if isinstance(raw, bytes | bytearray):
        raw = bytes(raw).decode("ascii", errors="replace")
    return str(raw).split("\x00", 1)[0]


# The firmware's messages use the notation of its docs; a ground station's char[] fields
# are ASCII, so the usual symbols are spelled out rather than turned into '?'.
_ASCII_SPELLING = str.maketrans(
    {"→": "->", "≥": ">=", "≤": "<=", "×": "x", "°": " deg", "±": "+/-", "Δ": "delta",
     "β": "beta", "γ": "gamma", "χ": "chi", "ψ": "psi", "σ": "sigma", "µ": "u", "–": "-",
     "—": "-", "\u0302": ""}
)  # fmt: skip


def to_ascii(text: str) -> bytes:
    """``text`` for a MAVLink char[] field: symbols spelled out, anything else '?'."""
    return text.translate(_ASCII_SPELLING).encode("ascii", errors="replace")


def ascii_bytes(text: str, length: int) -> bytes:
    """Text for a char[length] field: ASCII (see ``to_ascii``), at most length bytes."""
    return to_ascii(text)[:length]


def pack(mav: Any, msg: MavMessage) -> bytes:
    """The wire bytes of ``msg`` from codec ``mav``, advancing the packet sequence number
    as ``MAVLink.send`` does (``pack`` alone leaves it at 0, and a GCS could not count
    lost packets)."""
    data = bytes(msg.pack(mav))
    mav.seq = (mav.seq + 1) % 256
    return data


def float32(value: float) -> float:
    """The value a float32 wire field will carry."""
    if not math.isfinite(value):
        return value
    try:
        return float(struct.unpack("<f", struct.pack("<f", value))[0])
    except OverflowError:
        return math.copysign(math.inf, value)


def int32_as_float_bits(value: int) -> float:
    """Bytewise encoding: the float whose 4 bytes are those of the int32 ``value``."""
    return float(struct.unpack("<f", struct.pack("<i", value))[0])


def float_bits_as_int32(value: float) -> int:
    """Inverse of ``int32_as_float_bits`` (the field's bytes read back as int32)."""
    return int(struct.unpack("<i", struct.pack("<f", value))[0])


def statustext_messages(severity: int, text: str, chunk_id: int) -> list[MavMessage]:
    """STATUSTEXT for ``text``: one message when it fits in 50 characters, else chunks that
    share ``chunk_id`` (1–65535) with chunk_seq 0, 1, … as the spec defines (the last chunk is
    NUL-terminated, or a final empty chunk is added when the text fills every chunk)."""
    data = to_ascii(text)
    if len(data) <= STATUSTEXT_LEN:
        return [mavlink.MAVLink_statustext_message(severity, data, 0, 0)]
    chunks = [data[i : i + STATUSTEXT_LEN] for i in range(0, len(data), STATUSTEXT_LEN)]
    if len(chunks[-1]) == STATUSTEXT_LEN:
        chunks.append(b"")
    return [
        mavlink.MAVLink_statustext_message(severity, chunk, chunk_id, seq)
        for seq, chunk in enumerate(chunks[:256])
    ]


class StatusTextSender:
    """A ``say(severity, text)`` that sends STATUSTEXT straight away through ``send``."""

    def __init__(self, send: Send) -> None:
        self._send = send
        self._next_id = 1

    def __call__(self, severity: int, text: str) -> None:
        messages = statustext_messages(int(severity), text, self._next_id)
        if len(messages) > 1:
            self._next_id = self._next_id % 65535 + 1
        for message in messages:
            self._send(message)


Say = Callable[[Severity, str], None]  # controller.say and StatusTextSender both fit
