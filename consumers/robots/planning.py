"""Planning the mobile grasp from the laser grasp pose alone (no ground truth).

Shintani et al. 2021, Sec. 3.6: the base moves until the gripper can reach the target, Eq. (3)
max ||R p_G(q)|| > |PT r_Obj - PT p_R|; the target is expressed in the robot frame, Eq. (4)
R r_Obj = PT T_R^-1 PT r_Obj, with R R_G = PT T_R^-1 PT R_Obj; then q = IK(R R_G, R p_G).
The planner's client holds only the arm, its base put at each candidate pose it believes in; the base starts
where the robot last reported it (its JointState's base joints).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Annotated

import msgspec
import numpy as np

from schemas.conventions.transforms import homogeneous, inverse
from schemas.laser import TrialStage
from schemas.layout import LASER_TABLE_CENTRE, LASER_TABLE_SIZE, TABLE_HEIGHT

from .arm import IkSolution
from .manipulator import MobileManipulator, finger_corners, footprint, max_reach, robot_frame

FLIP_X = np.diag([-1.0, -1.0, 1.0])
"""A two-finger gripper is symmetric by a half turn about its approach axis."""


class MobileParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Mobile grasp planning parameters. Paper figures: object about 50 cm from the robot, lift about 40 cm
    (Shintani et al. 2021, Sec. 4.1; shared/sensor-facts.md); the rest are modelling choices."""

    standoffs_m: Annotated[tuple[float, ...], msgspec.Meta(min_length=1, max_length=16)] = (0.5, 0.42, 0.58)
    bearing_step_deg: Annotated[float, msgspec.Meta(ge=0.1, le=360.0)] = 15.0
    """Base poses are tried around the target in these steps, nearest the preferred bearing first."""
    max_travel_m: Annotated[float, msgspec.Meta(gt=0.0, le=100.0)] = 4.0
    table_centre: tuple[float, float] = LASER_TABLE_CENTRE
    table_size: tuple[float, float] = LASER_TABLE_SIZE
    table_height: Annotated[float, msgspec.Meta(ge=0.0, le=5.0)] = TABLE_HEIGHT
    """The room map: the table the base must not drive into and the fingers must clear (schemas/layout.py)."""
    finger_clearance_m: Annotated[float, msgspec.Meta(ge=0.0, le=1.0)] = 0.005
    clearance_m: Annotated[float, msgspec.Meta(ge=0.0, le=1.0)] = 0.05
    pregrasp_m: Annotated[float, msgspec.Meta(ge=0.0, le=2.0)] = 0.12
    hover_m: Annotated[float, msgspec.Meta(ge=0.0, le=2.0)] = 0.1
    """The hand comes to the pre-grasp from this far above it, so it does not sweep over the table through the
    object on its way from home."""
    lift_m: Annotated[float, msgspec.Meta(gt=0.0, le=2.0)] = 0.40
    ik_position_tol_m: Annotated[float, msgspec.Meta(gt=0.0, le=1.0)] = 0.01
    ik_orientation_tol_deg: Annotated[float, msgspec.Meta(gt=0.0, le=180.0)] = 5.0
    joint_speed_radps: Annotated[float, msgspec.Meta(gt=0.0, le=100.0)] = 1.0
    approach_speed_mps: Annotated[float, msgspec.Meta(gt=0.0, le=10.0)] = 0.08
    lift_speed_mps: Annotated[float, msgspec.Meta(gt=0.0, le=10.0)] = 0.15
    trajectory_hz: Annotated[float, msgspec.Meta(gt=0.0, le=1000.0)] = 50.0
    """Points per second of the joint trajectories sent to the robot."""
    grip_force_n: Annotated[float, msgspec.Meta(gt=0.0, le=1000.0)] = 20.0
    """Finger motor force limit (the gripper's finger effort)."""
    load_threshold_n: Annotated[float, msgspec.Meta(gt=0.0, le=1000.0)] = 12.0
    """Finger motor load at which closing stops (paper Sec. 3.6: "exceeds a fixed value")."""
    min_lift_share: Annotated[float, msgspec.Meta(ge=0.0, le=1.0)] = 0.8
    """The object must rise at least this share of the lift to count as lifted: "vertically lifted the grasped
    object to a height of approximately 40 cm" (Sec. 4.1), so at least 32 cm and still held."""


