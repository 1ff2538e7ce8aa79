"""RSI's XML datagrams: hand-written packets, round trips, and hostile input."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pathlearn.robots import rsi_wire as rsi

ROB = (
    b'<Rob TYPE="KUKA"><RIst X="445.0" Y="0.0" Z="900.0" A="180.0" B="0.0" C="180.0"/>'
    b'<RSol X="445.0" Y="0.0" Z="900.0" A="180.0" B="0.0" C="180.0"/>'
    b'<AIPos A1="0.0" A2="-90.0" A3="90.0" A4="0.0" A5="90.5" A6="-12.25"/>'
    b'<ASPos A1="0.1" A2="-90.0" A3="90.0" A4="0.0" A5="90.0" A6="0.0"/><Delay D="3"/><IPOC>123456</IPOC></Rob>'
)


def test_a_controller_packet_as_the_public_simulator_writes_it():
    state = rsi.parse_rob(ROB)
    assert state.ipoc == 123456 and state.delay == 3
    np.testing.assert_allclose(state.actual, np.radians([0.0, -90.0, 90.0, 0.0, 90.5, -12.25]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(state.set_point, np.radians([0.1, -90.0, 90.0, 0.0, 90.0, 0.0]), rtol=0, atol=1e-15)


def test_the_reply_echoes_ipoc_with_six_decimals_of_a_degree():
    reply = rsi.SenderFormat("ImFree").format(123456, np.radians([1.0, -2.5, 0.0, 0.0, 0.0, 1e-7]))
    assert reply == (b'<Sen Type="ImFree"><AK A1="1.000000" A2="-2.500000" A3="0.000000" A4="0.000000" A5="0.000000" A6="0.000000"/><IPOC>123456</IPOC></Sen>')


@settings(max_examples=50, deadline=None)
@given(ipoc=st.integers(0, 2**40), values=st.lists(st.floats(-3.2, 3.2), min_size=6, max_size=6), delay=st.integers(0, 100))
def test_round_trips_to_the_written_resolution(ipoc, values, delay):
    q = np.array(values)
    got_ipoc, got = rsi.parse_sen(rsi.SenderFormat("ImFree").format(ipoc, q), "ImFree")
    assert got_ipoc == ipoc
    np.testing.assert_allclose(got, q, rtol=0, atol=np.radians(0.5e-6) * 1.0001)
    state = rsi.parse_rob(rsi.format_rob(ipoc, q, q, delay))
    assert (state.ipoc, state.delay) == (ipoc, delay)
    np.testing.assert_allclose(state.actual, q, rtol=0, atol=np.radians(0.5e-6) * 1.0001)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"<Rob><IPOC>1</IPOC>", "not well-formed XML"),
        (b"<Sen/>", "expected a <Rob> packet, got <Sen>"),
        (b'<Rob TYPE="KUKA"><IPOC>1</IPOC></Rob>', "expected <IPOC> and <AIPos>"),
        (ROB.replace(b'A3="90.0" A4="0.0" A5="90.5"', b'A4="0.0" A5="90.5"', 1), "lacks the attribute 'A3'"),
        (ROB.replace(b'A1="0.0"', b'A1="nan"', 1), "AIPos> A1 is not finite"),
        (ROB.replace(b'A1="0.0"', b'A1="zero"', 1), "not a number"),
        (ROB.replace(b"123456", b"-5"), "must be >= 0"),
        (ROB.replace(b"123456", b"12x"), "must hold an integer"),
        (b"<Rob>" + b" " * rsi.MAX_DATAGRAM + b"</Rob>", "more than the 4096"),
        (b'<!DOCTYPE r [<!ENTITY a "aaaa">]><Rob>&a;</Rob>', "refused XML with a document type or entities"),  # entities: refused, never expanded
        ("<Rob/>", "expected bytes, got str"),
    ],
)
def test_malformed_controller_packets_are_refused(data, match):
    with pytest.raises(rsi.MalformedPacket, match=match):
        rsi.parse_rob(data)


def test_the_sensor_type_must_match():
    reply = rsi.SenderFormat("ImFree").format(1, np.zeros(6))
    with pytest.raises(rsi.MalformedPacket, match="Type 'ImFree' does not match the configured sensor type 'Other'"):
        rsi.parse_sen(reply, "Other")
    with pytest.raises(ValueError, match="sensor_type: expected a name"):
        rsi.SenderFormat('Im"Free')


@settings(max_examples=300, deadline=None)
@given(data=st.one_of(st.binary(max_size=400), st.builds(lambda i, b: ROB[:i] + b + ROB[i + len(b) :], st.integers(0, len(ROB)), st.binary(max_size=8))))
def test_random_and_mutated_datagrams_raise_only_malformed_packet(data):
    try:
        rsi.parse_rob(data)
    except rsi.MalformedPacket:
        pass
