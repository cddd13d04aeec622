"""The Kinect (v1) over the table: pybullet depth render once per scene, sensor noise per frame.

Camera: 640x480, pinhole fx = fy = 525, cx = 319.5, cy = 239.5, about 1 m above the table,
looking straight down. Optical frame "kinect": x = world x, y = world -y, z = world -z.
Noise (all vectorised numpy, figures from /work/shared/sensor-facts.md):

- axial: sigma_z(z, theta) = 0.0012 + 0.0019 (z - 0.4)^2 + 0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2 m
  (Nguyen, Izadi & Lovell 2012, "Modeling Kinect sensor noise for improved 3D reconstruction and
  tracking", Eq. for the axial noise; the angle term makes it rise steeply towards grazing);
- lateral: sigma_L = 0.8 + 0.035 theta / (pi/2 - theta) px (Nguyen et al. 2012), as a random
  nearest-neighbour resampling of the depth;
- disparity in 1/8-pixel steps: depth quantised in steps of about 2.9e-3 z^2 m (Khoshelham &
  Elberink 2012), with baseline x focal = 1 / (8 * 2.9e-3) px m;
- missing depth (0): in the projector's occlusion shadow beside depth edges (the IR projector sits
  7.5 cm to the camera's +x, so shadows fall on the -u side of foreground edges, one pixel wider for
  the correlation window), on that same side of any depth step of more than ``EDGE_JUMP`` within
  two pixels, where the correlation window straddles both depths (lost with ``EDGE_LOSS``), on
  grazing surfaces (dropout ramps from 70 to 80 degrees incidence, all
  lost beyond), and outside the usable range 0.6-4 m (Khoshelham 2011/2012).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
import pybullet as pb

from schemas import CameraCalibration, FrameTransform, Header, RawImage
from schemas.conventions.transforms import frame_transform

from .scenes.objects import TABLE_HEIGHT

WIDTH, HEIGHT = 640, 480
FX = FY = 525.0
CX, CY = 319.5, 239.5
FRAME_ID = "kinect"
CAMERA_HEIGHT = 1.0
"""Above the table top, m."""
RATE_HZ = 30.0
"""Depth frame rate (Khoshelham 2011)."""
RANGE_M = (0.6, 4.0)
"""Usable depth range (Khoshelham 2011/2012)."""
PROJECTOR_BASELINE = 0.075
"""IR projector offset from the IR camera along camera +x, m."""
BASELINE_FOCAL = 1.0 / (8.0 * 2.9e-3)
"""Baseline x IR focal length, px m: 1/8 px disparity steps give 2.9e-3 z^2 m depth steps."""
GRAZING_DEG = (70.0, 80.0)
"""Incidence angles over which depth dropout ramps from none to all."""
EDGE_JUMP = 0.008
"""Depth step, m, that breaks the disparity match beside an edge (about 1/3 px disparity at 1 m)."""
EDGE_LOSS = 0.7
"""Chance that a pixel on the shadow side of such a step has no depth."""
ROTATION = np.diag([1.0, -1.0, -1.0])
"""Columns: the optical axes in the world (x = world x, y = world -y, z = world -z)."""

_NEAR, _FAR = 0.3, 5.0


def camera_position(table_height: float = TABLE_HEIGHT) -> np.ndarray:
    """World position of the Kinect, straight over the table centre."""
    return np.array([0.0, 0.0, table_height + CAMERA_HEIGHT])


def calibration(header: Header) -> CameraCalibration:
    """The Kinect intrinsics as a CameraCalibration event."""
    return CameraCalibration(
        header=header, width=WIDTH, height=HEIGHT, distortion_model="plumb_bob", D=[0.0] * 5,
        K=[FX, 0.0, CX, 0.0, FY, CY, 0.0, 0.0, 1.0],
        P=[FX, 0.0, CX, 0.0, 0.0, FY, CY, 0.0, 0.0, 0.0, 1.0, 0.0],
    )


def camera_pose(header: Header, table_height: float = TABLE_HEIGHT) -> FrameTransform:
    """The world -> kinect FrameTransform (the camera's pose in the world)."""
    return frame_transform(header, "world", FRAME_ID, camera_position(table_height), ROTATION)


def project(points: np.ndarray, table_height: float = TABLE_HEIGHT) -> np.ndarray:
    """World points (..., 3) as (u, v, z): pixel and camera depth, m."""
    cam = (np.asarray(points, dtype=float) - camera_position(table_height)) @ ROTATION
    z = cam[..., 2]
    return np.stack([FX * cam[..., 0] / z + CX, FY * cam[..., 1] / z + CY, z], axis=-1)


def render_depth(client_id: int, table_height: float = TABLE_HEIGHT) -> np.ndarray:
    """The noise-free depth image (480, 640) in metres, 0 where the ray hits nothing."""
    eye = camera_position(table_height)
    view = pb.computeViewMatrix(eye.tolist(), (eye - [0.0, 0.0, 1.0]).tolist(), [0.0, 1.0, 0.0])
    fov = math.degrees(2.0 * math.atan(0.5 * HEIGHT / FY))
    proj = pb.computeProjectionMatrixFOV(fov, WIDTH / HEIGHT, _NEAR, _FAR)
    _, _, _, buffer, _ = pb.getCameraImage(WIDTH, HEIGHT, view, proj, renderer=pb.ER_TINY_RENDERER,
                                           flags=pb.ER_NO_SEGMENTATION_MASK, physicsClientId=client_id)
    d = np.asarray(buffer, dtype=np.float64).reshape(HEIGHT, WIDTH)
    z = _FAR * _NEAR / (_FAR - (_FAR - _NEAR) * d)
    return np.where(d < 1.0 - 1e-7, z, 0.0)


@dataclass(frozen=True)
class DepthScene:
    """What the noise model needs of a rendered scene, computed once per render."""

    depth: np.ndarray
    """Noise-free depth, m (0 = no surface)."""
    incidence: np.ndarray
    """Angle between the surface normal and the viewing ray, rad."""
    shadow: np.ndarray
    """Pixels the IR projector cannot light."""
    edge: np.ndarray
    """Pixels on the shadow (-u) side of a depth step."""

    def loss_chance(self) -> np.ndarray:
        """Per-pixel chance of no depth from shadows and edges (float32)."""
        return np.where(self.shadow, 1.0, np.where(self.edge, EDGE_LOSS, 0.0)).astype(np.float32)


@lru_cache(maxsize=1)
def _rays() -> np.ndarray:
    """Per-pixel viewing rays (x/z, y/z, 1) of the optical frame, (480, 640, 3) float32, read-only."""
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float64)
    rays = np.stack([(u - CX) / FX, (v - CY) / FY, np.ones_like(u)], axis=-1).astype(np.float32)
    rays.flags.writeable = False
    return rays