@dataclass(frozen=True)
class Plan:
    """A grasp plan, or the reason there is none (``stage`` "reach" or "ik")."""

    found: bool
    reason: str = ""
    stage: TrialStage = "reach"
    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    travel: float = 0.0
    reach_distance: float = 0.0
    max_reach: float = 0.0
    grasp_in_robot: np.ndarray = field(default_factory=lambda: np.eye(4))
    grasp: IkSolution | None = None
    opening: float = 0.0
    """Pre-shape: each finger's distance from the centre before closing, m."""
    hover: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Joints with the hand ``hover_m`` above the pre-grasp, on the way there."""
    pregrasp: np.ndarray = field(default_factory=lambda: np.zeros(0))
    approach: tuple[np.ndarray, ...] = ()
    """Joint waypoints from the pre-grasp to the grasp, along z_G."""
    lift: tuple[np.ndarray, ...] = ()
    """Joint waypoints from the grasp straight up by ``lift_m``."""


def base_candidates(grasp_world: np.ndarray, params: MobileParams, start: tuple[float, float, float]
                    ) -> list[tuple[float, float, float]]:
    """Base poses to try, the start pose first (no driving), then poses around the target facing it
    at the paper's ~50 cm and the other standoffs, nearest the start first."""
    target = grasp_world[:3, 3]
    steps = int(round(180.0 / params.bearing_step_deg))
    ring = []
    for k in range(-steps + 1, steps + 1):
        bearing = math.radians(k * params.bearing_step_deg)
        for standoff in params.standoffs_m:
            x, y = target[0] + standoff * math.cos(bearing), target[1] + standoff * math.sin(bearing)
            ring.append((x, y, math.atan2(target[1] - y, target[0] - x)))
    ring.sort(key=lambda b: (round(math.hypot(b[0] - start[0], b[1] - start[1]), 9), b))
    return [start, *ring]


def clear_of_table(base: Sequence[float], params: MobileParams) -> bool:
    """Whether the platform footprint at ``base`` stays ``clearance_m`` off the table's footprint
    (separating axis test of the two rectangles: the table's axes, then the platform's)."""
    corners = footprint(base)
    half = 0.5 * np.asarray(params.table_size) + params.clearance_m
    local = corners - np.asarray(params.table_centre)
    if np.any(local.min(axis=0) >= half) or np.any(local.max(axis=0) <= -half):
        return True
    table = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half
    for axis in (corners[1] - corners[0], corners[3] - corners[0]):
        axis = axis / np.linalg.norm(axis)
        a, b = local @ axis, table @ axis
        if a.max() <= b.min() or b.max() <= a.min():
            return True
    return False


def preshape(grasp_world: np.ndarray, params: MobileParams, travel: float) -> float:
    """The widest finger opening (each, m) whose fingers stay ``finger_clearance_m`` above the table top (the
    room map) at the pre-grasp and the grasp pose; the closing axis of a slanted grasp tips one finger down."""
    rot, gp = grasp_world[:3, :3], grasp_world[:3, 3]
    lowest = gp[2] - max(0.0, params.pregrasp_m * rot[2, 2])
    floor = params.table_height + params.finger_clearance_m
    for opening in np.linspace(travel, 0.0, 61):
        if lowest + (finger_corners(opening) @ rot[2]).min() >= floor:
            return float(opening)
    return travel  # no opening clears the table: the width does not matter


def plan_grasp(arm: MobileManipulator, grasp_laser: np.ndarray, world_from_laser: np.ndarray,
               params: MobileParams, start: tuple[float, float, float]) -> Plan:
    """Choose a base pose satisfying Eq. (3), joint paths for the pre-grasp, approach and lift, and the
    pre-shape opening; ``grasp_laser`` is Gp and R_Obj (4x4) in Sigma_PT, ``start`` the base pose (x, y, yaw)."""
    grasp_world = world_from_laser @ grasp_laser
    opening = preshape(grasp_world, params, arm.spec.finger_travel)
    reach = max_reach()
    first: tuple[tuple[float, float, float], float] | None = None
    best: IkSolution | None = None
    for base, laser_from_robot, distance, travel in _reachable(grasp_laser, world_from_laser, params, reach, start):
        first = first or (base, distance)
        grasp_robot = inverse(laser_from_robot) @ grasp_laser  # Eq. (4)
        arm.drive_to(base)
        for flip in (np.eye(3), FLIP_X):
            target = homogeneous(grasp_robot[:3, :3] @ flip, grasp_robot[:3, 3])
            paths = _paths(arm, robot_frame(base) @ target, params)
            if isinstance(paths, Plan):
                return Plan(True, stage="ik", base=base, travel=travel, reach_distance=distance, max_reach=reach,
                            grasp_in_robot=target, grasp=paths.grasp, opening=opening, hover=paths.hover,
                            pregrasp=paths.pregrasp,
                            approach=paths.approach, lift=paths.lift)
            if best is None or paths.position_error < best.position_error:
                best = paths
    if first is None:
        nearest = min(distance for _, _, distance in _distances(grasp_laser, world_from_laser, params, start))
        return Plan(False, f"out of reach: no base pose clear of the table within {params.max_travel_m:.1f} m "
                           f"brings the target within {reach:.2f} m (nearest {nearest:.2f} m)", max_reach=reach)
    assert best is not None  # a reachable base pose was tried
    return Plan(False, f"IK failed: no joint solution within {params.ik_position_tol_m * 100:.0f} cm and "
                       f"{params.ik_orientation_tol_deg:.0f} deg (best {best.position_error * 100:.1f} cm, "
                       f"{math.degrees(best.orientation_error):.1f} deg)",
                stage="ik", base=first[0], max_reach=reach, reach_distance=first[1])


