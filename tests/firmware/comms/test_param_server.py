"""The parameter protocol through real pymavlink bytes."""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from firmware_py.comms.codec import mavlink
from firmware_py.comms.param_server import ParamServer, decode_set_value, encode_value
from firmware_py.config import new_param_store
from firmware_py.params import ParamDef, ParamStore, ParamType
from firmware_py.persist import ImmediateStorage
from firmware_py.tick_types import Severity
from tests.firmware.comms.wire import VEHICLE, Wire

INT32, REAL32 = mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32


def bytewise(value: int) -> float:
    """What pymavlink's mavparm.mavset / MAVSDK put in param_value for an INT32."""
    return float(struct.unpack(">f", struct.pack(">i", value))[0])


def unbytewise(value: float) -> int:
    return int(struct.unpack(">i", struct.pack(">f", value))[0])


class Bench:
    def __init__(self, path: Path | None = None, burst: int = 10) -> None:
        self.wire = Wire()
        self.out: list[Any] = []
        self.said: list[tuple[Severity, str]] = []
        self.store: ParamStore = new_param_store()
        self.server = ParamServer(
            self.store,
            send=lambda m: self.out.append(self.wire.down(m)),
            say=lambda sev, text: self.said.append((sev, text)),
            path=path,
            burst=burst,
        )

    def gcs(self, msg: Any) -> list[Any]:
        self.out.clear()
        assert self.server.handle(self.wire.up(msg), 0.0)
        return list(self.out)

    def set(self, name: str, value: float, ptype: int) -> list[Any]:
        return self.gcs(mavlink.MAVLink_param_set_message(*VEHICLE, name.encode(), value, ptype))


def decoded(msg: Any) -> float:
    return float(unbytewise(msg.param_value)) if msg.param_type == INT32 else msg.param_value


def test_request_list_streams_every_parameter_paced_by_poll() -> None:
    bench = Bench(burst=7)
    assert bench.gcs(mavlink.MAVLink_param_request_list_message(*VEHICLE)) == []
    received: list[Any] = []
    polls = 0
    while bench.server.streaming:
        bench.out.clear()
        bench.server.poll(polls * 0.02)
        assert len(bench.out) <= 7
        received += bench.out
        polls += 1
    n = len(bench.store)
    assert polls == math.ceil(n / 7)
    assert [m.param_index for m in received] == list(range(n))
    assert {m.param_count for m in received} == {n}
    for m in received:
        definition = bench.store.definition(m.param_id)
        expected_type = INT32 if definition.ptype is ParamType.INT else REAL32
        assert m.param_type == expected_type
        assert decoded(m) == pytest.approx(bench.store[m.param_id], rel=1e-6)


def test_read_by_name_and_by_index() -> None:
    bench = Bench()
    by_name = bench.gcs(mavlink.MAVLink_param_request_read_message(*VEHICLE, b"SCHED_LOOP_HZ", -1))
    (value,) = by_name
    assert (value.param_id, value.param_type, unbytewise(value.param_value)) == (
        "SCHED_LOOP_HZ",
        INT32,
        50,
    )
    index = bench.store.index_of("CPG_FREQ")
    (by_index,) = bench.gcs(mavlink.MAVLink_param_request_read_message(*VEHICLE, b"", index))
    assert by_index.param_id == "CPG_FREQ" and by_index.param_value == pytest.approx(0.6)


def test_a_sixteen_character_name_has_no_terminator_on_the_wire() -> None:
    name = "ABCDEFGHIJKLMNOP"
    store = ParamStore((ParamDef(name, ParamType.FLOAT, 1.0, "m", 0.0, 2.0, "sixteen"),))
    server = ParamServer(store, send=lambda m: None, say=lambda s, t: None)
    assert Wire().down(server.value_message(name)).param_id == name


def test_unknown_reads_are_answered_with_a_statustext_only() -> None:
    bench = Bench()
    assert bench.gcs(mavlink.MAVLink_param_request_read_message(*VEHICLE, b"NOPE", -1)) == []
    assert bench.gcs(mavlink.MAVLink_param_request_read_message(*VEHICLE, b"", 9999)) == []
    assert len(bench.said) == 2


