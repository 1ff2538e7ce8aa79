"""ABB EGM's wire format: protobuf messages built from the published field numbers.

The messages are built at import from a descriptor written here (package ``abb.egm``, protobuf
v2 syntax, the field numbers of ``shared/reference/robot-interfaces.md``); ABB's ``.proto`` file
is not used. Only the numbers and types reach the wire, so our names for enum values are free.

This module converts between datagrams and SI values and nothing else (the adapter owns the
socket and the session): joints are degrees on the wire and radians here. Every decoder treats
its input as hostile: size-limited, parsed, checked for the fields it needs, finite values and
the expected number of joints; anything else raises :class:`MalformedPacket`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.message import DecodeError

__all__ = ["MAX_DATAGRAM", "MalformedPacket", "EgmFeedback", "encode_sensor", "decode_sensor", "encode_robot", "decode_robot", "MCI_STATES"]

#: bytes; a longer datagram is refused before it is parsed (an EgmRobot of six joints is ~200 bytes).
MAX_DATAGRAM = 1400
#: EgmHeader.mtype of a correction (what a sensor sends) and of robot data.
CORRECTION, DATA = 3, 2
#: EgmMCIState.state numbers and their names.
MCI_STATES = {0: "undefined", 1: "error", 2: "stopped", 3: "running"}

_F = descriptor_pb2.FieldDescriptorProto
_OPTIONAL, _REQUIRED, _REPEATED = _F.LABEL_OPTIONAL, _F.LABEL_REQUIRED, _F.LABEL_REPEATED
_TYPES = {"double": _F.TYPE_DOUBLE, "uint32": _F.TYPE_UINT32, "uint64": _F.TYPE_UINT64, "bool": _F.TYPE_BOOL}

#: The fields of EgmPlanned and EgmFeedBack, which are alike.
_STATE = [
    ("joints", 1, _OPTIONAL, ".abb.egm.EgmJoints"),
    ("cartesian", 2, _OPTIONAL, ".abb.egm.EgmPose"),
    ("externalJoints", 3, _OPTIONAL, ".abb.egm.EgmJoints"),
    ("time", 4, _OPTIONAL, ".abb.egm.EgmClock"),
]
#: message -> fields (name, number, label, type); a type starting with "." is a message or enum.
_MESSAGES = {
    "EgmHeader": [("seqno", 1, _OPTIONAL, "uint32"), ("tm", 2, _OPTIONAL, "uint32"), ("mtype", 3, _OPTIONAL, ".abb.egm.EgmHeader.MessageType")],
    "EgmCartesian": [("x", 1, _REQUIRED, "double"), ("y", 2, _REQUIRED, "double"), ("z", 3, _REQUIRED, "double")],
    "EgmQuaternion": [("u0", 1, _REQUIRED, "double"), ("u1", 2, _REQUIRED, "double"), ("u2", 3, _REQUIRED, "double"), ("u3", 4, _REQUIRED, "double")],
    "EgmEuler": [("x", 1, _REQUIRED, "double"), ("y", 2, _REQUIRED, "double"), ("z", 3, _REQUIRED, "double")],
    "EgmClock": [("sec", 1, _REQUIRED, "uint64"), ("usec", 2, _REQUIRED, "uint64")],
    "EgmPose": [
        ("pos", 1, _OPTIONAL, ".abb.egm.EgmCartesian"),
        ("orient", 2, _OPTIONAL, ".abb.egm.EgmQuaternion"),
        ("euler", 3, _OPTIONAL, ".abb.egm.EgmEuler"),
    ],
    "EgmJoints": [("joints", 1, _REPEATED, "double")],
    "EgmCartesianSpeed": [("value", 1, _REPEATED, "double")],
    "EgmPlanned": _STATE,
    "EgmSpeedRef": [
        ("joints", 1, _OPTIONAL, ".abb.egm.EgmJoints"),
        ("cartesians", 2, _OPTIONAL, ".abb.egm.EgmCartesianSpeed"),
        ("externalJoints", 3, _OPTIONAL, ".abb.egm.EgmJoints"),
    ],
    "EgmFeedBack": _STATE,
    "EgmMotorState": [("state", 1, _REQUIRED, ".abb.egm.EgmMotorState.MotorStateType")],
    "EgmMCIState": [("state", 1, _REQUIRED, ".abb.egm.EgmMCIState.MCIStateType")],
    "EgmRapidCtrlExecState": [("state", 1, _REQUIRED, ".abb.egm.EgmRapidCtrlExecState.RapidCtrlExecStateType")],
    "EgmMeasuredForce": [("force", 1, _REPEATED, "double")],
    "EgmRobot": [
        ("header", 1, _OPTIONAL, ".abb.egm.EgmHeader"),
        ("feedBack", 2, _OPTIONAL, ".abb.egm.EgmFeedBack"),
        ("planned", 3, _OPTIONAL, ".abb.egm.EgmPlanned"),
        ("motorState", 4, _OPTIONAL, ".abb.egm.EgmMotorState"),
        ("mciState", 5, _OPTIONAL, ".abb.egm.EgmMCIState"),
        ("mciConvergenceMet", 6, _OPTIONAL, "bool"),
        ("rapidExecState", 8, _OPTIONAL, ".abb.egm.EgmRapidCtrlExecState"),
        ("measuredForce", 9, _OPTIONAL, ".abb.egm.EgmMeasuredForce"),
    ],
    "EgmSensor": [
        ("header", 1, _OPTIONAL, ".abb.egm.EgmHeader"),
        ("planned", 2, _OPTIONAL, ".abb.egm.EgmPlanned"),
        ("speedRef", 3, _OPTIONAL, ".abb.egm.EgmSpeedRef"),
    ],
}
#: enums nested in a message: message -> (enum name, values by number, prefix making them unique)
_ENUMS = {
    "EgmHeader": ("MessageType", ("UNDEFINED", "COMMAND", "DATA", "CORRECTION", "PATH_CORRECTION"), "MSGTYPE_"),
    "EgmMotorState": ("MotorStateType", ("UNDEFINED", "ON", "OFF"), "MOTORS_"),
    "EgmMCIState": ("MCIStateType", ("UNDEFINED", "ERROR", "STOPPED", "RUNNING"), "MCI_"),
    "EgmRapidCtrlExecState": ("RapidCtrlExecStateType", ("UNDEFINED", "STOPPED", "RUNNING"), "RAPID_"),
}


def _build() -> dict:
    """The message classes, from a FileDescriptorProto assembled from the tables above."""
    file = descriptor_pb2.FileDescriptorProto(name="pathlearn_egm.proto", package="abb.egm", syntax="proto2")
    for name, fields in _MESSAGES.items():
        message = file.message_type.add(name=name)
        if name in _ENUMS:
            enum_name, values, prefix = _ENUMS[name]
            enum = message.enum_type.add(name=enum_name)
            for number, value in enumerate(values):
                enum.value.add(name=prefix + value, number=number)
        for field_name, number, label, kind in fields:
            field = message.field.add(name=field_name, number=number, label=label)
            if kind.startswith("."):
                field.type = _F.TYPE_ENUM if kind.rsplit(".", 1)[1].endswith("Type") else _F.TYPE_MESSAGE
                field.type_name = kind
            else:
                field.type = _TYPES[kind]
    pool = descriptor_pool.DescriptorPool()
    pool.Add(file)
    return {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"abb.egm.{name}")) for name in _MESSAGES}


_CLASSES = _build()
EgmRobot, EgmSensor = _CLASSES["EgmRobot"], _CLASSES["EgmSensor"]


class MalformedPacket(ValueError):
    """A datagram that is not the expected EGM message (dropped and counted by the adapter)."""


@dataclass(frozen=True)
class EgmFeedback:
    """What one EgmRobot datagram says, in SI units.

    Attributes
    ----------
    seqno : int, the controller's sequence number
    tm_ms : int, its time stamp, ms
    joints : (n,) rad, ``feedBack.joints``
    planned : (n,) rad or None, ``planned.joints``
    mci_state : str, one of :data:`MCI_STATES` ("undefined" when absent)
    converged : bool, ``mciConvergenceMet``
    """

    seqno: int
    tm_ms: int
    joints: np.ndarray
    planned: np.ndarray | None
    mci_state: str
    converged: bool


def _parse(cls, data: bytes, what: str):
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise MalformedPacket(f"{what}: expected bytes, got {type(data).__name__}")
    if len(data) > MAX_DATAGRAM:
        raise MalformedPacket(f"{what}: {len(data)} bytes, more than the {MAX_DATAGRAM} an EGM message may have")
    message = cls()
    try:
        message.ParseFromString(bytes(data))
    except (DecodeError, RuntimeError, ValueError) as exc:
        raise MalformedPacket(f"{what}: not a protobuf {cls.DESCRIPTOR.name} ({exc})") from None
    return message


def _radians(joints, n_joints: int, what: str) -> np.ndarray:
    values = np.array(joints, dtype=np.float64)
    if values.shape != (n_joints,):
        raise MalformedPacket(f"{what}: expected {n_joints} joints, got {values.size}")
    if not np.isfinite(values).all():
        raise MalformedPacket(f"{what}: joint {int(np.argmin(np.isfinite(values)))} is not finite")
    return np.radians(values)


def encode_sensor(seqno: int, tm_ms: int, joints) -> bytes:
    """An EgmSensor correction: header (``seqno``, ``tm_ms``, mtype CORRECTION) and
    ``planned.joints`` = ``joints`` (n,) rad, written in degrees."""
    message = EgmSensor()
    message.header.seqno, message.header.tm, message.header.mtype = seqno, tm_ms, CORRECTION
    message.planned.joints.joints.extend(np.degrees(joints).tolist())
    return message.SerializeToString()


def decode_sensor(data: bytes, n_joints: int) -> tuple[int, np.ndarray]:
    """``(seqno, joints (n_joints,) rad)`` of an EgmSensor correction datagram (the simulated
    controller's side). Raises :class:`MalformedPacket`."""
    message = _parse(EgmSensor, data, "EgmSensor")
    if not message.HasField("header") or message.header.mtype != CORRECTION:
        raise MalformedPacket("EgmSensor: expected a header with mtype CORRECTION (3)")
    if not message.HasField("planned") or not message.planned.HasField("joints"):
        raise MalformedPacket("EgmSensor: expected planned.joints")
    return int(message.header.seqno), _radians(message.planned.joints.joints, n_joints, "EgmSensor planned.joints")


def encode_robot(seqno: int, tm_ms: int, joints, *, planned=None, mci_state: str = "running", converged: bool = True) -> bytes:
    """An EgmRobot datagram (what a controller sends): header (mtype DATA), ``feedBack.joints``
    = ``joints`` (n,) rad in degrees, optionally ``planned.joints``, the MCI state and the
    convergence flag."""
    states = {name: number for number, name in MCI_STATES.items()}
    if mci_state not in states:
        raise ValueError(f"mci_state: expected one of {sorted(states)}, got {mci_state!r}")
    message = EgmRobot()
    message.header.seqno, message.header.tm, message.header.mtype = seqno, tm_ms, DATA
    message.feedBack.joints.joints.extend(np.degrees(joints).tolist())
    if planned is not None:
        message.planned.joints.joints.extend(np.degrees(planned).tolist())
    message.mciState.state = states[mci_state]
    message.mciConvergenceMet = converged
    return message.SerializeToString()


def decode_robot(data: bytes, n_joints: int) -> EgmFeedback:
    """The :class:`EgmFeedback` of an EgmRobot datagram. Raises :class:`MalformedPacket`."""
    message = _parse(EgmRobot, data, "EgmRobot")
    if not message.HasField("header") or not message.header.HasField("seqno"):
        raise MalformedPacket("EgmRobot: expected a header with a seqno")
    if not message.HasField("feedBack") or not message.feedBack.HasField("joints"):
        raise MalformedPacket("EgmRobot: expected feedBack.joints")
    planned = None
    if message.HasField("planned") and message.planned.HasField("joints"):
        planned = _radians(message.planned.joints.joints, n_joints, "EgmRobot planned.joints")
    return EgmFeedback(
        seqno=int(message.header.seqno),
        tm_ms=int(message.header.tm),
        joints=_radians(message.feedBack.joints.joints, n_joints, "EgmRobot feedBack.joints"),
        planned=planned,
        mci_state=MCI_STATES.get(message.mciState.state, "undefined") if message.HasField("mciState") else "undefined",
        converged=bool(message.mciConvergenceMet),
    )
