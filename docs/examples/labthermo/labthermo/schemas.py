"""The thermometer's events: msgspec Structs registered by schema name (their JSON schema is generated)."""

from eventlog import Event


class Temperature(Event, kw_only=True):
    """One reading of the thermometer."""

    __schema__ = "labthermo.Temperature"
    celsius: float
    sensor: str = "bench"


class Overheat(Event, kw_only=True):
    """The temperature rose above the threshold and stayed there for ``readings`` readings."""

    __schema__ = "labthermo.Overheat"
    celsius: float
    readings: int
