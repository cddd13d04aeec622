"""A serial arm with a two-finger gripper in one pybullet client: joints, forward kinematics, iterated IK.

Gripper frame Sigma_G (Shintani et al. 2021, Sec. 3.2): origin at the centre of the fingers' grasp
part, z_G the approach along the wrist, x_G the closing axis in the fingers' plane, y_G = z_G x x_G.
Every arm here has a hand link whose y axis is the finger travel and whose z axis is the approach,
so the hand frame is R_G @ HAND_IN_G, ``tool_offset`` ahead of the hand link's origin along z_G.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from schemas.conventions.rotations import matrix_quaternion, rotation_vector
from schemas.conventions.transforms import homogeneous

Joints = Sequence[float] | np.ndarray
"""Joint values, as a list or an array."""
HAND_IN_G = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
"""The hand axes in Sigma_G: hand x = -y_G, hand y = x_G, hand z = z_G."""
IK_RESTARTS = 6
"""Seeded random start poses IK falls back on (the same ones every time: IK stays deterministic)."""
WARM_ITERATIONS = 10
"""Damped least-squares steps from a known nearby solution before pybullet's IK is asked for a start."""
FINGER_FRICTION = 1.0
"""Rubber-like finger pads."""
PAD_SPINNING_FRICTION = 0.05
"""Torsional friction of a pad (m): a pad's contact patch resists the object pivoting about the
grasp axis, which a single simulated contact point would not."""


@dataclass(frozen=True)
class ArmSpec:
    """Where an arm's parts are in its multibody."""

    arm_joints: tuple[int, ...]
    finger_joints: tuple[int, int]
    hand_link: int
    tool_offset: float
    finger_travel: float
    """Each finger's travel from the centre, m."""
    home: tuple[float, ...]
    joint_names: tuple[str, ...]
    """Arm joints, then the two fingers."""
    limits: tuple[tuple[float, float], ...] = ()
    """Arm joint limits (rad); empty to take them from the body (its URDF)."""
    max_force: tuple[float, ...] = ()
    """Arm joint motor force limits; empty to take them from the body."""


@dataclass(frozen=True)
class IkSolution:
    """Joint angles of an IK solve and how far their forward kinematics are from the target."""

    q: np.ndarray
    position_error: float
    orientation_error: float

    def within(self, position_tol: float, orientation_tol: float) -> bool:
        return self.position_error <= position_tol and self.orientation_error <= orientation_tol


