"""Skip reports shared by the teach consumers: bad input becomes an event, never an exception."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import msgspec

from schemas import TrialStart, topics
from schemas.teach import TeachSkip, skipped_topic

from ..base import Consumer, Output


class TeachConsumer(Consumer):
    """A teach consumer: tracks the current trial and reports unusable inputs on its skip topic."""

    skip_topic: ClassVar[str]

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            cls.skip_topic = skipped_topic(cls.name)
            cls.outputs = {**cls.outputs, cls.skip_topic: TeachSkip}

    def __init__(self, params: msgspec.Struct | None = None, files: Mapping[str, bytes] | None = None):
        super().__init__(params, files)
        self.trial = -1
        self.trial_stamp_ns = 0
        self.teach_trials = 0

    def start_trial(self, event: TrialStart) -> None:
        """Remember which trial the following events belong to; -1 for a trial of another
        scenario, whose events the teach consumers leave alone."""
        self.trial = event.trial if event.scenario == "teach" else -1
        self.teach_trials += event.scenario == "teach"
        self.trial_stamp_ns = event.header.stamp_ns

    def trial_left_out(self, event: TrialStart) -> list[Output]:
        """The skip report of a teach trial numbered below 0 (-1 and below mark events outside any
        teach trial, so the consumers leave that trial's events out); none for other trials."""
        if event.scenario != "teach" or event.trial >= 0:
            return []
        return [self.skip(topics.TRIAL, "the trial number is negative, the teach consumers leave the trial's "
                                        "events out", event.header.stamp_ns, event.trial)]

    def skip(self, topic: str, reason: str, stamp_ns: int, trial: int | None = None) -> Output:
        """A skip report naming the trial and the topic of the input that could not be used."""
        t = self.trial if trial is None else trial
        return self.skip_topic, TeachSkip(header=self.header(self.skip_topic, stamp_ns), consumer=self.name,
                                          trial=t, topic=topic, reason=f"trial {t}, {topic}: {reason}")
