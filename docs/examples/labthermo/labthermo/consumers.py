"""A deterministic consumer: overheating episodes from the temperature readings."""

from collections.abc import Iterable

import msgspec

from eventlog import Consumer, Output
from labthermo import OVERHEAT, TEMPERATURE
from labthermo.schemas import Overheat, Temperature


class OverheatParams(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    threshold_c: float = 30.0
    min_readings: int = 3


class OverheatDetector(Consumer):
    """One ``Overheat`` when ``min_readings`` readings in a row are above ``threshold_c``."""

    name = "labthermo.overheat"
    version = "1"
    Params = OverheatParams
    inputs = (TEMPERATURE,)
    outputs = {OVERHEAT: Overheat}

    def __init__(self, params=None, files=None):
        super().__init__(params, files)
        self._above = 0

    def on_event(self, topic: str, event: Temperature) -> Iterable[Output]:
        self._above = self._above + 1 if event.celsius > self.params.threshold_c else 0
        if self._above == self.params.min_readings:
            yield OVERHEAT, Overheat(header=self.header(OVERHEAT, event.header.stamp_ns), celsius=event.celsius,
                                     readings=self._above)
