"""A simulated robot's driver: command events in, its reported state out, on the simulated clock.

A driver has the shape of a consumer (``inputs``, ``outputs``, ``on_event``, ``finish``) so the runtime can put
it on the bus or in a replay, but it is hardware: it acts in the simulated world (which only producers build)
and reports what the robot measured. A command it cannot execute is refused with a RobotFault, then the trial's
task ends with a TaskResult saying so; the robot takes the next trial's commands as usual.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Iterable
from typing import ClassVar

from schemas import Event, GripperCommand, RobotFault, TaskResult
from schemas.conventions.clock import Stamper
from schemas.robot import TaskStage

Output = tuple[str, Event]
CLOSED = 0.001
"""Finger opening (m, each) at which a gripper counts as closed on nothing."""


class Driver(ABC):
    """Base of the simulated robots; subclasses set the class attributes, ``on_event`` and ``finish``."""

    name: ClassVar[str]
    robot: ClassVar[str]
    inputs: ClassVar[tuple[str, ...]]
    outputs: ClassVar[dict[str, type[Event]]]
    fault_topic: ClassVar[str]
    result_topic: ClassVar[str]

    def __init__(self, seed: int = 0) -> None:
        self.seed = seed
        self.stamper = Stamper()
        self.done: set[int] = set()
        """Trials whose task has ended: their further commands are dropped."""

    @abstractmethod
    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        """Take one command, trial marker or world event; return the robot's reports."""

    def finish(self) -> Iterable[Output]:
        return ()

    def refuse(self, command: Event, trial: int, reason: str, stamp_ns: int, duration_s: float = 0.0) -> list[Output]:
        """A RobotFault for ``command``, and the end of the trial's task."""
        fault = RobotFault(header=self.stamper.header(self.fault_topic, stamp_ns), robot=self.robot, trial=trial,
                           command=type(command).__schema__, reason=reason)
        return [(self.fault_topic, fault),
                self.result(trial, stamp_ns, False, "fault", f"refused {type(command).__name__}: {reason}",
                            duration_s=duration_s)]

    def result(self, trial: int, stamp_ns: int, success: bool, stage: TaskStage, reason: str = "",
               **fields: float) -> Output:
        """The trial's TaskResult; the trial's task is over."""
        self.done.add(trial)
        return self.result_topic, TaskResult(header=self.stamper.header(self.result_topic, stamp_ns, "world"),
                                             robot=self.robot, trial=trial, success=success, stage=stage,
                                             reason=reason, **fields)


def gripper_problem(command: GripperCommand, finger_travel: float) -> str:
    """Why a gripper whose fingers each travel ``finger_travel`` cannot take ``command`` ('' when it can)."""
    values = (command.position, command.max_effort, command.stop_load_n, command.settle_s)
    if not all(math.isfinite(v) for v in values) or command.max_effort <= 0.0 or command.stop_load_n < 0.0 \
            or not 0.0 <= command.settle_s <= 60.0:
        return "the gripper command's effort (above 0), stop load (at least 0) and settle time (0-60 s) must be finite"
    if not 0.0 <= command.position <= 2 * finger_travel + 1e-9:
        return f"opening {command.position} m is outside [0, {2 * finger_travel:.2f}] m"
    return ""
