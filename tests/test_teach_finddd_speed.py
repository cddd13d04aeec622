"""FINDDD speed: dense descriptors of a whole 640x480 frame and of a collar box (goal 100 ms a frame).

The bounds here are loose so a loaded CI machine passes; the measured figures are printed."""

from __future__ import annotations

import time

import numpy as np

from consumers.teach.camera import Intrinsics
from consumers.teach.collar import collar_descriptors
from consumers.teach.finddd import FindddParams, finddd

INTR = Intrinsics(fx=525.0, fy=525.0, cx=319.5, cy=239.5, width=640, height=480)


def frame() -> np.ndarray:
    rng = np.random.default_rng(0)
    v, u = np.mgrid[0:480, 0:640]
    depth = 1.0 - 0.01 * np.exp(-((u - 320) ** 2 + (v - 240) ** 2) / 2000.0) + rng.normal(0, 0.0015, (480, 640))
    depth[rng.random(depth.shape) < 0.02] = 0.0
    return depth.astype(np.float32)


def best_ms(f: object, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f()  # type: ignore[operator]
        times.append(1000.0 * (time.perf_counter() - start))
    return min(times)


def test_dense_frame_and_collar_box_descriptor_times() -> None:
    depth, params = frame(), FindddParams()
    fresh = best_ms(lambda: finddd(depth, INTR, params), 2)
    buffer = np.empty((params.dims, 480, 640), np.float32)
    reused = best_ms(lambda: finddd(depth, INTR, params, out=buffer), 3)
    box = best_ms(lambda: collar_descriptors(depth, INTR, (260, 170, 380, 310), params), 5)
    print(f"FINDDD {params.dims}-d: whole 640x480 frame {reused:.0f} ms into a reused buffer "
          f"({fresh:.0f} ms into a new one), 120x140 collar box {box:.1f} ms")
    assert np.array_equal(finddd(depth, INTR, params, out=buffer), finddd(depth, INTR, params))
    assert reused < 1000.0 and fresh < 2000.0
    assert box < 100.0
