from firmware_py.comms.codec import mavlink
from firmware_py.comms.streams import DEFAULT_INTERVALS_US, StreamRates

ATTITUDE = mavlink.MAVLINK_MSG_ID_ATTITUDE
HEARTBEAT = mavlink.MAVLINK_MSG_ID_HEARTBEAT


def test_defaults_cover_every_telemetry_stream_of_the_design() -> None:
    names = {mavlink.mavlink_map[msg_id].msgname for msg_id in DEFAULT_INTERVALS_US}
    assert names == {
        "HEARTBEAT",
        "SYS_STATUS",
        "ATTITUDE",
        "LOCAL_POSITION_NED",
        "GLOBAL_POSITION_INT",
        "SERVO_OUTPUT_RAW",
        "NAMED_VALUE_FLOAT",
        "MISSION_CURRENT",
        "ESTIMATOR_STATUS",
        "CURRENT_MODE",  # standard modes, 0.5 Hz as the spec has it
        "VFR_HUD",  # depth as ArduSub reports it (issue 25)
        "SCALED_PRESSURE2",  # the external pressure sensor, as ArduSub's Bar30
    }
    assert StreamRates().interval_s(HEARTBEAT) == 1.0


def test_due_paces_a_stream_on_the_callers_clock() -> None:
    rates = StreamRates()
    sent = [t / 100 for t in range(100) if rates.due(ATTITUDE, t / 100)]  # 1 s at 100 Hz
    assert len(sent) == 10  # 10 Hz
    assert rates.set(ATTITUDE, -1) == ""
    assert not rates.due(ATTITUDE, 5.0)
    assert not rates.due(12345, 5.0)  # not a stream


def test_a_clock_that_goes_back_sends_again_at_once() -> None:
    rates = StreamRates()
    assert rates.due(HEARTBEAT, 100.0)
    assert rates.due(HEARTBEAT, 3.0)  # plant restarted: resynchronise, do not go silent
    assert not rates.due(HEARTBEAT, 3.5)
