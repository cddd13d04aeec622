"""The laser paper's 12 objects and the table as pybullet bodies."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from producers.scenes.laser_layout import TABLE_CENTRE, TABLE_SIZE, place_object
from producers.scenes.objects import (
    OBJECTS,
    TABLE_HEIGHT,
    body_position,
    build_floor,
    build_object,
    build_scene,
    build_support,
    build_table,
    object_spec,
    object_to_world,
    resting_position,
)
from producers.scenes.primitives import MAX_PARTS, box, build_compound


def test_catalogue_follows_the_paper() -> None:
    assert list(OBJECTS) == list("ABCDEFGHIJKL")
    assert {k for k, s in OBJECTS.items() if s.drag_mode == "right"} == set("ABCDEF")
    assert {k for k, s in OBJECTS.items() if s.support is not None} == set("FJL")
    for spec in OBJECTS.values():
        assert 0.0 < spec.mass < 1.0 and all(0.01 < e < 0.35 for e in spec.size)
        assert len(spec.drag_path) >= 5 and len(spec.parts) <= MAX_PARTS
    assert TABLE_HEIGHT == pytest.approx(0.22)
    with pytest.raises(ValueError, match="unknown object 'Z'"):
        object_spec("Z")


def test_objects_stand_still_on_the_table_and_their_drag_paths_are_on_their_surface() -> None:
    c = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        build_table(c, (0.0, 0.0), (1.6, 1.0))
        bodies = {}
        for i, (object_id, spec) in enumerate(OBJECTS.items()):
            x, y, yaw = -0.6 + 0.24 * (i % 6), -0.2 + 0.4 * (i // 6), 0.4 + spec.view_yaw
            position = resting_position(object_id, x, y)
            build_support(c, object_id, position, yaw)
            body = build_object(c, object_id, position, yaw)
            bodies[object_id] = body
            start, _ = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            assert np.allclose(start, body_position(object_id, position))
            # Each drag point is where a ray from the user's side first meets the object.
            path = object_to_world(spec.drag_path, position, yaw)
            view = np.array([math.cos(0.4), math.sin(0.4), 0.0]) * 0.8 + [0.0, 0.0, 0.7]
            hits = pb.rayTestBatch((path + 0.4 * view).tolist(), (path - 0.1 * view).tolist(), physicsClientId=c)
            assert all(h[0] == body for h in hits), object_id
            assert max(np.linalg.norm(np.array(h[3]) - p) for h, p in zip(hits, path)) < 0.006, object_id
        starts = {k: pb.getBasePositionAndOrientation(b, physicsClientId=c) for k, b in bodies.items()}
        for _ in range(480):
            pb.stepSimulation(physicsClientId=c)
        for object_id, body in bodies.items():
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            assert np.linalg.norm(np.subtract(position, starts[object_id][0])) < 0.002, object_id
            assert abs(pb.getEulerFromQuaternion(orientation)[0]) < 0.01, object_id
    finally:
        pb.disconnect(c)


def test_laser_layout_puts_the_object_on_the_table_half_a_metre_from_the_robot() -> None:
    rng = np.random.default_rng(0)
    c = pb.connect(pb.DIRECT)
    try:
        build_floor(c)
        for object_id in OBJECTS:
            x, y, yaw = place_object(rng, object_id)
            assert math.hypot(x, y) == pytest.approx(0.5, abs=0.06)
            bodies = build_scene(c, object_id, x, y, yaw, TABLE_CENTRE, TABLE_SIZE)
            lo, hi = pb.getAABB(bodies.support if bodies.support is not None else bodies.object, physicsClientId=c)
            assert lo[2] == pytest.approx(TABLE_HEIGHT, abs=0.002)
            assert TABLE_CENTRE[0] - TABLE_SIZE[0] / 2 < lo[0] and hi[0] < TABLE_CENTRE[0] + TABLE_SIZE[0] / 2
    finally:
        pb.disconnect(c)


def test_a_compound_body_has_at_most_the_parts_pybullet_keeps() -> None:
    c = pb.connect(pb.DIRECT)
    try:
        parts = [box((0.01, 0.01, 0.01), (0.03 * k, 0.0, 0.0), (1, 1, 1, 1)) for k in range(MAX_PARTS + 1)]
        with pytest.raises(ValueError, match="1 to 16 parts"):
            build_compound(c, parts, 1.0, (0, 0, 0), (0, 0, 0, 1))
        body = build_compound(c, parts[:MAX_PARTS], 0.0, (0, 0, 0), (0, 0, 0, 1))
        hits = pb.rayTestBatch([[0.03 * k, 0.0, 1.0] for k in range(MAX_PARTS)],
                               [[0.03 * k, 0.0, -1.0] for k in range(MAX_PARTS)], physicsClientId=c)
        assert all(h[0] == body for h in hits)
    finally:
        pb.disconnect(c)
