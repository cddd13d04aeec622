"""Geometry and time in Foxglove's field layout (foxglove.Vector3, foxglove.Pose, ...)."""

from __future__ import annotations

import msgspec


class Time(msgspec.Struct, frozen=True):
    """A timestamp as Foxglove writes it: whole seconds and nanoseconds."""

    sec: int
    nsec: int

    @classmethod
    def from_ns(cls, stamp_ns: int) -> Time:
        return cls(sec=stamp_ns // 1_000_000_000, nsec=stamp_ns % 1_000_000_000)


class Vector3(msgspec.Struct, frozen=True):
    x: float
    y: float
    z: float


class Quaternion(msgspec.Struct, frozen=True):
    x: float
    y: float
    z: float
    w: float


IDENTITY = Quaternion(0.0, 0.0, 0.0, 1.0)


class Pose(msgspec.Struct, frozen=True):
    position: Vector3
    orientation: Quaternion = IDENTITY
