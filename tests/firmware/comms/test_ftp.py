"""MAVLink FTP is refused at once (MAVProxy's parameter fetch tries it first and otherwise waits
about ten seconds for its FTP timeouts before falling back to PARAM_REQUEST_LIST)."""

from __future__ import annotations

import struct
from typing import Any

from firmware_py.comms.codec import mavlink
from firmware_py.comms.ftp import ERR_UNKNOWN_COMMAND, OP_ACK, OP_NAK, FtpRefuser
from firmware_py.comms.gcs import GcsEndpoint
from firmware_py.controller import Controller
from tests.firmware.comms.wire import GCS, VEHICLE, Wire

OP_TERMINATE_SESSION = 1
OP_OPEN_FILE_RO = 4


def ftp_request(
    opcode: int,
    seq: int = 0,
    session: int = 206,
    data: bytes = b"",
    target: tuple[int, int] = VEHICLE,
    network: int = 0,
) -> Any:
    """An FTP request as MAVProxy's ftp module builds it."""
    payload = struct.pack("<HBBBBBBI", seq, session, opcode, len(data), 0, 0, 0, 0) + data
    return mavlink.MAVLink_file_transfer_protocol_message(
        network, *target, list(payload.ljust(251, b"\0"))
    )


def header(msg: Any) -> tuple[int, ...]:
    """(seq, session, opcode, size, req_opcode, first data byte) of an FTP reply."""
    payload = bytes(msg.payload)
    seq, session, opcode, size, req_opcode, _, _, _ = struct.unpack_from("<HBBBBBBI", payload)
    return seq, session, opcode, size, req_opcode, payload[12]


class Endpoint:
    def __init__(self) -> None:
        self.wire = Wire()
        self.out: list[Any] = []
        self.endpoint = GcsEndpoint.create(Controller(), lambda m: self.out.append(m))

    def gcs(self, msg: Any) -> list[Any]:
        self.out.clear()
        self.endpoint.handle(self.wire.up(msg), 0.0)
        return [self.wire.down(m) for m in self.out]


def test_mavproxys_parameter_download_over_ftp_is_refused_at_once() -> None:
    e = Endpoint()
    name = b"@PARAM/param.pck?withdefaults=1"
    (nak,) = e.gcs(ftp_request(OP_OPEN_FILE_RO, seq=0, session=206, data=name))
    assert nak.get_type() == "FILE_TRANSFER_PROTOCOL"
    assert (nak.target_network, nak.target_system, nak.target_component) == (0, *GCS)
    assert header(nak) == (1, 206, OP_NAK, 1, OP_OPEN_FILE_RO, ERR_UNKNOWN_COMMAND)
    # MAVProxy then ends the session; that is refused alike (there is no session)
    (nak,) = e.gcs(ftp_request(OP_TERMINATE_SESSION, seq=1, session=206))
    assert header(nak) == (2, 206, OP_NAK, 1, OP_TERMINATE_SESSION, ERR_UNKNOWN_COMMAND)
    assert e.endpoint.ftp is not None and e.endpoint.ftp.counters.refused == 2
    assert e.endpoint.counters.unhandled == 0


def test_ftp_not_for_us_and_ftp_replies_get_no_answer() -> None:
    e = Endpoint()
    assert e.gcs(ftp_request(OP_OPEN_FILE_RO, target=(2, 1))) == []  # another vehicle
    assert e.gcs(ftp_request(OP_OPEN_FILE_RO, target=(1, 100))) == []  # a camera of ours
    assert e.gcs(ftp_request(OP_OPEN_FILE_RO, network=1)) == []  # another network
    assert e.gcs(ftp_request(OP_ACK)) == [] and e.gcs(ftp_request(OP_NAK)) == []  # no ping-pong
    assert e.gcs(ftp_request(OP_OPEN_FILE_RO, target=(0, 0)))[0].get_type() == (
        "FILE_TRANSFER_PROTOCOL"
    )  # broadcast: answered


def test_the_sequence_number_wraps() -> None:
    sent: list[Any] = []
    refuser = FtpRefuser(sent.append)
    wire = Wire()
    assert refuser.handle(wire.up(ftp_request(OP_OPEN_FILE_RO, seq=65535)), 0.0)
    assert header(wire.down(sent[0]))[0] == 0
    assert not refuser.handle(wire.up(mavlink.MAVLink_ping_message(0, 0, 0, 0)), 0.0)
