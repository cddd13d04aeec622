"""The two experiments as event streams: producers wired to the consumers that answer them live.

In the teach scenario the simulated user starts from the robot's proposed grasp, so each trial's
sensor events go through the same lapel and baseline consumers that replay runs, and their
proposal is handed back to the producer.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass

from consumers.teach import Proposer
from eventlog.errors import EventlogError
from eventlog.runtime.consumer_specs import specs_for
from schemas import Event, GraspPoint, TrialStart

SCENARIOS = ("teach", "laser")
FIELDS = {"teach": ("trials", "buttons", "frames_per_trial"), "laser": ("users",)}
"""The arguments each scenario takes (the laser scenario runs every object A-L, so no trial count)."""


@dataclass(frozen=True)
class ScenarioArgs:
    """What a scenario run is made from; recorded whole in the file's ``session`` metadata."""

    scenario: str
    seed: int
    trials: int = 10
    buttons: int = 2
    users: int = 0
    frames_per_trial: int = 3

    @classmethod
    def from_options(cls, scenario: str, seed: int, given: dict[str, int | None]) -> ScenarioArgs:
        """Arguments from command-line options; one that the scenario does not take is refused."""
        if scenario in FIELDS:
            wrong = [f"--{k}" for k, v in given.items() if v is not None and k not in FIELDS[scenario]]
            if wrong:
                raise EventlogError(f"the {scenario} scenario does not take {', '.join(wrong)}")
        return cls(scenario, seed, **{k: v for k, v in given.items() if v is not None})

    def check(self) -> None:
        """Refuse arguments out of range with a one-line error."""
        if self.scenario not in SCENARIOS:
            raise EventlogError(f"unknown scenario {self.scenario!r} (known: {', '.join(SCENARIOS)})")
        if self.trials < 1:
            raise EventlogError(f"--trials must be at least 1, not {self.trials}")
        if self.seed < 0 or self.seed >= 2**63:
            raise EventlogError(f"--seed must be an integer from 0 to 2^63-1, not {self.seed}")
        if self.scenario == "teach" and self.buttons not in (1, 2):
            raise EventlogError(f"--buttons must be 1 or 2, not {self.buttons}")
        if self.users < 0:
            raise EventlogError(f"--users must be >= 0, not {self.users}")

    def metadata(self) -> dict[str, object]:
        """The arguments of this scenario, for the ``session`` metadata."""
        return {k: v for k, v in asdict(self).items() if k in FIELDS[self.scenario]}


def baseline_proposer() -> Callable[[Sequence[tuple[str, Event]]], GraspPoint]:
    """``propose(trial_events)``: the robot's baseline grasp, by the replay's own lapel and baseline consumers.

    The lapel model is the file the ``teach.lapel`` parameters name, read here by the shell.
    """
    lapel = specs_for(["teach.lapel"], {})[0]
    proposer = Proposer(lapel.files["model"], lapel.params)

    def propose(events: Sequence[tuple[str, Event]]) -> GraspPoint:
        proposal = proposer(events)
        if proposal is None:
            trial = next((e.trial for _, e in events if isinstance(e, TrialStart)), -1)
            raise EventlogError(f"the baseline consumers proposed no grasp for teach trial {trial}")
        return proposal

    return propose


def scenario_events(args: ScenarioArgs) -> Iterator[tuple[str, Event]]:
    """The events of one scenario run, in stamp order."""
    args.check()
    if args.scenario == "teach":
        from producers.teach import teach_session

        return teach_session(args.seed, args.trials, args.buttons, baseline_proposer(),
                             frames_per_trial=args.frames_per_trial)
    from producers.laser_session import laser_session

    return laser_session(args.seed, users=args.users)
