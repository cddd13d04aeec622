"""The mobile manipulator of the laser experiment: grasp pose -> drive, IK, approach, close, lift.

Planning (base pose, Eq. 3 and 4, IK) sees only the laser grasp pose and the pan-tilt pose, in a
pybullet client holding nothing but the arm; the world it acts in is a second client rebuilt for
each trial from the trial's ObjectTruth. One result per grasp event, with the reason on failure.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import msgspec
import numpy as np

from producers.scenes.objects import OBJECTS
from schemas import Event, FrameTransform, JointState, ObjectTruth, RobotCommand, TrialStart, topics
from schemas.laser import LaserGrasp, LaserGraspResult

from ..base import Consumer, Output
from ..laser.transforms import checked_transform, matrix_pose, pose_matrix
from ..seeding import seeded_rng
from .execution import NAMES, Outcome, WorldRun
from .manipulator import MobileManipulator
from .planning import MobileParams, Plan, plan_grasp
from .sim import connect, disconnect

ROBOT = "mobile_manipulator"


class MobileGrasp(Consumer):
    """Executes every laser grasp instruction on a simulated mobile manipulator and reports the result."""

    name = "laser.robot"
    version = "1"
    Params = MobileParams
    inputs = (topics.TRIAL, topics.LASER_POSE, topics.TRUTH_OBJECT, topics.LASER_GRASP)
    outputs = {topics.MOBILE_COMMAND: RobotCommand, topics.MOBILE_JOINTS: JointState,
               topics.LASER_RESULT: LaserGraspResult}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None) -> None:
        super().__init__(params, files)
        self._world_from_laser: np.ndarray | None = None
        self._truth: dict[int, ObjectTruth] = {}
        self._pending: dict[int, list[LaserGrasp]] = {}
        self._planner_client: int | None = None
        self._planner: MobileManipulator | None = None
        self._world_client: int | None = None

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        if isinstance(event, FrameTransform):
            self._world_from_laser = checked_transform(event)
        elif isinstance(event, TrialStart):
            return self._flush(before=event.trial)
        elif isinstance(event, ObjectTruth):
            self._truth[event.trial] = event
            return [out for grasp in self._pending.pop(event.trial, []) for out in self._run(grasp)]
        elif isinstance(event, LaserGrasp):
            if event.found and event.trial not in self._truth:
                self._pending.setdefault(event.trial, []).append(event)
                return ()
            return self._run(event)
        return ()

    def finish(self) -> Iterable[Output]:
        outputs = self._flush(before=None)
        disconnect(self._planner_client)
        disconnect(self._world_client)
        self._planner_client = self._world_client = self._planner = None
        return outputs

    def __del__(self) -> None:
        disconnect(getattr(self, "_planner_client", None))
        disconnect(getattr(self, "_world_client", None))

    def _flush(self, before: int | None) -> list[Output]:
        """Results for waiting grasps whose trial is over and never got its object truth."""
        outputs: list[Output] = []
        for trial in sorted(t for t in self._pending if before is None or t != before):
            for grasp in self._pending.pop(trial):
                outputs.append(self._result(grasp, Outcome(reason="no object truth for this trial: no world to act in",
                                                           stage="instruction"), Plan(False), 0))
        return outputs

    def _run(self, grasp: LaserGrasp) -> list[Output]:
        t0 = grasp.header.stamp_ns
        if not grasp.found:
            return [self._result(grasp, Outcome(reason=grasp.reason, stage="instruction"),
                                 Plan(False), t0)]
        if self._world_from_laser is None:
            return [self._result(grasp, Outcome(reason="the pan-tilt pose is unknown (no laser pose event)",
                                                stage="instruction"), Plan(False), t0)]
        plan = plan_grasp(self._planning_arm(), pose_matrix(grasp.pose), self._world_from_laser, self.params)
        if not plan.found:
            return [self._result(grasp, Outcome(reason=plan.reason, stage=plan.stage), plan, t0)]
        truth = self._truth[grasp.trial]
        if truth.object_id not in OBJECTS:
            return [self._result(grasp, Outcome(reason=f"unknown object {truth.object_id!r} in the truth: no world "
                                                       "to act in", stage="instruction"), plan, t0)]
        if self._world_client is None:
            self._world_client = connect(self.params.time_step_s)
        rng = seeded_rng(self.params.seed, grasp.trial)
        outcome = WorldRun(self._world_client, self.params, truth, rng).execute(plan)
        outputs: list[Output] = []
        for c in outcome.commands:
            target = None if c.target is None else matrix_pose(c.target)
            outputs.append((topics.MOBILE_COMMAND, RobotCommand(
                header=self.header(topics.MOBILE_COMMAND, t0 + c.t_ns, c.frame), robot=ROBOT, kind=c.kind,
                trial=grasp.trial, target=target, value=c.value)))
        for s in outcome.samples:
            outputs.append((topics.MOBILE_JOINTS, JointState(
                header=self.header(topics.MOBILE_JOINTS, t0 + s.t_ns, "world"), robot=ROBOT, names=list(NAMES),
                position=s.position, velocity=s.velocity, effort=s.effort)))
        outputs.append(self._result(grasp, outcome, plan, t0 + round(outcome.duration_s * 1e9)))
        return outputs

    def _planning_arm(self) -> MobileManipulator:
        if self._planner is None:
            self._planner_client = connect(self.params.time_step_s)
            self._planner = MobileManipulator(self._planner_client)
        return self._planner

    def _result(self, grasp: LaserGrasp, outcome: Outcome, plan: Plan, stamp_ns: int) -> Output:
        ik = plan.grasp
        return topics.LASER_RESULT, LaserGraspResult(
            header=self.header(topics.LASER_RESULT, stamp_ns, "world"), trial=grasp.trial,
            object_id=grasp.object_id or (self._truth[grasp.trial].object_id if grasp.trial in self._truth else ""),
            mode=grasp.mode, success=outcome.success, reason=outcome.reason, stage=outcome.stage,
            base_travel_m=plan.travel, reach_distance_m=plan.reach_distance, max_reach_m=plan.max_reach,
            ik_position_error_m=0.0 if ik is None else ik.position_error,
            ik_orientation_error_rad=0.0 if ik is None else ik.orientation_error,
            grip_width_m=outcome.grip_width, grip_load_n=outcome.grip_load, object_lift_m=outcome.lift,
            duration_s=outcome.duration_s,
        )
