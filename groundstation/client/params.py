"""The parameter protocol: PARAM_REQUEST_READ / PARAM_SET (always answered by PARAM_VALUE)
/ PARAM_REQUEST_LIST with re-reads of the missing indices.

Integer parameters are decoded bytewise or C-cast as the vehicle declares in
AUTOPILOT_VERSION (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE / _C_CAST); without a
declaration, C-cast for ArduPilot and bytewise otherwise (MAVSDK's rule).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from groundstation.client.commands import CommandProtocol
from groundstation.client.core import UINT16_MAX, Progress, _text
from groundstation.client.errors import GcsError, ParamError, VehicleTimeout
from groundstation.link import MavMessage, mavlink

_INT_PARAM_TYPES = {
    mavlink.MAV_PARAM_TYPE_UINT8: (0xFF, False),
    mavlink.MAV_PARAM_TYPE_INT8: (0xFF, True),
    mavlink.MAV_PARAM_TYPE_UINT16: (0xFFFF, False),
    mavlink.MAV_PARAM_TYPE_INT16: (0xFFFF, True),
    mavlink.MAV_PARAM_TYPE_UINT32: (0xFFFFFFFF, False),
    mavlink.MAV_PARAM_TYPE_INT32: (0xFFFFFFFF, True),
}


@dataclass(frozen=True)
class ParamValue:
    name: str
    value: float | int  # decoded: int for integer types, float otherwise
    param_type: int  # MAV_PARAM_TYPE
    index: int  # position in the vehicle's table (65535 / -1: not given)
    count: int  # how many parameters the vehicle has

    @property
    def is_int(self) -> bool:
        return self.param_type in _INT_PARAM_TYPES


def _float_bits(value: float) -> int:
    return int(struct.unpack("<I", struct.pack("<f", value))[0])


def _bits_float(bits: int) -> float:
    return float(struct.unpack("<f", struct.pack("<I", bits & 0xFFFFFFFF))[0])


def _f32(value: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


def decode_param(raw: float, param_type: int, bytewise: bool) -> float | int:
    """The number a PARAM_VALUE's float field means."""
    spec = _INT_PARAM_TYPES.get(param_type)
    if spec is None:
        return float(raw)
    if not bytewise:
        return int(raw) if math.isfinite(raw) else 0
    mask, signed = spec
    bits = _float_bits(raw) & mask
    if signed and bits > mask >> 1:
        bits -= mask + 1
    return bits


def encode_param(value: float | int, param_type: int, bytewise: bool) -> float:
    """The float field that carries ``value`` for ``param_type``."""
    if param_type not in _INT_PARAM_TYPES:
        return float(value)
    return _bits_float(int(value)) if bytewise else float(int(value))


