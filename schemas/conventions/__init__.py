"""The conventions producers and consumers share, one definition each.

``rotations`` (quaternions, rotation matrices, yaw angles), ``transforms`` (4x4 transforms and the
schemas' Pose/FrameTransform), ``laser`` (the pan-tilt laser's sample-to-point geometry), ``rng``
(seeded random streams) and ``clock`` (simulated nanoseconds, the per-topic header stamper).

These modules may import numpy and ``schemas`` and nothing else of the project (the schema
Structs themselves stay numpy-free); ``tests/test_layering.py`` checks it.
"""