@pytest.mark.parametrize(
    ("value", "ptype", "who"),
    [
        (bytewise(100), INT32, "MAVSDK / pymavlink mavset: bytewise"),
        (100.0, INT32, "ArduPilot-style GCS: C-cast"),
        (100.0, REAL32, "MAVProxy param set: a plain float"),
    ],
)
def test_int_parameters_accept_every_encoding(value: float, ptype: int, who: str) -> None:
    bench = Bench()
    (reply,) = bench.set("SCHED_LOOP_HZ", value, ptype)
    assert bench.store["SCHED_LOOP_HZ"] == 100, who
    assert (reply.param_type, unbytewise(reply.param_value)) == (INT32, 100)


def test_negative_ints_bytewise_and_cast() -> None:
    bench = Bench()
    bench.set("HOME_LAT_DEG", bytewise(-35), INT32)
    assert bench.store["HOME_LAT_DEG"] == -35
    bench.set("HOME_LAT_DEG", -36.0, INT32)
    assert bench.store["HOME_LAT_DEG"] == -36


@settings(derandomize=True)
@given(st.integers(-(2**22), 2**23), st.sampled_from(["bytewise", "cast"]))
def test_int32_decoding_is_unambiguous_in_our_ranges(value: int, how: str) -> None:
    # Below −2²² a bytewise int32 is a signalling NaN, which Python's float32 → double
    # conversion (pymavlink's too) quiets: such values cannot cross pymavlink at all.
    raw = bytewise(value) if how == "bytewise" else float(value)
    assert decode_set_value(raw, INT32) == value


def test_encode_value_round_trips() -> None:
    assert unbytewise(encode_value(ParamType.INT, -7)[0]) == -7
    assert encode_value(ParamType.FLOAT, 0.1) == (pytest.approx(0.1), REAL32)


@pytest.mark.parametrize(
    ("name", "value", "ptype", "reason"),
    [
        ("LOS_GAMMA", math.nan, REAL32, "finite"),
        ("LOS_GAMMA", math.inf, REAL32, "finite"),
        ("LOS_GAMMA", -math.inf, REAL32, "finite"),
        ("LOS_DELTA_L", 1e30, REAL32, "outside"),
        ("SCHED_LOOP_HZ", 50.5, REAL32, "integer"),
        ("SCHED_LOOP_HZ", bytewise(5000), INT32, "outside"),
        ("SRV1_MIN", 1600.0, REAL32, "min < trim < max"),
    ],
)
def test_refused_sets_answer_the_unchanged_value_and_a_statustext(
    name: str, value: float, ptype: int, reason: str, tmp_path: Path
) -> None:
    path = tmp_path / "params.json"
    bench = Bench(path)
    before = bench.store.values()
    (reply,) = bench.set(name, value, ptype)
    assert reply.param_id == name
    assert decoded(reply) == pytest.approx(before[name])
    assert bench.store.values() == before
    severity, text = bench.said[-1]
    assert severity == Severity.WARNING and reason in text
    assert not path.exists()  # nothing was saved


def test_unknown_name_gets_a_statustext_and_no_value() -> None:
    bench = Bench()
    assert bench.set("NO_SUCH_PARAM", 1.0, REAL32) == []
    assert "unknown" in bench.said[-1][1]


def test_accepted_set_is_saved_before_it_is_acknowledged(tmp_path: Path) -> None:
    path = tmp_path / "params.json"
    bench = Bench(path)
    (reply,) = bench.set("LOS_DELTA_L", 2.0, REAL32)
    assert reply.param_value == 2.0
    assert json.loads(path.read_bytes())["params"]["LOS_DELTA_L"] == 2.0
    reloaded = new_param_store()
    reloaded.load(path)
    assert reloaded["LOS_DELTA_L"] == 2.0


def test_a_failed_save_undoes_the_change(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    bench = Bench(tmp_path / "params.json")

    def disk_full(path: Path, data: bytes) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(bench.server, "_storage", ImmediateStorage(disk_full))
    (reply,) = bench.set("LOS_DELTA_L", 2.0, REAL32)
    assert reply.param_value == pytest.approx(1.75)
    assert bench.store["LOS_DELTA_L"] == 1.75
    assert "not saved" in bench.said[-1][1]


def test_messages_for_someone_else_are_ignored() -> None:
    bench = Bench()
    for target in ((2, 1), (1, 5)):
        msg = mavlink.MAVLink_param_set_message(*target, b"LOS_DELTA_L", 2.0, REAL32)
        assert bench.gcs(msg) == []
    assert bench.store["LOS_DELTA_L"] == 1.75