class ParamProtocol(CommandProtocol):
    """Read, set and list parameters (the module docstring); integer parameters decoded
    as the vehicle's capabilities say."""

    def param_bytewise(self) -> bool:
        """True when integer parameters travel bytewise (see the module docstring)."""
        if self._bytewise is None:
            caps = self.capabilities()
            if caps is not None and caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE:
                self._bytewise = True
            elif caps is not None and caps & mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST:
                self._bytewise = False
            else:
                hb = self.latest("HEARTBEAT")
                ardupilot = hb is not None and hb.autopilot == mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
                self._bytewise = not ardupilot
        return self._bytewise

    def _param_value(self, msg: MavMessage) -> ParamValue:
        name = _text(msg.param_id)
        ptype = int(msg.param_type)
        self._param_types[name] = ptype
        value = decode_param(float(msg.param_value), ptype, self.param_bytewise())
        return ParamValue(name, value, ptype, int(msg.param_index), int(msg.param_count))

    def _param_missing(self, name: str, t0: float) -> GcsError:
        if self._last_from_vehicle <= t0:
            return VehicleTimeout(f"parameter {name}: the vehicle does not answer")
        reason = self._texts_since(t0)
        return ParamError(
            f"parameter {name}: no value from the vehicle" + (f" ({reason})" if reason else ""),
            name,
        )

    def param_get(self, name: str, timeout_s: float = 1.0, retries: int = 2) -> ParamValue:
        """PARAM_REQUEST_READ by name. Raises ``ParamError`` when the vehicle is alive but
        sends no value (unknown name), ``VehicleTimeout`` when it is silent."""
        ts, tc = self._require_target()
        self.param_bytewise()
        t0 = self.clock()
        request = mavlink.MAVLink_param_request_read_message(ts, tc, name.encode(), -1)

        def named(m: MavMessage) -> bool:
            return _text(m.param_id) == name

        try:
            msg = self._ask(request, "PARAM_VALUE", f"parameter {name}", timeout_s, retries, named)
        except VehicleTimeout:
            raise self._param_missing(name, t0) from None
        return self._param_value(msg)

    def param_set(
        self, name: str, value: float, timeout_s: float = 1.0, retries: int = 2
    ) -> ParamValue:
        """PARAM_SET and the PARAM_VALUE that answers it. Raises ``ParamError`` when the
        vehicle keeps another value (with its STATUSTEXT reason) or has no such parameter."""
        ts, tc = self._require_target()
        ptype = self._param_types.get(name)
        if ptype is None:
            ptype = self.param_get(name, timeout_s, retries).param_type
        is_int = ptype in _INT_PARAM_TYPES
        if is_int and not (math.isfinite(value) and float(value).is_integer()):
            raise ParamError(f"{name} is an integer parameter, {value} is not an integer", name)
        bytewise = self.param_bytewise()
        raw = encode_param(int(value) if is_int else float(value), ptype, bytewise)
        t0 = self.clock()
        request = mavlink.MAVLink_param_set_message(ts, tc, name.encode(), raw, ptype)

        def named(m: MavMessage) -> bool:
            return _text(m.param_id) == name

        try:
            msg = self._ask(request, "PARAM_VALUE", f"setting {name}", timeout_s, retries, named)
        except VehicleTimeout:
            raise self._param_missing(name, t0) from None
        mark = self.statustext_count
        answer = self._param_value(msg)
        wanted: float | int = int(value) if is_int else _f32(float(value))
        if answer.value != wanted and not (
            isinstance(answer.value, float) and math.isnan(answer.value) and math.isnan(wanted)
        ):
            reason = self._reason_after(mark)
            raise ParamError(
                f"{name} = {value:g} refused, it stays {answer.value:g}"
                + (f": {reason}" if reason else ""),
                name,
                answer.value,
            )
        return answer

    def param_list(
        self, timeout_s: float = 1.5, retries: int = 3, progress: Progress | None = None
    ) -> list[ParamValue]:
        """Every parameter, in the vehicle's index order (PARAM_REQUEST_LIST, then
        PARAM_REQUEST_READ by index for the ones that got lost)."""
        ts, tc = self._require_target()
        self.param_bytewise()
        by_index: dict[int, ParamValue] = {}
        count: int | None = None
        self.send(mavlink.MAVLink_param_request_list_message(ts, tc))
        silent = 0
        while count is None or len(by_index) < count:
            msg = self.wait_message("PARAM_VALUE", timeout_s)
            if msg is not None:
                silent = 0
                pv = self._param_value(msg)
                count = pv.count
                if 0 <= pv.index < UINT16_MAX:
                    by_index[pv.index] = pv
                    if progress is not None:
                        progress(len(by_index), count)
                continue
            silent += 1
            if silent > retries:
                if count is None:
                    raise VehicleTimeout(f"parameter list: no answer after {retries + 1} tries")
                raise ParamError(f"parameter list incomplete: {len(by_index)}/{count}", "")
            if count is None:
                self.send(mavlink.MAVLink_param_request_list_message(ts, tc))
            else:
                for index in sorted(set(range(count)) - set(by_index)):
                    self.send(mavlink.MAVLink_param_request_read_message(ts, tc, b"", index))
        return [by_index[i] for i in sorted(by_index)]
