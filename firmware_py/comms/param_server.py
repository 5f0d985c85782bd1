"""The MAVLink parameter protocol, vehicle side (https://mavlink.io/en/services/parameter.html).

* PARAM_REQUEST_LIST → every parameter as PARAM_VALUE, in table order, ``burst`` per ``poll``
  so the loop is never blocked (a new request restarts the stream).
* PARAM_REQUEST_READ → one PARAM_VALUE, by index when param_index ≥ 0, else by name.
* PARAM_SET → always answered with PARAM_VALUE: the new value, or the unchanged value and a
  STATUSTEXT with the reason when it is refused (NaN, infinite, out of range, not an integer,
  incoherent). An unknown name has no value to answer with: it gets the STATUSTEXT only.
  An accepted change is saved atomically (through ``storage``: in dolphin-fw a writer thread,
  so the loop does not wait on the disk) and acknowledged only once it is on disk; if the
  save fails the change is undone and the old value is answered.

Encoding of values in the float ``param_value`` field:
  FLOAT parameters travel as MAV_PARAM_TYPE_REAL32. INT parameters travel as
  MAV_PARAM_TYPE_INT32, **bytewise** — the four bytes of the int32 in the float field, the
  original MAVLink rule, what PX4 does and what MAVSDK expects from any autopilot that is not
  ArduPilot; AUTOPILOT_VERSION declares MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE.
  Incoming PARAM_SETs are decoded by their param_type: REAL32 is a plain float (MAVProxy's
  ``param set`` sends this); an integer type is read as C-cast when the float is integral
  (ArduPilot-style GCSs) and bytewise otherwise. For this table's integer ranges the two
  cannot be confused: every bytewise int32 between −2²² and 2²³ except 0 has a non-integral
  (denormal, or quiet NaN for negatives) float pattern, and 0 is the same in both. (Below
  −2²² the pattern is a signalling NaN, which any float32 → double conversion, pymavlink's
  included, turns quiet: such values cannot cross pymavlink bytewise at all.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from firmware_py.comms.codec import (
    PARAM_ID_LEN,
    MavMessage,
    Say,
    Send,
    addressed_to,
    ascii_bytes,
    float32,
    float_bits_as_int32,
    int32_as_float_bits,
    mavlink,
    text_field,
)
from firmware_py.params import ParamStore, ParamType, Value
from firmware_py.persist import ImmediateStorage, Storage
from firmware_py.tick_types import Severity

REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
INT32 = mavlink.MAV_PARAM_TYPE_INT32
_INT_TYPES = frozenset(
    {
        mavlink.MAV_PARAM_TYPE_UINT8,
        mavlink.MAV_PARAM_TYPE_INT8,
        mavlink.MAV_PARAM_TYPE_UINT16,
        mavlink.MAV_PARAM_TYPE_INT16,
        mavlink.MAV_PARAM_TYPE_UINT32,
        mavlink.MAV_PARAM_TYPE_INT32,
    }
)
DEFAULT_BURST = 10  # PARAM_VALUEs per poll while streaming the list


def encode_value(ptype: ParamType, value: Value) -> tuple[float, int]:
    """(param_value field, MAV_PARAM_TYPE) for a stored value."""
    if ptype is ParamType.INT:
        return int32_as_float_bits(int(value)), INT32
    return float32(float(value)), REAL32


def decode_set_value(raw: float, wire_type: int) -> float:
    """The number a PARAM_SET means (see the module docstring for the two integer forms).
    Returns NaN for a value that cannot be read (the store then refuses it with a reason)."""
    if wire_type not in _INT_TYPES:
        return raw  # REAL32 (or a type we do not have): the float itself
    if math.isfinite(raw) and raw == int(raw):
        return raw  # C-cast
    bits = float_bits_as_int32(raw)
    if wire_type in (mavlink.MAV_PARAM_TYPE_UINT8, mavlink.MAV_PARAM_TYPE_UINT16):
        return float(bits & (0xFF if wire_type == mavlink.MAV_PARAM_TYPE_UINT8 else 0xFFFF))
    if wire_type == mavlink.MAV_PARAM_TYPE_UINT32:
        return float(bits & 0xFFFFFFFF)
    if wire_type == mavlink.MAV_PARAM_TYPE_INT8:
        return float((bits & 0xFF) - (0x100 if bits & 0x80 else 0))
    if wire_type == mavlink.MAV_PARAM_TYPE_INT16:
        return float((bits & 0xFFFF) - (0x10000 if bits & 0x8000 else 0))
    return float(bits)


@dataclass
class ParamCounters:
    sets_accepted: int = 0
    sets_refused: int = 0
    reads: int = 0
    lists: int = 0
    save_failures: int = 0
    ignored: int = 0


class ParamServer:
    """Serves a ``ParamStore`` over MAVLink; saves accepted changes to ``path`` if given."""

    def __init__(
        self,
        store: ParamStore,
        *,
        send: Send,
        say: Say,
        path: Path | None = None,
        sysid: int = 1,
        compid: int = 1,
        burst: int = DEFAULT_BURST,
        storage: Storage | None = None,
    ) -> None:
        if burst < 1:
            raise ValueError(f"burst must be ≥ 1, got {burst}")
        self.store = store
        self._send = send
        self._say = say
        self.path = path
        self._storage = storage if storage is not None else ImmediateStorage()
        self.sysid, self.compid = sysid, compid
        self.burst = burst
        self._next_index: int | None = None  # streaming position, None when idle
        self.counters = ParamCounters()

    @property
    def streaming(self) -> bool:
        return self._next_index is not None

    def value_message(self, name: str) -> MavMessage:
        """PARAM_VALUE for ``name`` (a known parameter)."""
        value, wire_type = encode_value(self.store.definition(name).ptype, self.store[name])
        return mavlink.MAVLink_param_value_message(
            ascii_bytes(name, PARAM_ID_LEN),
            value,
            wire_type,
            len(self.store),
            self.store.index_of(name),
        )

    def handle(self, msg: MavMessage, now_s: float) -> bool:
        """Process one message; True if it belonged to the parameter protocol."""
        kind = msg.get_type()
        if kind not in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            return False
        if not addressed_to(msg, self.sysid, self.compid):
            self.counters.ignored += 1
        elif kind == "PARAM_REQUEST_LIST":
            self.counters.lists += 1
            self._next_index = 0
        elif kind == "PARAM_REQUEST_READ":
            self._on_read(msg)
        else:
            self._on_set(msg)
        return True

    def poll(self, now_s: float) -> None:
        """Send the next ``burst`` values of a list request in progress."""
        if self._next_index is None:
            return
        end = min(self._next_index + self.burst, len(self.store))
        for index in range(self._next_index, end):
            self._send(self.value_message(self.store.name_at(index)))
        self._next_index = end if end < len(self.store) else None

    def _on_read(self, msg: MavMessage) -> None:
        index = int(msg.param_index)
        name = text_field(msg.param_id)
        if index >= 0:
            if index >= len(self.store):
                self.counters.ignored += 1
                self._say(Severity.NOTICE, f"no parameter with index {index}")
                return
            name = self.store.name_at(index)
        elif name not in self.store:
            self.counters.ignored += 1
            self._say(Severity.NOTICE, f"unknown parameter {name!r}")
            return
        self.counters.reads += 1
        self._send(self.value_message(name))

    def _on_set(self, msg: MavMessage) -> None:
        name = text_field(msg.param_id)
        value = decode_set_value(float(msg.param_value), int(msg.param_type))
        old = self.store[name] if name in self.store else None  # noqa: SIM401 (not a dict)
        result = self.store.set(name, value)
        if not result.ok:
            self._refused(name, result.reason)
        elif old is not None and result.value != old and self.path is not None:
            new = result.value
            self._storage.submit(
                self.path, self.store.to_json(), lambda error: self._saved(name, old, new, error)
            )
        else:
            self.counters.sets_accepted += 1
            self._send(self.value_message(name))

    def _saved(self, name: str, old: float, new: float | None, error: str) -> None:
        """The write of a change has finished: acknowledge it (PARAM_VALUE), or undo it."""
        if error:
            self.counters.save_failures += 1
            if self.store[name] == new:  # not changed again since
                self.store.set(name, old)
            self._refused(name, f"{name}: not saved ({error}), kept {old}")
            return
        self.counters.sets_accepted += 1
        self._send(self.value_message(name))

    def _refused(self, name: str, reason: str) -> None:
        self.counters.sets_refused += 1
        if name in self.store:
            self._send(self.value_message(name))  # the unchanged value
        self._say(Severity.WARNING, f"PARAM_SET refused: {reason}")
