"""Per-object grasp success of the laser experiment, beside the paper's figures (Shintani et al. 2021).

The session gives each object's trials in order, the ideal user (the system developer of Sec. 4.2)
first, then the simulated users (the test subjects of Sec. 4.3); see producers/laser_session.py.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Literal

import msgspec

from schemas import Event, Header, TrialStart, topics
from schemas.laser import LaserEvaluation, LaserGraspResult, ObjectSuccess

from ..base import Consumer, Output

PAPER_DEVELOPER = {**{o: 1.0 for o in "ABCDEFGHIJK"}, "L": 0.0}
"""Sec. 4.2: the developer grasped every object but L (the gripper tip hit the base: emergency stop)."""
PAPER_DEVELOPER_RATE = 11 / 12
PAPER_SUBJECTS = {"C": 0.875, "A": 0.625, "F": 0.75, "G": 1.0, "K": 0.875, "J": 0.75}
"""Sec. 4.3.2: eight test subjects on C, A, F, G, K, J."""
PAPER_SUBJECTS_RATE = 0.781
"""Sec. 4.3.2: "The overall grasping success rate was 78.1%"."""
NO_RESULT = "no drag: the trial gave no grasp result"


class EvaluationParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    ideal_trials_per_object: int = 1
    """How many of each object's first trials are the ideal user's."""


def failure_kind(reason: str) -> str:
    """The kind of a failure: its reason up to the first colon (the rest gives the numbers)."""
    return reason.split(":", 1)[0].strip()


def summarise(population: Literal["developer", "subjects"], outcomes: Sequence[tuple[str, bool, str]],
              header: Header) -> LaserEvaluation:
    """The evaluation of (object_id, success, reason) outcomes, objects in first-seen order; failures are
    counted by kind."""
    paper = PAPER_DEVELOPER if population == "developer" else PAPER_SUBJECTS
    by_object: dict[str, list[tuple[bool, str]]] = defaultdict(list)
    for object_id, success, reason in outcomes:
        by_object[object_id].append((success, reason))
    objects = []
    for object_id, runs in by_object.items():
        wins = sum(ok for ok, _ in runs)
        failures = Counter(failure_kind(reason) for ok, reason in runs if not ok)
        objects.append(ObjectSuccess(object_id=object_id, trials=len(runs), successes=wins, rate=wins / len(runs),
                                     failures=dict(sorted(failures.items())), paper_rate=paper.get(object_id)))
    successes = sum(o.successes for o in objects)
    return LaserEvaluation(
        header=header, population=population, trials=len(outcomes), successes=successes,
        rate=successes / len(outcomes) if outcomes else 0.0, objects=objects,
        paper_rate=_paper_rate(population, [o.object_id for o in objects]),
    )


def _paper_rate(population: str, object_ids: Sequence[str]) -> float:
    """The developer's rate over the objects run (11/12 over all twelve); the subjects' reported 78.1%
    (the paper's overall figure, not the mean of its per-object rates, which is 72.9%)."""
    if population == "subjects":
        return PAPER_SUBJECTS_RATE
    known = [PAPER_DEVELOPER[o] for o in object_ids if o in PAPER_DEVELOPER]
    return sum(known) / len(known) if known else PAPER_DEVELOPER_RATE


class LaserEvaluationConsumer(Consumer):
    """Collects each trial's object and result; at the end, one evaluation per population."""

    name = "laser.evaluation"
    version = "1"
    Params = EvaluationParams
    params: EvaluationParams
    inputs = (topics.TRIAL, topics.LASER_RESULT)
    outputs = {topics.LASER_EVALUATION: LaserEvaluation}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None) -> None:
        super().__init__(params, files)
        self._objects: dict[int, str] = {}
        self._results: dict[int, LaserGraspResult] = {}
        self._last_ns = 0

    def on_event(self, topic: str, event: Event) -> Iterable[Output]:
        self._last_ns = max(self._last_ns, event.header.stamp_ns)
        if isinstance(event, TrialStart) and event.scenario == "laser":
            self._objects[event.trial] = event.object_id
        elif isinstance(event, LaserGraspResult):
            self._results[event.trial] = event
            self._objects.setdefault(event.trial, event.object_id)
        return ()

    def finish(self) -> Iterable[Output]:
        populations: dict[Literal["developer", "subjects"], list[tuple[str, bool, str]]] = {"developer": [],
                                                                                          "subjects": []}
        seen: Counter[str] = Counter()
        for trial in sorted(self._objects):
            object_id = self._objects[trial]
            result = self._results.get(trial)
            outcome = (object_id, False, NO_RESULT) if result is None else (object_id, result.success, result.reason)
            ideal = seen[object_id] < self.params.ideal_trials_per_object
            populations["developer" if ideal else "subjects"].append(outcome)
            seen[object_id] += 1
        return [(topics.LASER_EVALUATION,
                 summarise(name, outcomes, self.header(topics.LASER_EVALUATION, self._last_ns)))
                for name, outcomes in populations.items() if outcomes]
