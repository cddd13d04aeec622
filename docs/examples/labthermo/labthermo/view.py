"""How ``eventlog view`` draws the readings: a time series (the overheat events show as text)."""

import rerun as rr

from labthermo.schemas import Temperature


def temperature(topic: str, event: Temperature):
    return [(f"plots/lab/{event.sensor}/celsius", rr.Scalars(event.celsius))]


VIEWS = {Temperature.__schema__: temperature}
