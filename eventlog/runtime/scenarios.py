"""The two experiments as event streams: producers wired to the consumers that answer them live.

In the teach scenario the simulated user starts from the robot's proposed grasp, so each trial's
sensor events go through the same lapel and baseline consumers that replay runs, and their
proposal is handed back to the producer. Recorded, a scenario closes its loop over the bus: the robot's
planner and every consumer upstream of it run live, the simulated robot takes their commands, and the
producers wait for the robot (eventlog/runtime/recording.py).

Producers run on simulated time from 0; their stamps reach the bus as UTC, the session's start
(``ScenarioArgs.start_ns``, fixed when it is recorded and kept in its metadata) plus simulated time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import msgspec

from consumers import CONSUMERS
from consumers.teach import Proposer
from consumers.teach.lapel import LapelParams
from eventlog.bus.session import ZenohArgs
from eventlog.errors import EventlogError
from eventlog.runtime.consumer_specs import specs_for
from eventlog.runtime.recording import LiveLoop, RobotGate, SessionReport, record_session
from eventlog.runtime.robots import drivers_for
from producers.scenes.objects import OBJECTS
from producers.sync import RobotSync
from schemas import Event, GraspPoint, TrialStart, topics
from schemas.conventions.clock import iso_utc, utc_ns
from schemas.conventions.rng import MAX_SEED

SCENARIOS = ("teach", "laser")
MAX_SIMULATED = 10_000
"""The most trials or users one scenario simulates."""
FIELDS = {"teach": ("trials", "buttons", "frames_per_trial", "full_rate"), "laser": ("users", "objects")}
"""The arguments each scenario takes (the laser scenario's trials are its objects and users, so no trial count)."""
ALL_OBJECTS = "".join(OBJECTS)
"""The laser scenario's objects by default: the paper's twelve, A to L."""
ROBOT_LOOPS = {"laser": ("laser.planner", topics.MOBILE_JOINTS, topics.LASER_RESULT),
               "teach": ("teach.arm", topics.TEACH_ARM_JOINTS, topics.TEACH_ARM_RESULT)}
"""Per scenario: the robot's planner, the robot state a trial waits for at its start, the topic saying it is done."""
_ADDED_LATER: dict[str, object] = {"full_rate": False, "objects": ALL_OBJECTS}
"""Arguments the session metadata names only when they are not these defaults (sessions before them had none)."""
LATEST_START = datetime(2200, 1, 1, tzinfo=UTC)
"""Stamps stay well inside int64 nanoseconds (up to 2262), which viewers' timelines use."""


@dataclass(frozen=True)
class ScenarioArgs:
    """What a scenario run is made from; recorded whole in the file's ``session`` metadata."""

    scenario: str
    seed: int
    trials: int = 10
    buttons: int = 2
    users: int = 0
    frames_per_trial: int = 3
    full_rate: bool = False
    """Teach: the Kinect at 30 Hz for the whole trial (and the Leap at its rate), as a real session records."""
    objects: str = ALL_OBJECTS
    """Laser: the objects dragged, in this order (letters of the paper's A-L; each placed by its index here)."""
    start_ns: int = field(default_factory=time.time_ns)
    """UTC nanoseconds of simulated time 0: now, unless the session is recorded at a given start."""

    @classmethod
    def from_options(cls, scenario: str, seed: int, given: dict[str, int | bool | str | None],
                     start_ns: int | None = None) -> ScenarioArgs:
        """Arguments from command-line options; one that the scenario does not take is refused."""
        if scenario in FIELDS:
            wrong = ["--" + k.replace("_", "-") for k, v in given.items()
                     if v is not None and k not in FIELDS[scenario]]
            if wrong:
                raise EventlogError(f"the {scenario} scenario does not take {', '.join(wrong)}")
        options = {k: v for k, v in given.items() if v is not None}
        if start_ns is not None:
            options["start_ns"] = start_ns
        return cls(scenario, seed, **options)  # type: ignore[arg-type]  # each option has its field's type

    def check(self) -> None:
        """Refuse arguments out of range with a one-line error."""
        if self.scenario not in SCENARIOS:
            raise EventlogError(f"unknown scenario {self.scenario!r} (known: {', '.join(SCENARIOS)})")
        if self.trials < 1:
            raise EventlogError(f"--trials must be at least 1, not {self.trials}")
        if not 0 <= self.seed <= MAX_SEED:
            raise EventlogError(f"--seed must be an integer from 0 to 2^63-1, not {self.seed}")
        if self.scenario == "teach" and self.buttons not in (1, 2):
            raise EventlogError(f"--buttons must be 1 or 2, not {self.buttons}")
        if self.users < 0:
            raise EventlogError(f"--users must be >= 0, not {self.users}")
        unknown = sorted(set(self.objects) - set(ALL_OBJECTS))
        if not self.objects or unknown or len(set(self.objects)) < len(self.objects):
            raise EventlogError(f"--objects must be distinct letters of {ALL_OBJECTS} (the paper's objects), "
                                f"not {self.objects!r}")
        for name, value in (("--trials", self.trials), ("--users", self.users)):
            if value > MAX_SIMULATED:
                raise EventlogError(f"{name} must be at most {MAX_SIMULATED} (a resource limit: each is simulated "
                                    f"in full), not {value}")
        if not 0 <= self.start_ns < utc_ns(LATEST_START):
            raise EventlogError(f"--start-time must be from 1970-01-01 to {LATEST_START:%Y-%m-%d} UTC, "
                                f"not {self.start_ns} ns")

    def metadata(self) -> dict[str, object]:
        """The arguments of this scenario and its start (UTC ns and ISO 8601), for the ``session`` metadata."""
        return {**{k: v for k, v in asdict(self).items()
                   if k in FIELDS[self.scenario] and v != _ADDED_LATER.get(k)},  # sessions before them had none
                "start_ns": self.start_ns, "start_time": iso_utc(self.start_ns)}


def parse_start_time(text: str) -> int:
    """``--start-time``: integer UTC nanoseconds, or an ISO 8601 date and time (UTC unless it names an offset)."""
    if text.strip().isdigit():
        return int(text)
    try:
        moment = datetime.fromisoformat(text.strip())
    except ValueError:
        raise EventlogError(f"--start-time must be ISO 8601 (e.g. 2026-12-19T18:00:00Z) or UTC nanoseconds, "
                            f"not {text!r}") from None
    return utc_ns(moment if moment.tzinfo is not None else moment.replace(tzinfo=UTC))


def at_start(events: Iterable[tuple[str, Event]], start_ns: int) -> Iterator[tuple[str, Event]]:
    """The events with their header stamps moved from simulated time to UTC: ``start_ns`` + simulated stamp."""
    for topic, event in events:
        header = msgspec.structs.replace(event.header, stamp_ns=start_ns + event.header.stamp_ns)
        yield topic, msgspec.structs.replace(event, header=header)


def baseline_proposer() -> Callable[[Sequence[tuple[str, Event]]], GraspPoint]:
    """``propose(trial_events)``: the robot's baseline grasp, by the replay's own lapel and baseline consumers.

    The lapel model is the file the ``teach.lapel`` parameters name, read here by the shell.
    """
    lapel = specs_for(["teach.lapel"], {})[0]
    assert isinstance(lapel.params, LapelParams)
    proposer = Proposer(lapel.files["model"], lapel.params)

    def propose(events: Sequence[tuple[str, Event]]) -> GraspPoint:
        proposal = proposer(events)
        if proposal is None:
            trial = next((e.trial for _, e in events if isinstance(e, TrialStart)), -1)
            raise EventlogError(f"the baseline consumers proposed no grasp for teach trial {trial}")
        return proposal

    return propose


def scenario_events(args: ScenarioArgs, robot: RobotSync | None = None) -> Iterator[tuple[str, Event]]:
    """The events of one scenario run, in stamp order, stamped in UTC from ``args.start_ns`` (waiting for the
    ``robot``, whose stamps are UTC too, between trials when given)."""
    args.check()
    sync = None if robot is None else _SimulatedTime(robot, args.start_ns)
    if args.scenario == "teach":
        from producers.teach import teach_session

        return at_start(teach_session(args.seed, args.trials, args.buttons, baseline_proposer(),
                                      frames_per_trial=args.frames_per_trial, robot=sync, full_rate=args.full_rate),
                        args.start_ns)
    from producers.laser_session import laser_session

    return at_start(laser_session(args.seed, args.objects, users=args.users, robot=sync), args.start_ns)


@dataclass(frozen=True)
class _SimulatedTime:
    """A robot gate seen from the producers, which run on simulated time from 0."""

    robot: RobotSync
    start_ns: int

    def ready(self, stamp_ns: int) -> None:
        self.robot.ready(self.start_ns + stamp_ns)

    def done(self, trial: int) -> int:
        return self.robot.done(trial) - self.start_ns


def upstream(name: str) -> list[str]:
    """A consumer and every consumer whose outputs it needs, directly or through others."""
    writers = {t: n for n, cls in CONSUMERS.items() for t in cls.outputs}
    chosen, todo = set(), [name]
    while todo:
        current = todo.pop()
        if current not in chosen:
            chosen.add(current)
            todo += [writers[t] for t in CONSUMERS[current].inputs if t in writers]
    return sorted(chosen)


def live_loop(args: ScenarioArgs) -> LiveLoop:
    """The robot loop of a scenario: its planner and what feeds it live, its simulated robot, the gate."""
    planner, state_topic, done_topic = ROBOT_LOOPS[args.scenario]
    specs = specs_for(upstream(planner), {})
    drivers = drivers_for([s.cls for s in specs], args.seed)
    commands = {t for d in drivers for t in d.inputs} & set(CONSUMERS[planner].outputs)
    return LiveLoop(specs, drivers, RobotGate(state_topic, done_topic), frozenset(commands | {done_topic}))


def record_scenario(args: ScenarioArgs, output: Path, *, realtime: bool = False, zenoh_args: ZenohArgs | None = None,
                    stop: threading.Event | None = None) -> SessionReport:
    """Record a scenario over zenoh with its robot loop closed live (see ``record_session`` for the options)."""
    args.check()
    loop = live_loop(args)
    return record_session(scenario_events(args, loop.gate), output, scenario=args.scenario, seed=args.seed,
                          extra=args.metadata(), realtime=realtime, zenoh_args=zenoh_args, stop=stop, loop=loop)
