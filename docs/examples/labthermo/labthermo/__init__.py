"""A lab thermometer as an eventlog plugin: schemas, a publisher, a consumer and a view hook."""

TEMPERATURE = "eventlog/lab/thermo/temperature"
OVERHEAT = "eventlog/lab/thermo/overheat"
