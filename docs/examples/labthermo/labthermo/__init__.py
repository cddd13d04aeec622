"""A lab thermometer as an eventlog plugin: schemas, a publisher, a consumer and a view hook."""

TEMPERATURE = "lab/thermo/temperature"
OVERHEAT = "lab/thermo/overheat"
