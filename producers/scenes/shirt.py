"""A polo shirt lying spread open on the table, as a seeded height-field mesh.

The shirt is the one of the teaching-grasps experiment (paper Sec. 3.3: "a simple case of spread
open shirt", one or two buttons closed): body, short sleeves, a collar whose band stands up round
the neck and whose leaves fold down over the shoulders into pointed tips, a button placket with
two buttons, and smooth random wrinkles. With both buttons closed the placket is shut and the
collar tips nearly meet; with one (the lower) closed, the placket opens into a V with its flaps
turned out as lapels, and the collar tips spread apart.

Shirt frame ``S``: origin at the centre of the neck opening on the table surface, +x towards the
back of the neck (the shirt's top), +y to its side, z up; the shirt is placed by (x, y, yaw) of
``S`` in the world and scaled in xy by ``scale``. Heights are above the table top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import pybullet as pb

from schemas.conventions.rotations import wrap_half_turn

from .objects import TABLE_HEIGHT

GRID_STEP = 0.003
"""Mesh grid spacing in the shirt frame, m (about 1.6 Kinect pixels at 1 m)."""

NECK_AXES = (0.05, 0.072)
"""Neck opening ellipse semi-axes (x, y), m."""
COLLAR_WIDTH = (0.035, 0.045)
"""Collar leaf width at the back of the neck and at the tips, m."""
COLLAR_HEIGHT = (0.022, 0.012)
"""Height of the standing collar fold at the back and at the tips, m."""
BODY_HEIGHT = 0.004
"""Front and back layers of piqué lying flat, m."""
INNER_HEIGHT = 0.002
"""The single back layer seen through the neck opening, m."""
COLLAR_LEAF_HEIGHT = 0.007
"""Collar leaf (two layers) on top of the shirt at its outer edge, m."""
BUTTONS_X = (-0.065, -0.12)
"""Placket buttons, top and lower, along the shirt's x axis, m."""
GRASP_DEPTH = 0.008
"""How far below the collar's top surface the good grasp is: just deep enough to hold the band, m."""

_OUTLINE_HALF = np.array([
    (0.05, 0.0), (0.03, 0.075), (-0.02, 0.215), (-0.10, 0.385), (-0.225, 0.33), (-0.20, 0.245),
    (-0.68, 0.255), (-0.69, 0.0),
])
"""Body and right sleeve outline (x, y), m, from the back of the neck round to the hem centre."""


@dataclass(frozen=True)
class Wrinkle:
    """One elongated smooth fold: height ``amplitude`` along ``angle`` through ``centre``."""

    centre: tuple[float, float]
    angle: float
    half_length: float
    width: float
    amplitude: float


@dataclass(frozen=True)
class ShirtParams:
    """Everything that fixes one shirt on the table."""

    x: float
    y: float
    yaw: float
    scale: float
    buttons: int
    wrinkles: tuple[Wrinkle, ...]


@dataclass(frozen=True)
class ShirtSurface:
    """The shirt's height field on its grid, in the shirt frame (unscaled grid coordinates)."""

    xs: np.ndarray
    """Grid x coordinates, shape (nx,)."""
    ys: np.ndarray
    """Grid y coordinates, shape (ny,)."""
    height: np.ndarray
    """Height above the table, shape (ny, nx), m."""
    inside: np.ndarray
    """Grid points on the shirt, shape (ny, nx)."""
    collar: np.ndarray
    """Grid points on the collar (band and leaves), shape (ny, nx)."""


def sample_shirt(rng: np.random.Generator, buttons: int) -> ShirtParams:
    """A random shirt placement with random wrinkles; ``buttons`` is 1 or 2."""
    if buttons not in (1, 2):
        raise ValueError(f"a polo shirt here has 1 or 2 buttons closed, not {buttons}")
    wrinkles = []
    for _ in range(int(rng.integers(4, 9))):
        # A fold somewhere on the body or sleeves, clear of the collar (x < -0.13).
        centre = (float(rng.uniform(-0.62, -0.13)), float(rng.uniform(-0.3, 0.3)))
        wrinkles.append(Wrinkle(centre, float(rng.uniform(0.0, math.pi)), float(rng.uniform(0.04, 0.15)),
                                float(rng.uniform(0.008, 0.02)), float(rng.uniform(0.003, 0.012))))
    for _ in range(2):
        # Broad, low swells of the whole cloth.
        centre = (float(rng.uniform(-0.6, -0.1)), float(rng.uniform(-0.25, 0.25)))
        wrinkles.append(Wrinkle(centre, float(rng.uniform(0.0, math.pi)), float(rng.uniform(0.08, 0.15)),
                                float(rng.uniform(0.06, 0.12)), float(rng.uniform(0.002, 0.005))))
    return ShirtParams(
        x=float(0.24 + rng.uniform(-0.03, 0.03)), y=float(rng.uniform(-0.03, 0.03)),
        yaw=float(rng.uniform(-0.15, 0.15)), scale=float(rng.uniform(0.95, 1.05)),
        buttons=buttons, wrinkles=tuple(wrinkles),
    )


