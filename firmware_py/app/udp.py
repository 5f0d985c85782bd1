"""The ground-station link: MAVLink over UDP, loopback unless the user names an address.

``udpout:HOST:PORT`` sends to HOST:PORT from an ephemeral port on the matching loopback
address and accepts replies there (the vehicle speaks first, as ArduPilot SITL's default
link does). ``udpin:HOST:PORT`` binds HOST:PORT and replies to the last sender whose
datagram held a valid packet (with signing: a verified one) — the caller says so with
``trust_last_sender`` after parsing, so that a stray or forged datagram cannot take the
telemetry and the replies away from the ground station. Never broadcast.
"""

from __future__ import annotations

import ipaddress
import socket
from collections.abc import Iterator
from dataclasses import dataclass

MAX_DATAGRAM = 65_535


@dataclass(frozen=True)
class UdpUrl:
    mode: str  # "udpout" or "udpin"
    host: str
    port: int

    @staticmethod
    def parse(url: str, allow_remote: bool = False) -> UdpUrl:
        mode, _, rest = url.partition(":")
        host, _, port = rest.rpartition(":")
        host = host.strip("[]")
        if mode not in ("udpout", "udpin") or not host or not port.isdigit():
            raise ValueError(f"{url!r}: expected udpout:HOST:PORT or udpin:HOST:PORT")
        if not 0 < int(port) < 65536:
            raise ValueError(f"{url!r}: port must be 1–65535")
        try:
            address = ipaddress.ip_address(host)
        except ValueError:
            raise ValueError(f"{url!r}: HOST must be an IP address") from None
        if address.is_multicast or str(address).endswith(".255") or address.is_unspecified:
            raise ValueError(f"{url!r}: broadcast, multicast and wildcard addresses are refused")
        if not (address.is_loopback or allow_remote):
            raise ValueError(f"{url!r}: not a loopback address (127.0.0.1 or ::1)")
        return UdpUrl(mode, host, int(port))


class UdpLink:
    def __init__(self, url: UdpUrl) -> None:
        family = socket.AF_INET6 if ":" in url.host else socket.AF_INET
        self.sock = socket.socket(family, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.url = url
        self._peer: tuple[str, int] | None
        self._last_sender: tuple[str, int] | None = None
        if url.mode == "udpin":
            self.sock.bind((url.host, url.port))
            self._peer = None
        else:
            self.sock.bind((url.host, 0))
            self._peer = (url.host, url.port)
        self.sent = self.received = self.send_errors = 0

    @property
    def local_port(self) -> int:
        return int(self.sock.getsockname()[1])

    def fileno(self) -> int:
        """The socket, for a loop that waits on it (readable: a datagram has arrived)."""
        return self.sock.fileno()

    def send(self, data: bytes) -> None:
        if self._peer is None:
            return  # udpin: nobody has spoken yet
        try:
            self.sock.sendto(data, self._peer)
            self.sent += 1
        except OSError:
            # e.g. ECONNREFUSED from an ICMP port-unreachable: no GCS yet; keep going.
            self.send_errors += 1

    def recv_all(self, limit: int = 256) -> Iterator[bytes]:
        """The datagrams waiting now, one at a time, without blocking: at most ``limit``
        reads, failed ones included (a socket that keeps failing cannot hold the loop).
        Between two, ``trust_last_sender`` refers to the one just yielded."""
        for _ in range(limit):
            try:
                data, sender = self.sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                self.send_errors += 1  # an ICMP error surfacing on a read
                continue
            self.received += 1
            self._last_sender = (sender[0], sender[1])
            yield data

    def trust_last_sender(self) -> None:
        """udpin: reply from now on to the sender of the datagram just received (call it
        once that datagram has proved valid)."""
        if self.url.mode == "udpin" and self._last_sender is not None:
            self._peer = self._last_sender

    def close(self) -> None:
        self.sock.close()