def analyse(depth: np.ndarray) -> DepthScene:
    """Incidence angles and projector shadows of a noise-free depth image."""
    rays = _rays()
    points = rays * depth[..., None].astype(np.float32)
    du = np.gradient(points, axis=1)
    dv = np.gradient(points, axis=0)
    normal = np.cross(du, dv)
    norm = np.linalg.norm(normal, axis=-1) * np.linalg.norm(rays, axis=-1)
    cos = np.abs(np.einsum("ijk,ijk->ij", normal, rays)) / np.maximum(norm, 1e-12)
    incidence = np.arccos(np.clip(cos, 0.0, 1.0))
    valid = depth > 0
    # Projector column of each pixel; a pixel is shadowed when a pixel further along +u (towards
    # the projector) maps to a smaller projector column: the projector's ray to it is blocked.
    columns = np.where(valid, np.arange(WIDTH)[None, :] - FX * PROJECTOR_BASELINE / np.where(valid, depth, 1.0), np.inf)
    ahead = np.minimum.accumulate(columns[:, ::-1], axis=1)[:, ::-1]
    ahead = np.concatenate([ahead[:, 1:], np.full((HEIGHT, 1), np.inf)], axis=1)
    shadow = valid & (ahead < columns - 0.25)
    shadow = shadow | (np.concatenate([shadow[:, 1:], np.zeros((HEIGHT, 1), bool)], axis=1) & valid)
    far = np.where(valid, depth, np.inf)
    edge = np.zeros_like(valid)
    for k in (1, 2):
        nearer = np.concatenate([far[:, k:], np.full((HEIGHT, k), np.inf)], axis=1)
        edge |= valid & (far - nearer > EDGE_JUMP)
    return DepthScene(depth=depth, incidence=incidence, shadow=shadow, edge=edge)


def axial_sigma(z: np.ndarray, incidence: np.ndarray) -> np.ndarray:
    """Nguyen et al. 2012 axial noise, m, for depth z (m) and incidence angle (rad, < pi/2)."""
    theta = np.minimum(incidence, math.radians(89.0))
    return (0.0012 + 0.0019 * (z - 0.4) ** 2
            + 0.0001 / np.sqrt(np.maximum(z, 1e-3)) * theta**2 / (0.5 * math.pi - theta) ** 2)


def lateral_sigma(incidence: np.ndarray) -> np.ndarray:
    """Nguyen et al. 2012 lateral noise, px."""
    theta = np.minimum(incidence, math.radians(89.0))
    return 0.8 + 0.035 * theta / (0.5 * math.pi - theta)


def quantise(z: np.ndarray) -> np.ndarray:
    """Depth rounded to the nearest 1/8-pixel disparity step."""
    steps = np.round(8.0 * BASELINE_FOCAL / np.maximum(z, 1e-6))
    return 8.0 * BASELINE_FOCAL / np.maximum(steps, 1.0)


def noisy_depth_mm(scene: DepthScene, rng: np.random.Generator) -> np.ndarray:
    """One Kinect frame of the scene: uint16 millimetres with 0 for missing depth."""
    sigma_px = lateral_sigma(scene.incidence).astype(np.float32)
    v, u = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float32)
    map_u = u + sigma_px * rng.standard_normal((HEIGHT, WIDTH), dtype=np.float32)
    map_v = v + sigma_px * rng.standard_normal((HEIGHT, WIDTH), dtype=np.float32)
    sampled = [cv2.remap(a.astype(np.float32), map_u, map_v, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)
               for a in (scene.depth, scene.incidence, scene.loss_chance())]
    z, incidence, edge_loss = (s.astype(np.float64) for s in sampled)
    z = z + axial_sigma(z, incidence) * rng.standard_normal((HEIGHT, WIDTH))
    z = quantise(z)
    lo, hi = (math.radians(a) for a in GRAZING_DEG)
    lost = rng.random((HEIGHT, WIDTH)) < np.clip((incidence - lo) / (hi - lo), 0.0, 1.0)
    lost |= rng.random((HEIGHT, WIDTH)) < edge_loss
    missing = (sampled[0] <= 0) | lost | (z < RANGE_M[0]) | (z > RANGE_M[1])
    return np.where(missing, 0, np.round(z * 1000.0)).astype(np.uint16)


def depth_image(header: Header, depth_mm: np.ndarray) -> RawImage:
    """A depth frame as a foxglove RawImage, 16UC1 little-endian millimetres."""
    data = np.ascontiguousarray(depth_mm, dtype="<u2")
    return RawImage(header=header, width=WIDTH, height=HEIGHT, encoding="16UC1", step=2 * WIDTH, data=data.tobytes())
