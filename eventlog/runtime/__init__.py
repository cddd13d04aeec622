"""The runtime: consumers over logs (replay) and live, scenarios recorded over the bus, diff, goldens."""
