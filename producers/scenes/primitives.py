"""Compound rigid bodies from primitive parts (boxes, cylinders, spheres) in pybullet.

A body is described as a tuple of ``Part`` in its own frame; ``build_compound`` turns it into one
pybullet multibody with one collision shape array and one matching visual shape array, so the
Kinect camera and the laser ray casts see exactly the collision geometry. pybullet keeps at most
``MAX_PARTS`` shapes of an array (more are silently dropped, or crash with colours), so a body
has at most that many parts.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
import pybullet as pb

Vec3 = tuple[float, float, float]


def vec3(values: Sequence[float] | np.ndarray) -> Vec3:
    """Three numbers as a Vec3 of plain floats."""
    x, y, z = (float(v) for v in values)
    return (x, y, z)
RGBA = tuple[float, float, float, float]

MAX_PARTS = 16
"""Shapes per pybullet shape array (its compound-shape limit, found by ray casts and renders)."""


@dataclass(frozen=True)
class Part:
    """One primitive of a compound body, in the body's frame.

    ``dims``: box half extents (x, y, z); cylinder (radius, length) along its local z;
    sphere (radius,). ``rpy`` rotates the part about its own centre (roll, pitch, yaw, rad).
    """

    kind: Literal["box", "cylinder", "sphere"]
    dims: tuple[float, ...]
    pos: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    rgba: RGBA = (0.8, 0.8, 0.8, 1.0)


def box(half: Vec3, pos: Vec3, rgba: RGBA, rpy: Vec3 = (0.0, 0.0, 0.0)) -> Part:
    """A box part by its half extents."""
    return Part("box", half, pos, rpy, rgba)


def cylinder(radius: float, length: float, pos: Vec3, rgba: RGBA, rpy: Vec3 = (0.0, 0.0, 0.0)) -> Part:
    """A cylinder part, axis along its local z."""
    return Part("cylinder", (radius, length), pos, rpy, rgba)


def sphere(radius: float, pos: Vec3, rgba: RGBA) -> Part:
    """A sphere part."""
    return Part("sphere", (radius,), pos, (0.0, 0.0, 0.0), rgba)


def ring(
    r_in: float, r_out: float, height: float, centre: Vec3, rgba: RGBA,
    segments: int = 16, arc: tuple[float, float] = (0.0, 2 * math.pi), plane: Literal["xy", "xz"] = "xy",
) -> tuple[Part, ...]:
    """A (partial) tube of ``segments`` boxes around ``centre``: hollow rolls, tape, handles.

    ``plane`` "xy" puts the ring axis along z (a roll standing up); "xz" along y (a cup handle).
    The outer surface is a regular polygon, within r_out (1 - cos(pi / segments)) of the circle.
    """
    a0, a1 = arc
    step = (a1 - a0) / segments
    radial = 0.5 * (r_out - r_in)
    tangential = r_out * math.tan(0.5 * step)
    mid = 0.5 * (r_in + r_out)
    parts = []
    for k in range(segments):
        a = a0 + (k + 0.5) * step
        if plane == "xy":
            pos = (centre[0] + mid * math.cos(a), centre[1] + mid * math.sin(a), centre[2])
            parts.append(box((radial, tangential, 0.5 * height), pos, rgba, (0.0, 0.0, a)))
        else:
            pos = (centre[0] + mid * math.cos(a), centre[1], centre[2] + mid * math.sin(a))
            parts.append(box((radial, 0.5 * height, tangential), pos, rgba, (0.0, -a, 0.0)))
    return tuple(parts)


def part_extents(part: Part) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned bounds (lo, hi) of one part in the body frame."""
    centre = np.asarray(part.pos, dtype=float)
    if part.kind == "sphere":
        r = part.dims[0]
        return centre - r, centre + r
    rot = np.asarray(pb.getMatrixFromQuaternion(pb.getQuaternionFromEuler(part.rpy))).reshape(3, 3)
    if part.kind == "box":
        half = np.abs(rot) @ np.asarray(part.dims, dtype=float)
    else:
        radius, length = part.dims
        axis = rot[:, 2]
        half = np.abs(axis) * 0.5 * length + radius * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
    return centre - half, centre + half


def bounds(parts: Sequence[Part]) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned bounds (lo, hi) of a set of parts."""
    los, his = zip(*(part_extents(p) for p in parts))
    return np.min(los, axis=0), np.max(his, axis=0)


def shifted(parts: Sequence[Part], offset: Sequence[float] | np.ndarray) -> tuple[Part, ...]:
    """The same parts moved by ``offset``."""
    d = np.asarray(offset, dtype=float)
    return tuple(replace(p, pos=vec3(np.asarray(p.pos) + d)) for p in parts)


def build_compound(
    client_id: int, parts: Sequence[Part], mass: float, position: Sequence[float], orientation: Sequence[float],
) -> int:
    """One multibody made of ``parts`` (body frame at ``position``/``orientation``); returns its id.

    ``mass`` 0 makes it static. The inertial frame is the body frame.
    """
    if not 0 < len(parts) <= MAX_PARTS:
        raise ValueError(f"a compound body has 1 to {MAX_PARTS} parts, not {len(parts)}")
    kinds = {"box": pb.GEOM_BOX, "cylinder": pb.GEOM_CYLINDER, "sphere": pb.GEOM_SPHERE}
    types = [kinds[p.kind] for p in parts]
    half = [list(p.dims) if p.kind == "box" else [0.0, 0.0, 0.0] for p in parts]
    radii = [p.dims[0] if p.kind != "box" else 0.0 for p in parts]
    lengths = [p.dims[1] if p.kind == "cylinder" else 0.0 for p in parts]
    positions = [list(p.pos) for p in parts]
    quats = [list(pb.getQuaternionFromEuler(p.rpy)) for p in parts]
    collision = pb.createCollisionShapeArray(
        types, radii=radii, halfExtents=half, lengths=lengths,
        collisionFramePositions=positions, collisionFrameOrientations=quats, physicsClientId=client_id,
    )
    visual = pb.createVisualShapeArray(
        types, radii=radii, halfExtents=half, lengths=lengths, rgbaColors=[list(p.rgba) for p in parts],
        visualFramePositions=positions, visualFrameOrientations=quats, physicsClientId=client_id,
    )
    return pb.createMultiBody(
        baseMass=mass, baseCollisionShapeIndex=collision, baseVisualShapeIndex=visual,
        basePosition=list(position), baseOrientation=list(orientation), physicsClientId=client_id,
    )
