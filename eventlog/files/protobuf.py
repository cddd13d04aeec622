"""Foxglove's well-known types as protobuf: our Structs to ``foxglove-sdk`` messages and back, in one place.

Encoding goes through the SDK's own messages (``encode()``); decoding parses the bytes with ``protobuf``
from the SDK's descriptor (``get_schema()``), as mcap-protobuf-support does. The header's stamp travels
in the Foxglove ``timestamp``, its frame in ``frame_id`` (a transform's is its parent frame); its ``seq``
is not in the payload but beside it (the MCAP message sequence, a zenoh attachment) and is given back to
``decode``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import foxglove.messages as fg
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.message import DecodeError, Message

from schemas import CameraCalibration, Event, FrameTransform, Header, Pose, PoseInFrame, Quaternion, RawImage, Vector3

ENCODING = "protobuf"
"""The MCAP message and schema encoding, and zenoh's ``application/protobuf``."""
NS = 1_000_000_000
MAX_SEQ = 2**32 - 1
"""The MCAP message sequence is 32-bit: the seq of a protobuf event, kept nowhere else, must fit it."""


@dataclass(frozen=True)
class _Conversion:
    sdk: Any
    """The foxglove-sdk schema class."""
    to_sdk: Callable[[Any], Any]
    from_message: Callable[[Any, Header], Event]


def _stamp(event: Event) -> fg.Timestamp:
    return fg.Timestamp(sec=event.header.stamp_ns // NS, nsec=event.header.stamp_ns % NS)


def _vector3(v: Vector3) -> fg.Vector3:
    return fg.Vector3(x=v.x, y=v.y, z=v.z)


def _quaternion(q: Quaternion) -> fg.Quaternion:
    return fg.Quaternion(x=q.x, y=q.y, z=q.z, w=q.w)


def _pose(p: Pose) -> fg.Pose:
    return fg.Pose(position=_vector3(p.position), orientation=_quaternion(p.orientation))


def _from_vector3(v: Any) -> Vector3:
    return Vector3(v.x, v.y, v.z)


def _from_quaternion(q: Any) -> Quaternion:
    return Quaternion(q.x, q.y, q.z, q.w)


def _from_pose(p: Any) -> Pose:
    return Pose(position=_from_vector3(p.position), orientation=_from_quaternion(p.orientation))


_CONVERSIONS: dict[str, _Conversion] = {
    RawImage.__schema__: _Conversion(
        fg.RawImage,
        lambda e: fg.RawImage(timestamp=_stamp(e), frame_id=e.header.frame_id, width=e.width, height=e.height,
                              encoding=e.encoding, step=e.step, data=e.data),
        lambda m, h: RawImage(header=h, width=m.width, height=m.height, encoding=m.encoding, step=m.step,
                              data=m.data)),
    CameraCalibration.__schema__: _Conversion(
        fg.CameraCalibration,
        lambda e: fg.CameraCalibration(timestamp=_stamp(e), frame_id=e.header.frame_id, width=e.width,
                                       height=e.height, distortion_model=e.distortion_model, D=e.D, K=e.K, R=e.R,
                                       P=e.P),
        lambda m, h: CameraCalibration(header=h, width=m.width, height=m.height, distortion_model=m.distortion_model,
                                       D=list(m.D), K=list(m.K), R=list(m.R), P=list(m.P))),
    FrameTransform.__schema__: _Conversion(
        fg.FrameTransform,
        lambda e: fg.FrameTransform(timestamp=_stamp(e), parent_frame_id=e.parent_frame_id,
                                    child_frame_id=e.child_frame_id, translation=_vector3(e.translation),
                                    rotation=_quaternion(e.rotation)),
        lambda m, h: FrameTransform(header=h, parent_frame_id=m.parent_frame_id, child_frame_id=m.child_frame_id,
                                    translation=_from_vector3(m.translation), rotation=_from_quaternion(m.rotation))),
    PoseInFrame.__schema__: _Conversion(
        fg.PoseInFrame,
        lambda e: fg.PoseInFrame(timestamp=_stamp(e), frame_id=e.header.frame_id, pose=_pose(e.pose)),
        lambda m, h: PoseInFrame(header=h, pose=_from_pose(m.pose))),
}

SCHEMAS = frozenset(_CONVERSIONS)
"""The schema names that travel as protobuf; every other event stays JSON."""


@cache
def schema_data(schema: str) -> bytes:
    """The serialized ``FileDescriptorSet`` of a Foxglove schema, as the SDK gives it."""
    return _CONVERSIONS[schema].sdk.get_schema().data


@cache
def _message_class(schema: str) -> type[Message]:
    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(schema_data(schema)).file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema))


def encode(event: Event) -> bytes:
    """The protobuf bytes of an event of a Foxglove schema.

    Raises ``ValueError`` when a field does not fit its protobuf type (a negative width, a stamp
    past 2106).
    """
    try:
        return _CONVERSIONS[type(event).__schema__].to_sdk(event).encode()
    except (OverflowError, TypeError) as e:
        raise ValueError(f"{type(event).__schema__} does not fit its protobuf schema: {e}") from None


def decode(schema: str, data: bytes, seq: int) -> Event:
    """The Struct of protobuf ``data``, with ``seq`` (carried beside the payload) in its header.

    Raises ``ValueError`` when the bytes do not parse as the schema or the timestamp is malformed.
    """
    message, header = _parse(schema, data, seq)
    return _CONVERSIONS[schema].from_message(message, header)


def decode_header(schema: str, data: bytes, seq: int) -> Header:
    """The header of protobuf ``data``, the whole message parsed (so checked as ``decode`` checks it) but no other
    field read: an image's data is not copied out. Raises ``ValueError`` as ``decode`` does."""
    return _parse(schema, data, seq)[1]


def _parse(schema: str, data: bytes, seq: int) -> tuple[Message, Header]:
    """The parsed message of ``data`` (its fields still protobuf's) and its header."""
    try:
        message = _message_class(schema).FromString(data)
    except DecodeError as e:
        raise ValueError(f"not a {schema} protobuf message: {e}") from None
    stamp = message.timestamp
    if stamp.seconds < 0 or not 0 <= stamp.nanos < NS:
        raise ValueError(f"timestamp out of range ({stamp.seconds} s, {stamp.nanos} ns)")
    frame = message.parent_frame_id if schema == FrameTransform.__schema__ else message.frame_id
    return message, Header(seq=seq, stamp_ns=stamp.seconds * NS + stamp.nanos, frame_id=frame)


def seq_attachment(seq: int) -> bytes:
    """The zenoh attachment that carries a header's ``seq`` beside a payload: its decimal digits."""
    return str(seq).encode()


def seq_of(attachment: bytes | None) -> int:
    """The ``seq`` of a zenoh attachment; ``ValueError`` when there is none or it is not a sequence number."""
    if not attachment:
        raise ValueError("no seq attachment")
    text = attachment.decode("ascii", errors="replace")
    if not text.isdigit() or len(text) > 10 or int(text) > MAX_SEQ:
        raise ValueError(f"seq attachment {text[:40]!r} is not a sequence number (0 to {MAX_SEQ})")
    return int(text)
