"""Shared helpers of the producer tests: a plain proposer for teach sessions and event digests."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence

import msgspec
import numpy as np

from producers import kinect
from schemas import CollarBox, Event, GraspPoint, Header, RawImage, TrialStart, Vector3


def centre_proposer(events: Sequence[tuple[str, Event]]) -> GraspPoint:
    """The collar box centre at the median depth inside the box, gripper yaw 0."""
    trial = next(e for _, e in events if isinstance(e, TrialStart)).trial
    box = next(e for _, e in events if isinstance(e, CollarBox))
    image = [e for _, e in events if isinstance(e, RawImage)][-1]
    depth = np.frombuffer(image.data, "<u2").reshape(image.height, image.width)[box.v0:box.v1, box.u0:box.u1]
    z = float(np.median(depth[depth > 0])) / 1000.0
    u, v = 0.5 * (box.u0 + box.u1), 0.5 * (box.v0 + box.v1)
    cam = np.array([(u - kinect.CX) * z / kinect.FX, (v - kinect.CY) * z / kinect.FY, z])
    world = kinect.camera_position() + kinect.ROTATION @ cam
    return GraspPoint(header=Header(seq=trial, stamp_ns=box.header.stamp_ns, frame_id="world"), trial=trial,
                      source="baseline", u=u, v=v, z=z, theta=0.0, position=Vector3(*(float(c) for c in world)))


def digest(events: Iterable[tuple[str, Event]]) -> str:
    """SHA-256 over every topic and event's JSON bytes, in order."""
    h = hashlib.sha256()
    for topic, event in events:
        h.update(topic.encode())
        h.update(msgspec.json.encode(event))
    return h.hexdigest()
