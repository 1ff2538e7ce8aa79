"""KUKA RSI's wire format: the XML datagrams of the controller (``<Rob>``) and the sensor (``<Sen>``).

This module converts between datagrams and SI values and nothing else (the adapter owns the
socket and the session): axis values are degrees on the wire and radians here. Datagrams from
the network are size-limited and parsed with ``defusedxml`` (never the standard library's
parser on network data); anything that is not the expected packet raises
:class:`MalformedPacket`.

Decimals written: axis values with :data:`DECIMALS` (6) decimals of a degree, 1.7e-8 rad,
far below any encoder's resolution; IPOC and Delay as integers.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.etree.ElementTree import ParseError

import numpy as np
from defusedxml import DefusedXmlException
from defusedxml.ElementTree import fromstring

__all__ = ["MAX_DATAGRAM", "DECIMALS", "MalformedPacket", "RsiState", "SenderFormat", "parse_rob", "format_rob", "parse_sen"]

#: bytes; a longer datagram is refused before it is parsed (a full ``<Rob>`` packet is ~600 bytes).
MAX_DATAGRAM = 4096
#: decimals of a degree written for axis values
DECIMALS = 6
_AXES = tuple(f"A{i}" for i in range(1, 7))


class MalformedPacket(ValueError):
    """A datagram that is not the expected RSI packet (dropped and counted by the adapter)."""


@dataclass(frozen=True)
class RsiState:
    """What one ``<Rob>`` datagram says, in SI units.

    Attributes
    ----------
    ipoc : int, the controller's time stamp (ms)
    actual : (6,) rad, ``AIPos``: the measured axis positions
    set_point : (6,) rad or None, ``ASPos``: the axis set points
    delay : int or None, ``Delay D``: late replies counted so far
    """

    ipoc: int
    actual: np.ndarray
    set_point: np.ndarray | None
    delay: int | None


def _root(data, tag: str):
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise MalformedPacket(f"{tag}: expected bytes, got {type(data).__name__}")
    if len(data) > MAX_DATAGRAM:
        raise MalformedPacket(f"{tag}: {len(data)} bytes, more than the {MAX_DATAGRAM} an RSI packet may have")
    try:
        root = fromstring(bytes(data), forbid_dtd=True)
    except DefusedXmlException as exc:
        raise MalformedPacket(f"{tag}: refused XML with a document type or entities ({type(exc).__name__})") from None
    except (ParseError, ValueError, UnicodeDecodeError) as exc:
        raise MalformedPacket(f"{tag}: not well-formed XML ({type(exc).__name__}: {exc})") from None
    if root.tag != tag:
        raise MalformedPacket(f"{tag}: expected a <{tag}> packet, got <{root.tag}>")
    return root


def _integer(root, path: str, tag: str, *, attribute: str | None = None) -> int | None:
    node = root.find(path)
    if node is None:
        return None
    text = node.get(attribute) if attribute else node.text
    try:
        value = int((text or "").strip())
    except ValueError:
        raise MalformedPacket(f"{tag}: <{path}> must hold an integer, got {text!r}") from None
    if value < 0:
        raise MalformedPacket(f"{tag}: <{path}> must be >= 0, got {value}")
    return value


def _axes(root, name: str, tag: str) -> np.ndarray | None:
    node = root.find(name)
    if node is None:
        return None
    try:
        values = np.array([float(node.attrib[a]) for a in _AXES])
    except KeyError as exc:
        raise MalformedPacket(f"{tag}: <{name}> lacks the attribute {exc}") from None
    except ValueError:
        raise MalformedPacket(f"{tag}: <{name}> holds a value that is not a number") from None
    if not np.isfinite(values).all():
        raise MalformedPacket(f"{tag}: <{name}> {_AXES[int(np.argmin(np.isfinite(values)))]} is not finite")
    return np.radians(values)


def parse_rob(data: bytes) -> RsiState:
    """The :class:`RsiState` of a controller's ``<Rob>`` datagram (``IPOC`` and ``AIPos`` required).

    Raises :class:`MalformedPacket`.
    """
    root = _root(data, "Rob")
    ipoc = _integer(root, "IPOC", "Rob")
    actual = _axes(root, "AIPos", "Rob")
    if ipoc is None or actual is None:
        raise MalformedPacket("Rob: expected <IPOC> and <AIPos>")
    return RsiState(ipoc=ipoc, actual=actual, set_point=_axes(root, "ASPos", "Rob"), delay=_integer(root, "Delay", "Rob", attribute="D"))


def _axis_attributes(name: str) -> str:
    return f"<{name} " + " ".join(f'{a}="%.{DECIMALS}f"' for a in _AXES) + "/>"


class SenderFormat:
    """The sensor's reply ``<Sen Type="..."><AK A1=".." .. A6=".."/><IPOC>n</IPOC></Sen>``, its
    template prepared once so that a reply costs one string formatting.

    Parameters
    ----------
    sensor_type : str, the ``Type`` configured in the controller's RSI context (e.g. "ImFree")
    """

    def __init__(self, sensor_type: str = "ImFree"):
        if not isinstance(sensor_type, str) or not sensor_type.isidentifier():
            raise ValueError(f"sensor_type: expected a name of letters, digits and underscores, got {sensor_type!r}")
        self.sensor_type = sensor_type
        self._template = f'<Sen Type="{sensor_type}">{_axis_attributes("AK")}<IPOC>%d</IPOC></Sen>'

    def format(self, ipoc: int, correction) -> bytes:
        """The reply to the packet of ``ipoc`` with the axis corrections ``correction`` (6,) rad (AK, degrees)."""
        return (self._template % (*np.degrees(correction).tolist(), ipoc)).encode()


def parse_sen(data: bytes, sensor_type: str) -> tuple[int, np.ndarray]:
    """``(ipoc, correction (6,) rad)`` of a sensor's ``<Sen>`` reply (the simulated controller's side).

    Raises :class:`MalformedPacket`, also for another ``Type`` than ``sensor_type``.
    """
    root = _root(data, "Sen")
    if root.get("Type") != sensor_type:
        raise MalformedPacket(f"Sen: Type {root.get('Type')!r} does not match the configured sensor type {sensor_type!r}")
    ipoc = _integer(root, "IPOC", "Sen")
    correction = _axes(root, "AK", "Sen")
    if ipoc is None or correction is None:
        raise MalformedPacket("Sen: expected <AK> and <IPOC>")
    return ipoc, correction


def format_rob(ipoc: int, actual, set_point, delay: int) -> bytes:
    """A controller's ``<Rob TYPE="KUKA">`` datagram with ``AIPos`` ``actual`` and ``ASPos``
    ``set_point`` (6,) rad (degrees on the wire), ``Delay`` and ``IPOC`` (the simulated controller's side)."""
    body = (_axis_attributes("AIPos") % tuple(np.degrees(actual))) + (_axis_attributes("ASPos") % tuple(np.degrees(set_point)))
    return f'<Rob TYPE="KUKA">{body}<Delay D="{int(delay)}"/><IPOC>{int(ipoc)}</IPOC></Rob>'.encode()