def _outline_mask(xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Grid points inside the body-and-sleeves outline."""
    half = _OUTLINE_HALF
    poly = np.concatenate([half, half[::-1] * np.array([1.0, -1.0])])
    cols = (poly[:, 0] - xs[0]) / GRID_STEP
    rows = (poly[:, 1] - ys[0]) / GRID_STEP
    mask = np.zeros((len(ys), len(xs)), np.uint8)
    cv2.fillPoly(mask, [np.round(np.stack([cols, rows], axis=1) * 16).astype(np.int32)], 1, shift=4)
    return mask.astype(bool)


def _collar(x: np.ndarray, y: np.ndarray, buttons: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Collar height (0 off the collar), collar mask and neck-opening mask on grid points."""
    ax, ay = NECK_AXES
    rho = np.hypot(x / ax, y / ay)
    phi = np.abs(np.arctan2(y / ay, x / ax))
    radius = np.hypot(ax * np.cos(phi), ay * np.sin(phi))
    tip = 0.93 * math.pi if buttons == 2 else 0.80 * math.pi
    along = np.clip(phi / tip, 0.0, 1.0)
    width = COLLAR_WIDTH[0] + (COLLAR_WIDTH[1] - COLLAR_WIDTH[0]) * along**3
    top = COLLAR_HEIGHT[1] + (COLLAR_HEIGHT[0] - COLLAR_HEIGHT[1]) * (1.0 - along**2)
    t = (rho - 1.0) * radius / width
    on = (t >= 0.0) & (t <= 1.0) & (phi <= tip + 0.12 * math.pi * np.clip(t, 0.0, 1.0))
    rise = np.sin(0.5 * math.pi * np.clip(t / 0.02, 0.0, 1.0))
    fall = np.cos(0.5 * math.pi * np.clip((t - 0.25) / 0.75, 0.0, 1.0)) ** 2
    profile = np.where(t < 0.25, INNER_HEIGHT + (top - INNER_HEIGHT) * rise,
                       COLLAR_LEAF_HEIGHT + (top - COLLAR_LEAF_HEIGHT) * fall)
    return np.where(on, profile, 0.0), on, rho < 1.0


def _placket(x: np.ndarray, y: np.ndarray, buttons: int) -> tuple[np.ndarray, np.ndarray]:
    """Placket, buttons and (one button closed) lapels: extra height, and the V opening mask."""
    front = -NECK_AXES[0]
    extra = np.where((np.abs(y) < 0.014) & (x < front) & (x > front - 0.14), 0.002, 0.0)
    open_v = np.zeros_like(x, dtype=bool)
    visible_buttons = BUTTONS_X
    if buttons == 1:
        bottom = -0.11
        half = 0.03 * np.clip((x - bottom) / (front - bottom), 0.0, 1.0)
        open_v = (x < front + 0.01) & (x > bottom) & (np.abs(y) < half)
        lapel = (x < front + 0.01) & (x > bottom) & (np.abs(y) >= half) & (np.abs(y) < half + 0.02)
        extra = np.where(lapel, 0.005 * np.clip((x - bottom) / 0.02, 0.0, 1.0), extra)
        visible_buttons = BUTTONS_X[1:]
    for bx in visible_buttons:
        r2 = (x - bx) ** 2 + y**2
        extra = extra + np.where(r2 < 0.0055**2, 0.003 * np.sqrt(np.clip(1.0 - r2 / 0.0055**2, 0.0, 1.0)), 0.0)
    return extra, open_v


def _wrinkles(x: np.ndarray, y: np.ndarray, wrinkles: tuple[Wrinkle, ...]) -> np.ndarray:
    """Sum of the elongated Gaussian folds, faded out towards the collar."""
    total = np.zeros_like(x)
    for w in wrinkles:
        dx, dy = x - w.centre[0], y - w.centre[1]
        c, s = math.cos(w.angle), math.sin(w.angle)
        along, across = dx * c + dy * s, -dx * s + dy * c
        total += w.amplitude * np.exp(-0.5 * (across / w.width) ** 2 - 0.5 * (along / w.half_length) ** 2)
    fade = np.clip((-x - 0.10) / 0.06, 0.0, 1.0)
    return total * fade * fade * (3.0 - 2.0 * fade)


def shirt_surface(params: ShirtParams) -> ShirtSurface:
    """The shirt's height field (shirt frame, before scaling)."""
    xs = np.arange(-0.70, 0.10 + GRID_STEP, GRID_STEP)
    ys = np.arange(-0.40, 0.40 + GRID_STEP, GRID_STEP)
    x, y = np.meshgrid(xs, ys)
    collar_h, collar, neck = _collar(x, y, params.buttons)
    extra, open_v = _placket(x, y, params.buttons)
    hole = (neck | open_v) & ~collar
    base = np.where(hole, INNER_HEIGHT, BODY_HEIGHT + extra + _wrinkles(x, y, params.wrinkles))
    height = np.where(collar, np.maximum(collar_h, INNER_HEIGHT), base)
    inside = _outline_mask(xs, ys) | collar | hole
    return ShirtSurface(xs=xs, ys=ys, height=height, inside=inside, collar=collar)


def shirt_to_world(params: ShirtParams, x: np.ndarray, y: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Shirt-frame grid points (x, y, height) as world points (..., 3)."""
    c, s = math.cos(params.yaw), math.sin(params.yaw)
    sx, sy = params.scale * x, params.scale * y
    return np.stack([params.x + c * sx - s * sy, params.y + s * sx + c * sy, TABLE_HEIGHT + h], axis=-1)


def shirt_mesh(params: ShirtParams, surface: ShirtSurface) -> tuple[np.ndarray, np.ndarray]:
    """World vertices (N, 3) and triangle indices (M, 3) of the shirt's top surface."""
    x, y = np.meshgrid(surface.xs, surface.ys)
    vertices = shirt_to_world(params, x, y, surface.height).reshape(-1, 3)
    idx = np.arange(x.size).reshape(x.shape)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    ins = surface.inside
    cells = ins[:-1, :-1] & ins[:-1, 1:] & ins[1:, :-1] & ins[1:, 1:]
    tris = np.stack([a[cells], b[cells], d[cells], a[cells], d[cells], c[cells]], axis=1).reshape(-1, 3)
    used = np.zeros(x.size, dtype=bool)
    used[tris.reshape(-1)] = True
    remap = np.cumsum(used) - 1
    return vertices[used], remap[tris]


def build_shirt(client_id: int, params: ShirtParams, surface: ShirtSurface, collision: bool = False) -> int:
    """Create the shirt as a static mesh body (visual; a concave collision mesh if asked); returns its id."""
    vertices, tris = shirt_mesh(params, surface)
    origin = np.array([params.x, params.y, TABLE_HEIGHT])
    local = (vertices - origin).tolist()
    flat = tris.reshape(-1).tolist()
    visual = pb.createVisualShape(pb.GEOM_MESH, vertices=local, indices=flat, rgbaColor=[0.15, 0.3, 0.7, 1.0],
                                  physicsClientId=client_id)
    shape = -1
    if collision:
        shape = pb.createCollisionShape(pb.GEOM_MESH, vertices=local, indices=flat,
                                        flags=pb.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=client_id)
    return pb.createMultiBody(0.0, shape, visual, basePosition=origin.tolist(), physicsClientId=client_id)


def surface_height(surface: ShirtSurface, x: float, y: float) -> float:
    """Bilinear height of the shirt at shirt-frame (x, y) (unscaled), m."""
    fx = (x - surface.xs[0]) / GRID_STEP
    fy = (y - surface.ys[0]) / GRID_STEP
    i, j = int(math.floor(fy)), int(math.floor(fx))
    ty, tx = fy - i, fx - j
    h = surface.height
    return float((1 - ty) * ((1 - tx) * h[i, j] + tx * h[i, j + 1])
                 + ty * ((1 - tx) * h[i + 1, j] + tx * h[i + 1, j + 1]))


def good_grasp(params: ShirtParams, surface: ShirtSurface) -> tuple[np.ndarray, float]:
    """The good grasp: world position and gripper yaw theta (closing axis), wrapped to [-pi/2, pi/2).

    Upper centre of the collar (the back of the neck, on the standing fold), the gripper across the
    collar so it does not bunch the shirt, just deep enough (paper Sec. 3.3).
    """
    x = NECK_AXES[0] + 0.15 * COLLAR_WIDTH[0]
    top = surface_height(surface, x, 0.0)
    world = shirt_to_world(params, np.array(x), np.array(0.0), np.array(top - GRASP_DEPTH))
    return world, wrap_half_turn(params.yaw)


