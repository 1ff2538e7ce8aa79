"""EGM's wire format against an independent, hand-written protobuf encoder of the field numbers."""

import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pathlearn.robots import egm_wire as egm


def _varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte, value = value & 0x7F, value >> 7
        out.append(byte | (0x80 if value else 0))
        if not value:
            return bytes(out)


def _field(number: int, wire_type: int, payload: bytes) -> bytes:
    return _varint(number << 3 | wire_type) + payload


def _message(number: int, body: bytes) -> bytes:
    return _field(number, 2, _varint(len(body)) + body)


def _doubles(number: int, values) -> bytes:  # proto2 repeated double: not packed, one field each
    return b"".join(_field(number, 1, struct.pack("<d", v)) for v in values)


def _header(seqno: int, tm: int, mtype: int) -> bytes:
    return _message(1, _field(1, 0, _varint(seqno)) + _field(2, 0, _varint(tm)) + _field(3, 0, _varint(mtype)))


def test_sensor_correction_has_the_published_field_numbers():
    joints = np.radians([10.0, -20.0, 30.5, 0.0, 90.0, -179.0])
    expected = _header(7, 1234, 3) + _message(2, _message(1, _doubles(1, np.degrees(joints))))
    assert egm.encode_sensor(7, 1234, joints) == expected


def test_robot_message_decodes_from_hand_written_bytes():
    feedback, planned = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], [0.5] * 6
    data = (
        _header(42, 9000, 2)
        + _message(2, _message(1, _doubles(1, feedback)))
        + _message(3, _message(1, _doubles(1, planned)))
        + _message(5, _field(1, 0, _varint(3)))  # mciState RUNNING
        + _field(6, 0, _varint(1))  # mciConvergenceMet
        + _message(7, b"\x08\x01")  # testSignals: a field we do not read, skipped
    )
    msg = egm.decode_robot(data, 6)
    assert (msg.seqno, msg.tm_ms, msg.mci_state, msg.converged) == (42, 9000, "running", True)
    np.testing.assert_allclose(msg.joints, np.radians(feedback), rtol=0, atol=1e-15)
    np.testing.assert_allclose(msg.planned, np.radians(planned), rtol=0, atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(seqno=st.integers(0, 2**32 - 1), tm=st.integers(0, 2**32 - 1), joints=st.lists(st.floats(-3.2, 3.2), min_size=6, max_size=6))
def test_round_trips(seqno, tm, joints):
    q = np.array(joints)
    got_seqno, got = egm.decode_sensor(egm.encode_sensor(seqno, tm, q), 6)
    assert got_seqno == seqno
    np.testing.assert_allclose(got, q, rtol=0, atol=1e-15)
    msg = egm.decode_robot(egm.encode_robot(seqno, tm, q, mci_state="stopped", converged=False), 6)
    assert (msg.seqno, msg.tm_ms, msg.planned, msg.mci_state, msg.converged) == (seqno, tm, None, "stopped", False)
    np.testing.assert_allclose(msg.joints, q, rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"\xff" * 10, "not a protobuf EgmRobot"),
        (b"x" * (egm.MAX_DATAGRAM + 1), "more than the 1400"),
        ("text", "expected bytes, got str"),
        (_header(1, 0, 2), "expected feedBack.joints"),
        (_message(2, _message(1, _doubles(1, [1.0] * 6))), "expected a header with a seqno"),
        (_header(1, 0, 2) + _message(2, _message(1, _doubles(1, [1.0] * 5))), "expected 6 joints, got 5"),
        (_header(1, 0, 2) + _message(2, _message(1, _doubles(1, [1.0, float("nan")] + [0.0] * 4))), "joint 1 is not finite"),
    ],
)
def test_malformed_robot_datagrams_are_refused(data, match):
    with pytest.raises(egm.MalformedPacket, match=match):
        egm.decode_robot(data, 6)


def test_a_sensor_message_must_be_a_correction():
    data = _header(1, 0, 2) + _message(2, _message(1, _doubles(1, [0.0] * 6)))
    with pytest.raises(egm.MalformedPacket, match="mtype CORRECTION"):
        egm.decode_sensor(data, 6)
    with pytest.raises(ValueError, match="mci_state: expected one of"):
        egm.encode_robot(1, 0, np.zeros(6), mci_state="dancing")


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=300))
def test_random_bytes_raise_only_malformed_packet(data):
    try:
        egm.decode_robot(data, 6)
    except egm.MalformedPacket:
        pass