class Arm:
    """One arm body: set joints, read states, forward kinematics of Sigma_G, iterated and verified IK."""

    def __init__(self, client: int, body: int, spec: ArmSpec):
        self.client, self.body, self.spec = client, body, spec
        info = [pb.getJointInfo(body, j, physicsClientId=client) for j in spec.arm_joints]
        limits = spec.limits or tuple((i[8], i[9]) for i in info)
        self.lower = np.array([lo for lo, _ in limits])
        self.upper = np.array([hi for _, hi in limits])
        self.max_force = np.array(spec.max_force or [i[10] for i in info])
        self._forces = self.max_force.tolist()
        for j, (lo, hi) in zip(spec.arm_joints, limits):
            pb.changeDynamics(body, j, jointLowerLimit=lo, jointUpperLimit=hi, physicsClientId=client)
        for j in spec.finger_joints:
            pb.changeDynamics(body, j, jointLowerLimit=0.0, jointUpperLimit=spec.finger_travel,
                              lateralFriction=FINGER_FRICTION, spinningFriction=PAD_SPINNING_FRICTION,
                              frictionAnchor=1, physicsClientId=client)
        self._restarts = tuple(np.random.default_rng(0).uniform(self.lower, self.upper, (IK_RESTARTS, len(limits))))
        self.set_arm(spec.home)
        self.set_fingers(spec.finger_travel)

    @property
    def joints(self) -> tuple[int, ...]:
        return self.spec.arm_joints + self.spec.finger_joints

    def set_base(self, position: Sequence[float], orientation: Sequence[float]) -> None:
        pb.resetBasePositionAndOrientation(self.body, list(position), list(orientation), physicsClientId=self.client)

    def set_arm(self, q: Joints) -> None:
        """Place the arm joints at ``q``, at rest (no dynamics)."""
        pb.resetJointStatesMultiDof(self.body, self.spec.arm_joints, targetValues=[[float(v)] for v in q],
                                    physicsClientId=self.client)

    def set_fingers(self, opening: float) -> None:
        """Place both fingers ``opening`` from the centre, at rest (no dynamics)."""
        pb.resetJointStatesMultiDof(self.body, self.spec.finger_joints, targetValues=[[float(opening)]] * 2,
                                    physicsClientId=self.client)

    def set_state(self, positions: Joints, velocities: Joints) -> None:
        """Place the arm and finger joints (``joints`` order) at ``positions``, moving at ``velocities``."""
        pb.resetJointStatesMultiDof(self.body, self.joints, targetValues=[[float(p)] for p in positions],
                                    targetVelocities=[[float(v)] for v in velocities], physicsClientId=self.client)

    def inverse_dynamics(self, positions: Joints, velocities: Joints, accelerations: Joints) -> list[float]:
        """Joint torques and finger forces (``joints`` order) that give the arm these accelerations at these
        positions and velocities, gravity included (a fixed base)."""
        return list(pb.calculateInverseDynamics(self.body, list(positions), list(velocities), list(accelerations),
                                                physicsClientId=self.client))

    def hold(self, q: Joints) -> None:
        """Position-control the arm joints towards ``q`` at their force limits."""
        pb.setJointMotorControlArray(self.body, self.spec.arm_joints, pb.POSITION_CONTROL, targetPositions=list(q),
                                     forces=self._forces, physicsClientId=self.client)

    def hold_fingers(self, opening: float, force: float) -> None:
        """Position-control both fingers to ``opening`` from the centre."""
        pb.setJointMotorControlArray(self.body, self.spec.finger_joints, pb.POSITION_CONTROL,
                                     targetPositions=[opening] * 2, forces=[force] * 2, physicsClientId=self.client)

    def squeeze(self, speed: float, force: float) -> None:
        """Drive both fingers closed at ``speed`` with at most ``force``: a stalled motor keeps pushing."""
        pb.setJointMotorControlArray(self.body, self.spec.finger_joints, pb.VELOCITY_CONTROL,
                                     targetVelocities=[-speed] * 2, forces=[force] * 2, physicsClientId=self.client)

    def fingers(self) -> tuple[list[float], list[float]]:
        """Both fingers' openings and motor loads."""
        states = pb.getJointStates(self.body, self.spec.finger_joints, physicsClientId=self.client)
        return [s[0] for s in states], [abs(s[3]) for s in states]

    def arm_q(self) -> np.ndarray:
        states = pb.getJointStates(self.body, self.spec.arm_joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def joint_states(self) -> tuple[list[float], list[float], list[float]]:
        """Positions, velocities and motor efforts of the arm and finger joints, in ``joint_names`` order."""
        states = pb.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return [s[0] for s in states], [s[1] for s in states], [s[3] for s in states]

    def tool_pose(self) -> np.ndarray:
        """Sigma_G in the world as a 4x4 transform (forward kinematics of the current joints)."""
        state = pb.getLinkState(self.body, self.spec.hand_link, computeForwardKinematics=True,
                                physicsClientId=self.client)
        hand = np.array(pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return homogeneous(hand @ HAND_IN_G.T, np.array(state[4]) + self.spec.tool_offset * hand[:, 2])

    def fk(self, q: Joints) -> np.ndarray:
        """Sigma_G in the world for joint angles ``q`` (leaves the arm at ``q``)."""
        self.set_arm(q)
        return self.tool_pose()

    def ik(self, target: np.ndarray, seed: Joints, iterations: int = 60, restarts: bool = True) -> IkSolution:
        """Joint angles putting Sigma_G at the 4x4 world ``target``, checked with forward kinematics.

        pybullet's IK (null space towards ``seed``) gives a start, damped least squares on the tool
        Jacobian refines it; when that does not converge, the same is tried from the home pose, from
        the home pose turned towards the target, then from a fixed set of seeded random poses. With
        ``restarts`` False the seed is a known solution near the target (small steps, as in
        teleoperation): damped least squares starts from the seed itself, and only when that does not
        converge within WARM_ITERATIONS steps is pybullet's IK asked, without the restarts.
        The best solution is returned with its position and orientation errors.
        """
        start_q = np.array(seed, dtype=float)
        best: IkSolution | None = None
        if not restarts:
            best = self._refine(target, start_q, WARM_ITERATIONS)
            if _converged(best):
                return best
        starts = [start_q]
        if restarts:
            starts += [np.array(self.spec.home), self._facing(target), *self._restarts]
        for start in starts:
            solution = self._refine(target, self._pybullet_ik(target, start), iterations)
            if best is None or _cost(solution) < _cost(best):
                best = solution
            if _converged(best):
                break
        assert best is not None  # there is always at least one start
        return best

    def _facing(self, target: np.ndarray) -> np.ndarray:
        """The home pose with the first joint turned towards the target."""
        _, orientation = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        local = np.array(pb.getMatrixFromQuaternion(orientation)).reshape(3, 3).T @ (target[:3, 3] - self.base_origin())
        q = np.array(self.spec.home)
        q[0] = np.clip(np.arctan2(local[1], local[0]), self.lower[0], self.upper[0])
        return q

    def _pybullet_ik(self, target: np.ndarray, seed: np.ndarray) -> np.ndarray:
        rot = target[:3, :3] @ HAND_IN_G
        travel = [self.spec.finger_travel] * 2
        self.set_arm(seed)
        q = pb.calculateInverseKinematics(
            self.body, self.spec.hand_link, (target[:3, 3] - self.spec.tool_offset * rot[:, 2]).tolist(),
            matrix_quaternion(rot), lowerLimits=self.lower.tolist() + [0.0, 0.0],
            upperLimits=self.upper.tolist() + travel, jointRanges=(self.upper - self.lower).tolist() + travel,
            restPoses=seed.tolist() + travel, maxNumIterations=100, residualThreshold=1e-6,
            physicsClientId=self.client)
        return np.clip(np.array(q[:len(self.spec.arm_joints)]), self.lower, self.upper)

    def _refine(self, target: np.ndarray, q: np.ndarray, iterations: int, damping: float = 1e-3) -> IkSolution:
        """Damped least squares on the 6 x n tool Jacobian, within the joint limits: the best of ``q`` and the
        ``iterations`` steps from it (fewer once one is within 1e-5 m and 1e-4 rad)."""
        n = len(self.spec.arm_joints)
        position, rot = target[:3, 3], target[:3, :3]
        regularised = damping**2 * np.eye(6)
        best: IkSolution | None = None
        for step in range(iterations + 1):
            reached = self.fk(q)
            solution = IkSolution(q, float(np.linalg.norm(reached[:3, 3] - position)),
                                  orientation_error(reached[:3, :3], rot))
            if best is None or _cost(solution) < _cost(best):
                best = solution
            if step == iterations or (best.position_error < 1e-5 and best.orientation_error < 1e-4):
                break
            error = np.concatenate([position - reached[:3, 3], rotation_vector(rot @ reached[:3, :3].T)])
            positions = [s[0] for s in pb.getJointStates(self.body, self.joints, physicsClientId=self.client)]
            zeros = [0.0] * len(positions)
            linear, angular = pb.calculateJacobian(self.body, self.spec.hand_link, [0.0, 0.0, self.spec.tool_offset],
                                                   positions, zeros, zeros, physicsClientId=self.client)
            jac = np.vstack([np.array(linear)[:, :n], np.array(angular)[:, :n]])
            q = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + regularised, error), self.lower, self.upper)
        assert best is not None  # the loop runs at least once
        return best

    def base_origin(self) -> np.ndarray:
        """The origin of the arm's first joint frame in the world (Sigma_R for the mobile arm)."""
        return np.array(pb.getLinkState(self.body, self.spec.arm_joints[0], computeForwardKinematics=True,
                                        physicsClientId=self.client)[4])


def min_jerk_rates(tau: float | np.ndarray) -> tuple[float | np.ndarray, float | np.ndarray, float | np.ndarray]:
    """Progress of a minimum-jerk motion (Flash & Hogan 1985) at normalised time ``tau`` (a float or an array of
    them): 0 before the start, 1 after the end; and its first and second derivatives with respect to ``tau``."""
    tau = np.clip(tau, 0.0, 1.0) if isinstance(tau, np.ndarray) else min(1.0, max(0.0, tau))
    t2 = tau * tau
    progress = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    return progress, 30.0 * t2 * (1.0 - tau) ** 2, 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2)


def orientation_error(a: np.ndarray, b: np.ndarray) -> float:
    """The angle (rad) of the rotation between two rotation matrices."""
    cos = 0.5 * (np.trace(a.T @ b) - 1.0)
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def _converged(solution: IkSolution) -> bool:
    """Close enough that no other start is tried."""
    return solution.position_error < 1e-3 and solution.orientation_error < 1e-2


def _cost(solution: IkSolution) -> float:
    return solution.position_error + 0.1 * solution.orientation_error
