"""MAVLink FTP (https://mavlink.io/en/services/ftp.html): refused, quickly and explicitly.

The vehicle has no file server and does not claim ``MAV_PROTOCOL_CAPABILITY_FTP``, but some
ground stations try FTP regardless: MAVProxy's ``param`` module first asks for
``@PARAM/param.pck`` over FTP and only falls back to PARAM_REQUEST_LIST once the FTP request
has failed. Left unanswered, that is about ten seconds of retries after every connect, during
which ``param set`` says "Unable to find parameter". So every FTP request addressed to us is
answered with a NAK (``ERR_UnknownCommand``: we implement no FTP opcode), which the client
takes as a failed transfer at once.

Payload layout (the FTP header): seq uint16, session uint8, opcode uint8, size uint8,
req_opcode uint8, burst_complete uint8, padding uint8, offset uint32, then data. A reply
carries seq + 1, the same session, opcode ACK/NAK, req_opcode = the request's opcode, and for
a NAK size 1 with the error code as the only data byte.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from firmware_py.comms.codec import MavMessage, Send, addressed_to, mavlink, peer_of

HEADER = struct.Struct("<HBBBBBBI")
PAYLOAD_LEN = 251
OP_ACK = 128
OP_NAK = 129
ERR_UNKNOWN_COMMAND = 7


@dataclass
class FtpCounters:
    refused: int = 0
    ignored: int = 0  # not for us, or not a request (an ACK/NAK, a runt payload)


class FtpRefuser:
    """Answers every MAVLink FTP request addressed to us with NAK ERR_UnknownCommand."""

    def __init__(self, send: Send, sysid: int = 1, compid: int = 1) -> None:
        self._send = send
        self.sysid, self.compid = sysid, compid
        self.counters = FtpCounters()

    def handle(self, msg: MavMessage, now_s: float) -> bool:
        """True if ``msg`` was FILE_TRANSFER_PROTOCOL (answered or deliberately ignored)."""
        if msg.get_type() != "FILE_TRANSFER_PROTOCOL":
            return False
        payload = bytes(msg.payload)
        if (
            int(msg.target_network) != 0
            or not addressed_to(msg, self.sysid, self.compid)
            or len(payload) < HEADER.size
        ):
            self.counters.ignored += 1
            return True
        seq, session, opcode, *_ = HEADER.unpack_from(payload)
        if opcode in (OP_ACK, OP_NAK):
            self.counters.ignored += 1  # a reply, never answered (no NAK ping-pong)
            return True
        self.counters.refused += 1
        self._send(nak_message(peer_of(msg).sysid, peer_of(msg).compid, seq, session, opcode))
        return True


def nak_message(
    target_system: int,
    target_component: int,
    request_seq: int,
    session: int,
    req_opcode: int,
    error: int = ERR_UNKNOWN_COMMAND,
) -> MavMessage:
    """The FILE_TRANSFER_PROTOCOL NAK answering request ``request_seq`` of ``session``."""
    header = HEADER.pack((request_seq + 1) % 65536, session, OP_NAK, 1, req_opcode, 0, 0, 0)
    payload = header + bytes([error])
    return mavlink.MAVLink_file_transfer_protocol_message(
        0, target_system, target_component, list(payload.ljust(PAYLOAD_LEN, b"\0"))
    )