def _distances(grasp_laser: np.ndarray, world_from_laser: np.ndarray, params: MobileParams,
               start: tuple[float, float, float]) -> Iterator[tuple[tuple[float, float, float], np.ndarray, float]]:
    """Every candidate base pose, in the order tried, with Sigma_R in Sigma_PT and the distance
    |PT r_Obj - PT p_R| of Eq. (3)."""
    laser_from_world = inverse(world_from_laser)
    for base in base_candidates(world_from_laser @ grasp_laser, params, start):
        laser_from_robot = laser_from_world @ robot_frame(base)
        yield base, laser_from_robot, float(np.linalg.norm(grasp_laser[:3, 3] - laser_from_robot[:3, 3]))


def _reachable(grasp_laser: np.ndarray, world_from_laser: np.ndarray, params: MobileParams, reach: float,
               start: tuple[float, float, float]
               ) -> Iterator[tuple[tuple[float, float, float], np.ndarray, float, float]]:
    """The base poses satisfying Eq. (3) within the travel limit and clear of the table, in the order
    tried, each with Sigma_R in Sigma_PT, the Eq. (3) distance and the travel from the start."""
    for base, laser_from_robot, distance in _distances(grasp_laser, world_from_laser, params, start):
        travel = math.hypot(base[0] - start[0], base[1] - start[1])
        if distance < reach and travel <= params.max_travel_m and clear_of_table(base, params):
            yield base, laser_from_robot, distance, travel


def _paths(arm: MobileManipulator, target: np.ndarray, params: MobileParams) -> Plan | IkSolution:
    """Joint paths to one target (4x4, in the planner's world), or the failed IK solution that stopped them."""
    tol = (params.ik_position_tol_m, math.radians(params.ik_orientation_tol_deg))
    grasp = arm.ik(target, arm.spec.home)
    if not grasp.within(*tol):
        return grasp
    approach_axis = target[:3, 2]
    pre = homogeneous(target[:3, :3], target[:3, 3] - params.pregrasp_m * approach_axis)
    pregrasp = arm.ik(pre, grasp.q)
    if not pregrasp.within(*tol):
        return pregrasp
    up = np.array([0.0, 0.0, 1.0])
    hover = arm.ik(homogeneous(pre[:3, :3], pre[:3, 3] + params.hover_m * up), pregrasp.q, restarts=False)
    if not hover.within(*tol):
        return hover
    approach = _line(arm, pre, target[:3, 3] - pre[:3, 3], pregrasp.q, 6, tol)
    if isinstance(approach, IkSolution):
        return approach
    lift = _line(arm, target, params.lift_m * up, grasp.q, 10, tol)
    if isinstance(lift, IkSolution):
        return lift
    return Plan(True, grasp=grasp, hover=hover.q, pregrasp=pregrasp.q, approach=approach, lift=lift)


def _line(arm: MobileManipulator, start: np.ndarray, offset: np.ndarray, seed: np.ndarray, steps: int,
          tol: tuple[float, float]) -> tuple[np.ndarray, ...] | IkSolution:
    """Joint waypoints moving Sigma_G by ``offset`` in a straight line, keeping its orientation; each step's
    IK starts from the last step's solution (``seed`` solves ``start``)."""
    qs = []
    q = seed
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        solution = arm.ik(homogeneous(start[:3, :3], start[:3, 3] + s * offset), q, restarts=False)
        if not solution.within(*tol) or np.max(np.abs(solution.q - q)) > 0.5:
            return solution
        q = solution.q
        qs.append(q)
    return tuple(qs)
