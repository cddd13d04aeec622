"""The Kinect: depth as a depth image under its pinhole and as a 3D point cloud, and the collar box."""

from __future__ import annotations

from functools import cache
from typing import Literal

import numpy as np
import rerun as rr
from matplotlib import colormaps

from consumers.teach.camera import Intrinsics
from eventlog.files.reader import LogMessage
from eventlog.view.frames import KINECT
from eventlog.view.registry import shows
from eventlog.view.scene import IMAGE, Scene, entity_path
from schemas import CameraCalibration, CollarBox, RawImage, topics

DEPTH = f"{IMAGE}/depth"
COLLAR_BOX = f"{IMAGE}/collar_box"
POINTS = f"{KINECT}/points"
CLOUD_STRIDE = 4
"""Every 4th pixel in each direction goes into the point cloud (19 200 of a 640x480 frame)."""
MM_PER_M = 1000.0
COLLAR_COLOR = (255, 200, 0)
RANGE_PERCENTILES = (1.0, 99.0)
"""The depth colormap spans these percentiles of a frame's valid depths, so a shirt a few cm above the table
stands out from it."""
MIN_RANGE_MM = 10.0
RANGE_STRIDE = 4
"""Every 4th pixel in each direction is enough to place the percentiles."""


class KinectState:
    """The latest calibration, and the rays of the subsampled cloud pixels for it."""

    def __init__(self) -> None:
        self.intrinsics: Intrinsics | None = None
        self._rays: tuple[Intrinsics, tuple[int, int], np.ndarray, np.ndarray] | None = None

    def rays(self, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray] | None:
        """x/z and y/z of the cloud pixels of a depth image of this shape, or None without calibration."""
        k = self.intrinsics
        if k is None:
            return None
        if self._rays is None or self._rays[0] != k or self._rays[1] != shape:
            v, u = np.mgrid[0:shape[0]:CLOUD_STRIDE, 0:shape[1]:CLOUD_STRIDE].astype(np.float32)
            self._rays = (k, shape, (u - k.cx) / k.fx, (v - k.cy) / k.fy)
        return self._rays[2], self._rays[3]


def depth_mm(image: RawImage) -> np.ndarray:
    """A 16UC1 image as a (height, width) uint16 view of its bytes (no copy); ValueError when malformed."""
    if image.width <= 0 or image.height <= 0 or image.step < 2 * image.width or image.step % 2:
        raise ValueError(f"depth image {image.width}x{image.height} with step {image.step} is malformed")
    if len(image.data) < image.step * image.height:
        raise ValueError(f"depth image has {len(image.data)} bytes, {image.step * image.height} expected")
    rows = np.frombuffer(image.data, dtype="<u2", count=image.step * image.height // 2)
    return rows.reshape(image.height, image.step // 2)[:, :image.width]


def depth_range(depth: np.ndarray) -> tuple[float, float]:
    """The depths (mm) the colormap spans: robust percentiles of the valid pixels, at least MIN_RANGE_MM apart."""
    sample = depth[::RANGE_STRIDE, ::RANGE_STRIDE]
    valid = sample[sample > 0]
    if valid.size == 0:
        return 0.0, MIN_RANGE_MM
    low, high = (float(v) for v in np.percentile(valid, RANGE_PERCENTILES))
    if high - low < MIN_RANGE_MM:
        middle = (low + high) / 2
        low, high = middle - MIN_RANGE_MM / 2, middle + MIN_RANGE_MM / 2
    return low, high


@cache
def _turbo() -> np.ndarray:
    return (colormaps["turbo"](np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)


def turbo(shade: np.ndarray) -> np.ndarray:
    """RGB colours of values in [0, 1] on the depth image's colormap (near blue, far red), so the cloud reads
    like the image."""
    return _turbo()[(np.asarray(shade) * 255).astype(np.uint8)]


@shows(CameraCalibration.__schema__)
def calibration(scene: Scene, message: LogMessage, event: CameraCalibration) -> None:
    """The pinhole of the depth image."""
    scene.state(KinectState).intrinsics = Intrinsics.from_calibration(event)
    scene.log(IMAGE, rr.Pinhole(image_from_camera=np.asarray(event.K, dtype=np.float32).reshape(3, 3),
                                resolution=[event.width, event.height], camera_xyz=rr.ViewCoordinates.RDF,
                                image_plane_distance=0.3))


@shows(RawImage.__schema__)
def raw_image(scene: Scene, message: LogMessage, event: RawImage) -> None:
    """Kinect depth (16UC1 mm) as a depth image and a point cloud; other images as plain images."""
    if event.encoding != "16UC1":
        scene.log(entity_path("images", message.topic), _image(event))
        return
    depth = depth_mm(event)
    kinect = message.topic == topics.KINECT_DEPTH
    low, high = depth_range(depth)
    scene.log(DEPTH if kinect else entity_path("images", message.topic),
              rr.DepthImage(depth, meter=MM_PER_M, colormap=rr.components.Colormap.Turbo, depth_range=[low, high]))
    rays = scene.state(KinectState).rays(depth.shape) if kinect else None
    if rays is not None:
        mm = depth[::CLOUD_STRIDE, ::CLOUD_STRIDE]
        valid = mm > 0
        zv = mm[valid].astype(np.float32) * np.float32(1.0 / MM_PER_M)
        shade = np.clip((mm[valid] - low) / (high - low), 0.0, 1.0)
        scene.log(POINTS, rr.Points3D(np.stack([rays[0][valid] * zv, rays[1][valid] * zv, zv], axis=-1),
                                      colors=turbo(shade), radii=0.002))


_ENCODINGS: dict[str, tuple[int, type, Literal["L", "RGB", "BGR", "RGBA", "BGRA"]]] = {
    "mono8": (1, np.uint8, "L"), "mono16": (1, np.uint16, "L"), "rgb8": (3, np.uint8, "RGB"),
              "bgr8": (3, np.uint8, "BGR"), "rgba8": (4, np.uint8, "RGBA"), "bgra8": (4, np.uint8, "BGRA")}
"""Plain image encodings: channels, channel type, rerun colour model."""


def _image(image: RawImage) -> rr.Image:
    """A plain (non-depth) raw image; ValueError for an encoding rerun does not show or a malformed one."""
    if image.encoding not in _ENCODINGS:
        raise ValueError(f"image encoding {image.encoding!r} is not one rerun shows")
    channels, dtype, model = _ENCODINGS[image.encoding]
    row_bytes = channels * np.dtype(dtype).itemsize * image.width
    if image.width <= 0 or image.height <= 0 or image.step < row_bytes or len(image.data) < image.step * image.height:
        raise ValueError(f"{image.encoding} image {image.width}x{image.height} with step {image.step} and "
                         f"{len(image.data)} bytes is malformed")
    rows = np.frombuffer(image.data, dtype=np.uint8, count=image.step * image.height).reshape(image.height, image.step)
    pixels: np.ndarray = np.ascontiguousarray(rows[:, :row_bytes]).view(dtype)
    pixels = pixels.reshape(image.height, image.width, channels)
    return rr.Image(pixels, color_model=model)


@shows(CollarBox.__schema__)
def collar_box(scene: Scene, message: LogMessage, event: CollarBox) -> None:
    """The detector's collar box over the depth image."""
    scene.log(COLLAR_BOX, rr.Boxes2D(array=[event.u0, event.v0, event.u1 - event.u0, event.v1 - event.v0],
                                     array_format=rr.Box2DFormat.XYWH, colors=COLLAR_COLOR,
                                     labels=[f"collar {event.confidence:.2f}"], show_labels=False))
