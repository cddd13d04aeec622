"""Foam contact: the forces fingers crushing a soft object (the sponge, the food bag) feel, applied each step.

pybullet's contact of a finger with a box pushes along the box's face normals, compliant or not, so two fingers
closing on a sponge's corner pinch a wedge that squeezes out. A crushed foam instead conforms to the finger, a
pocket round it. Here pybullet's collision between the fingers and the soft body is off and this model stands in:

- Each finger is its collision box, its surface sampled in cells of about ``CELL_M``. A cell that comes into the
  body's (undeformed) outline is anchored there, in the body's frame: where it entered the foam.
- Its indentation d is how far it has gone past its anchor along its own face's normal: the foam pushes back
  along the finger's normal (the pocket) with the column's stress E d / D over the cell's area, D half the
  body's thickness along the normal under the face's cells (mean over them): a 2 x 4.5 cm pad on the sponge's
  7.5 cm side gives k = E A / D = 720 N/m. A cell that draws back behind its anchor takes the anchor with it
  (the foam springs back, no pull); one leaving the outline forgets it.
- Across the normal each anchor is a stick spring of the foam's shear stiffness G A / D with G = E / 2 (1 + nu),
  capped by Coulomb friction mu N (the cell slides and its anchor follows): a squeezed sponge is held, a pushing
  finger shoves a free one.
- Both are damped at ``Softness.damping_ratio`` of critical for the body's mass. The body's motion under these
  springs and gravity is integrated implicitly (backward Euler over the step, the fingers moving on, its resting
  contacts holding it): explicit, a 720 N/m spring on a 20 g sponge at a 5 ms step rings and flings it.

Equal and opposite forces go to the finger links and the body (applyExternalForce and applyExternalTorque in the
world frame), so the gripper's motors carry the load the close-until-load rule reads. Deterministic: no random
numbers, the fixed step's state only. The body's other contacts (table, base, the hand) stay pybullet's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from .objects import Softness, object_spec
from .primitives import Part, shifted

CELL_M = 0.005
"""Sampling pitch of a finger's surface, m: a 2 x 7 cm pad in 4 x 14 cells."""
POISSON = 0.3
"""Poisson's ratio of flexible polyurethane foam, about 0.3 (Gibson & Ashby, Cellular Solids, 1997, ch. 5)."""
RESTING_LOCK = 1e3
"""How firmly (in the foam's masses) a contact of the foam with another body holds it in the implicit step."""
_EPS = 1e-7
_NEAR_MARGIN = 1e-6
"""Slack of the bounding-sphere test, m, far above the rounding of the boxes' frames."""


@dataclass(frozen=True)
class _Box:
    """A box in some frame: centre, rotation (columns its axes), half extents."""

    centre: np.ndarray
    rotation: np.ndarray
    half: np.ndarray


@dataclass(frozen=True)
class _Boxes:
    """Boxes stacked for vectorised tests: centres (P, 3), rotations (P, 3, 3), half extents (P, 3)."""

    centres: np.ndarray
    rotations: np.ndarray
    halves: np.ndarray
    reach: np.ndarray
    """Each box's bounding-sphere radius (P,)."""

    @classmethod
    def of(cls, boxes: Sequence[_Box]) -> _Boxes:
        halves = np.array([b.half for b in boxes])
        return cls(np.array([b.centre for b in boxes]), np.array([b.rotation for b in boxes]), halves,
                   np.linalg.norm(halves, axis=1))


def _rotation(quaternion: Sequence[float]) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(quaternion)).reshape(3, 3)


def _surface_cells(half: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A box's surface in cells of about ``CELL_M``: their centres (N, 3) and outward normals (N, 3) in the box
    frame, their areas (N,) and the index (N,) of their face (axis i, sign s: 2 i + (s > 0))."""
    centres, normals, areas, faces = [], [], [], []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        counts = [max(1, math.ceil(2.0 * half[a] / CELL_M)) for a in others]
        grids = [(np.arange(n) + 0.5) / n * 2.0 * half[a] - half[a] for n, a in zip(counts, others)]
        u, v = np.meshgrid(*grids, indexing="ij")
        area = float(np.prod([2.0 * half[a] / n for n, a in zip(counts, others)]))
        for side, sign in enumerate((-1.0, 1.0)):
            cells = np.zeros((u.size, 3))
            cells[:, others[0]], cells[:, others[1]] = u.ravel(), v.ravel()
            cells[:, axis] = sign * half[axis]
            normal = np.zeros((u.size, 3))
            normal[:, axis] = sign
            centres.append(cells)
            normals.append(normal)
            areas.append(np.full(u.size, area))
            faces.append(np.full(u.size, 2 * axis + side))
    return np.concatenate(centres), np.concatenate(normals), np.concatenate(areas), np.concatenate(faces)


@dataclass
class _Finger:
    """One finger link, its collision box in its inertial frame, its surface cells and their anchors."""

    body: int
    link: int
    box: _Box
    cells: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    """``_surface_cells`` of the box."""
    anchors: np.ndarray
    """Per cell, where it entered the foam, in the foam's frame, moved as it slides (NaN: not in the foam)."""
    touching: bool = False


def foam_contact(client: int, object_id: str, body: int, fingers: Sequence[tuple[int, int]]) -> FoamContact | None:
    """The foam contact of the fingers with the object ``body`` built by ``objects.build_object``; None when the
    object is rigid. Its friction is pybullet's for the pair: the product of both bodies' lateral frictions."""
    spec = object_spec(object_id)
    if spec.softness is None:
        return None
    finger_body, finger_link = fingers[0]
    friction = spec.friction * pb.getDynamicsInfo(finger_body, finger_link, physicsClientId=client)[1]
    return FoamContact(client, body, shifted(spec.parts, (0.0, 0.0, -0.5 * spec.size[2])), spec.softness, friction,
                       fingers)


class FoamContact:
    """The contact model between a robot's fingers and one soft body in one pybullet client."""

    def __init__(self, client: int, foam: int, parts: Sequence[Part], softness: Softness, friction: float,
                 fingers: Sequence[tuple[int, int]]):
        """``parts``: the soft body's boxes in its base frame; ``friction``: mu of a finger on it;
        ``fingers``: (body, link) of each finger."""
        if any(p.kind != "box" for p in parts):
            raise ValueError("the foam contact model takes a soft body made of boxes")
        self.client, self.foam, self.softness, self.friction = client, foam, softness, friction
        self.outline = _Boxes.of([_Box(np.asarray(p.pos, dtype=float), _rotation(pb.getQuaternionFromEuler(p.rpy)),
                                       np.asarray(p.dims, dtype=float)) for p in parts])
        """The soft body's boxes in its frame."""
        dynamics = pb.getDynamicsInfo(foam, -1, physicsClientId=client)
        self.mass, self.inertia = dynamics[0], np.asarray(dynamics[2])
        engine = pb.getPhysicsEngineParameters(physicsClientId=client)
        self.time_step = engine["fixedTimeStep"]
        self.gravity = np.array([engine[f"gravityAcceleration{a}"] for a in "XYZ"])
        self.fingers: list[_Finger] = []
        for body, link in fingers:
            (shape,) = pb.getCollisionShapeData(body, link, physicsClientId=client)
            if shape[2] != pb.GEOM_BOX:
                raise ValueError("the foam contact model takes box-shaped fingers")
            half = 0.5 * np.asarray(shape[3], dtype=float)
            cells = _surface_cells(half)
            self.fingers.append(_Finger(body, link, _Box(np.asarray(shape[5], dtype=float), _rotation(shape[6]), half),
                                        cells, np.full((len(cells[0]), 3), np.nan)))
            pb.setCollisionFilterPair(body, foam, link, -1, 0, physicsClientId=client)

    def overlaps(self, body: int) -> bool:
        """Whether a finger of ``body`` is in the foam's outline now (no forces, no state changed)."""
        position, orientation = pb.getBasePositionAndOrientation(self.foam, physicsClientId=self.client)
        foam_at, foam_rot = np.asarray(position), _rotation(orientation)
        return any(finger.body == body and self._in_outline(self._in_foam(finger, foam_at, foam_rot)[0])
                   for finger in self.fingers)

    def _in_outline(self, box: _Box) -> bool:
        """Whether ``box`` (in the foam's frame) overlaps one of the foam's boxes (the separating-axis test)."""
        o = self.outline
        return self._near(box) and any(_overlap(box.rotation.T @ (centre - box.centre), box.rotation.T @ rotation,
                                                box.half, half)
                                       for centre, rotation, half in zip(o.centres, o.rotations, o.halves))

    def _in_foam(self, finger: _Finger, foam_at: np.ndarray, foam_rot: np.ndarray) -> tuple[_Box, tuple]:
        """The finger's box in the foam's frame and its link state (velocities computed)."""
        state = pb.getLinkState(finger.body, finger.link, computeLinkVelocity=1, computeForwardKinematics=1,
                                physicsClientId=self.client)
        link_at, link_rot = np.asarray(state[0]), _rotation(state[1])
        rot, centre = link_rot @ finger.box.rotation, link_at + link_rot @ finger.box.centre
        return _Box(foam_rot.T @ (centre - foam_at), foam_rot.T @ rot, finger.box.half), state

    def _near(self, box: _Box) -> bool:
        """Whether ``box`` (in the foam's frame) may reach into a part: their bounding spheres meet. A finger not
        near is neither in the outline nor has a cell inside it, so the exact tests are skipped."""
        outline = self.outline
        gap = np.linalg.norm(outline.centres - box.centre, axis=1) - outline.reach - np.linalg.norm(box.half)
        return bool(np.any(gap < _NEAR_MARGIN))

    def touching(self, body: int, link: int | None = None) -> bool:
        """Whether a finger of ``body`` (``link``, or any) presses on the foam since the last step."""
        return any(f.touching for f in self.fingers if f.body == body and (link is None or f.link == link))

    def apply(self) -> None:
        """Find each finger's indentation now and apply this step's forces to it and to the foam."""
        position, orientation = pb.getBasePositionAndOrientation(self.foam, physicsClientId=self.client)
        foam_at, foam_rot = np.asarray(position), _rotation(orientation)
        pads = [pad for finger in self.fingers if (pad := self._pad(finger, foam_at, foam_rot)) is not None]
        if not pads:
            return
        velocity = self._velocity_after_step(pads, foam_at, foam_rot)
        for pad in pads:
            moving = pad.finger_velocity - velocity[:3] - np.cross(velocity[3:], pad.cells - foam_at)
            force = pad.spring + np.einsum("njk,nk->nj", pad.damping, moving)  # on the foam, at each cell
            along = np.einsum("nj,nj->n", force, pad.normal)
            push = np.maximum(along, 0.0)
            tangential = force - along[:, None] * pad.normal
            size = np.linalg.norm(tangential, axis=1)
            cap = self.friction * push
            tangential *= np.where(size > cap, cap / np.maximum(size, _EPS), 1.0)[:, None]
            force = tangential + push[:, None] * pad.normal
            total = force.sum(axis=0)
            link_at = pad.link_at
            pb.applyExternalForce(self.foam, -1, total.tolist(), foam_at.tolist(), pb.WORLD_FRAME,
                                  physicsClientId=self.client)
            pb.applyExternalTorque(self.foam, -1, np.cross(pad.cells - foam_at, force).sum(axis=0).tolist(),
                                   pb.WORLD_FRAME, physicsClientId=self.client)
            pb.applyExternalForce(pad.finger.body, pad.finger.link, (-total).tolist(), link_at.tolist(),
                                  pb.WORLD_FRAME, physicsClientId=self.client)
            pb.applyExternalTorque(pad.finger.body, pad.finger.link,
                                   (-np.cross(pad.cells - link_at, force).sum(axis=0)).tolist(), pb.WORLD_FRAME,
                                   physicsClientId=self.client)

    def _velocity_after_step(self, pads: Sequence[_Pad], foam_at: np.ndarray, foam_rot: np.ndarray) -> np.ndarray:
        """The foam's (linear, angular) velocity at the end of the step under gravity and the pads' springs and
        dampers, integrated implicitly (backward Euler, the fingers moving on at their velocity): an explicit
        spring of the foam's stiffness on a 20 g sponge would be unstable at a 5 ms step. Its contacts with other
        bodies (pybullet's, from the last step) hold it along their normals, as a pressed sponge rests on the
        table."""
        dt = self.time_step
        mass = self.mass * np.eye(6)
        mass[3:, 3:] = foam_rot @ np.diag(self.inertia) @ foam_rot.T
        matrix, rhs = mass.copy(), mass @ np.concatenate(pb.getBaseVelocity(self.foam, physicsClientId=self.client))
        rhs[:3] += dt * self.mass * self.gravity
        contacts = pb.getContactPoints(bodyA=self.foam, physicsClientId=self.client)
        if contacts:  # what it rests on or leans against does not give: no motion into it along the normal
            normals = np.array([c[7] for c in contacts])
            jacobian = _cell_jacobian(np.array([c[5] for c in contacts]) - foam_at)
            rows = np.einsum("nj,nji->ni", normals, jacobian)
            matrix += RESTING_LOCK * self.mass * rows.T @ rows
        for pad in pads:
            jacobian = _cell_jacobian(pad.cells - foam_at)
            stiff = pad.damping + dt * pad.stiffness
            matrix += dt * np.einsum("nji,njk,nkl->il", jacobian, stiff, jacobian)
            rhs += dt * np.einsum("nji,nj->i", jacobian, pad.spring + np.einsum("njk,nk->nj", stiff,
                                                                                   pad.finger_velocity))
        return np.linalg.solve(matrix, rhs)

    def _pad(self, finger: _Finger, foam_at: np.ndarray, foam_rot: np.ndarray) -> _Pad | None:
        """The finger's cells pressing the foam now, their springs (anchors updated) and dampers; None when none
        presses."""
        box, state = self._in_foam(finger, foam_at, foam_rot)
        if not self._near(box):
            finger.anchors[:] = np.nan
            finger.touching = False
            return None
        local, local_normals, areas, faces = finger.cells
        cells, normals = box.centre + local @ box.rotation.T, local_normals @ box.rotation.T
        inside = _inside(cells, self.outline)
        finger.anchors[~inside] = np.nan
        new = inside & np.isnan(finger.anchors[:, 0])
        finger.anchors[new] = cells[new]
        offset = cells - finger.anchors
        depth = np.where(inside, np.einsum("nj,nj->n", offset, normals), 0.0)
        behind = inside & (depth < 0.0)  # the face drew back: the foam springs back with it
        finger.anchors[behind] += depth[behind, None] * normals[behind]
        pressed = depth > 0.0
        finger.touching = bool(pressed.any())
        if not finger.touching:
            return None
        cells, normals, depth, faces = cells[pressed], normals[pressed], depth[pressed], faces[pressed]
        chord = _union_exit(cells, -normals, self.outline) + _union_exit(cells, normals, self.outline)
        column = 0.5 * np.bincount(faces, chord, 6)[faces] / np.bincount(faces, None, 6)[faces]
        k = self.softness.modulus_pa * areas[pressed] / column
        k_shear = k / (2.0 * (1.0 + POISSON))
        slide = offset[pressed] - depth[:, None] * normals
        shear = k_shear[:, None] * slide  # on the foam: the spring drags it along with the cell
        size = np.linalg.norm(shear, axis=1)
        cap = self.friction * k * depth
        over = size > cap
        shear[over] *= (cap[over] / np.maximum(size[over], _EPS))[:, None]
        anchors = finger.anchors[pressed]
        anchors[over] = cells[over] - depth[over, None] * normals[over] - shear[over] / k_shear[over, None]
        finger.anchors[pressed] = anchors
        normals_w = normals @ foam_rot.T
        along = np.einsum("ni,nj->nij", normals_w, normals_w)
        sticking = np.where(over, 0.0, k_shear)  # a sliding cell's shear is its friction, not a spring
        per_cell = k[:, None, None] * along + sticking[:, None, None] * (np.eye(3) - along)
        damping = 2.0 * self.softness.damping_ratio * math.sqrt(self.mass / k.sum()) * per_cell
        link_at = np.asarray(state[0])
        world_cells = foam_at + cells @ foam_rot.T
        finger_velocity = np.asarray(state[6]) + np.cross(np.asarray(state[7]), world_cells - link_at)
        spring = (k[:, None] * depth[:, None] * normals + shear) @ foam_rot.T
        return _Pad(finger, link_at, world_cells, normals_w, spring, per_cell, damping, finger_velocity)


@dataclass(frozen=True)
class _Pad:
    """One finger's pressed cells in the world this step."""

    finger: _Finger
    link_at: np.ndarray
    """The finger link's centre of mass."""
    cells: np.ndarray
    normal: np.ndarray
    """The cells' face normals (N, 3), into the foam."""
    spring: np.ndarray
    """The springs' forces on the foam at the cells (N, 3)."""
    stiffness: np.ndarray
    """The cells' stiffness matrices (N, 3, 3), N/m."""
    damping: np.ndarray
    """The cells' damping matrices (N, 3, 3), N s/m."""
    finger_velocity: np.ndarray
    """The finger's velocity at each cell (N, 3)."""


def _cell_jacobian(lever: np.ndarray) -> np.ndarray:
    """(N, 3, 6): the velocity of points at ``lever`` (N, 3) from a body's centre of mass, from its (linear,
    angular) velocity: v + w x r."""
    cross = np.zeros((len(lever), 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -lever[:, 2], lever[:, 1], -lever[:, 0]
    cross -= cross.transpose(0, 2, 1)
    return np.concatenate([np.broadcast_to(np.eye(3), cross.shape), -cross], axis=2)


def _overlap(centre: np.ndarray, rot: np.ndarray, half_a: np.ndarray, half_b: np.ndarray) -> bool:
    """Whether box A (at the origin, axis-aligned) and box B (``centre``, axes the columns of ``rot``) overlap: the
    separating-axis test over their 15 axes."""
    edges = np.cross(np.eye(3)[:, None, :], rot.T[None, :, :]).reshape(9, 3)
    axes = np.concatenate([np.eye(3), rot.T, edges])
    norms = np.linalg.norm(axes, axis=1)
    axes = axes[norms > 1e-9] / norms[norms > 1e-9, None]
    reach = np.abs(axes) @ half_a + np.abs(axes @ rot) @ half_b
    return bool(np.all(np.abs(axes @ centre) < reach))


def _inside(points: np.ndarray, boxes: _Boxes) -> np.ndarray:
    """Whether each point (N, 3) is in the union of the boxes."""
    local = np.matmul(points[None] - boxes.centres[:, None, :], boxes.rotations)
    return np.any(np.all(np.abs(local) < boxes.halves[:, None, :], axis=2), axis=0)


def _union_exit(points: np.ndarray, directions: np.ndarray, boxes: _Boxes) -> np.ndarray:
    """How far each point (N, 3) goes along its direction (N, 3) before it leaves the union of the boxes (0 when
    it starts outside): from box to box, each step to the farthest exit of the boxes the point is in."""
    travelled = np.zeros(len(points))
    active = np.ones(len(points), dtype=bool)
    heading = np.matmul(directions[None], boxes.rotations)
    crossing = np.abs(heading) > 1e-12
    wall = np.sign(heading) * boxes.halves[:, None, :]
    margin = boxes.halves[:, None, :] + _EPS
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(len(boxes.centres) + 1):
            at = points + travelled[:, None] * directions
            local = np.matmul(at[None] - boxes.centres[:, None, :], boxes.rotations)
            inside = np.all(np.abs(local) < margin, axis=2)
            bounds = np.where(crossing, (wall - local) / heading, np.inf).min(axis=2)
            step = np.maximum(np.max(np.where(inside, bounds, -np.inf), axis=0), 0.0)
            active &= step > 0.0
            if not active.any():
                break
            travelled += np.where(active, step + _EPS, 0.0)
    return np.where(travelled > 0.0, np.maximum(travelled - _EPS, 0.0), 0.0)
