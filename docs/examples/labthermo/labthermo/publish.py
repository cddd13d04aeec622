"""``labthermo-publish``: a simulated thermometer publishing over zenoh with eventlog's Publisher."""

import argparse
import math
import random

import eventlog
from labthermo import TEMPERATURE
from labthermo.schemas import Temperature

PERIOD_NS = 100_000_000  # 10 Hz


def readings(count: int, seed: int) -> list[float]:
    """A warm-up curve with seeded noise: the same seed gives the same readings."""
    rng = random.Random(seed)
    return [round(22 + 12 * (1 - math.exp(-i / (count / 3))) + rng.gauss(0, 0.3), 3) for i in range(count)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--connect", action="append", default=[], help="zenoh endpoint (default: local recorder)")
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    with eventlog.Publisher(TEMPERATURE, Temperature, connect=args.connect) as publisher:
        publisher.wait_for_subscriber()
        for i, celsius in enumerate(readings(args.count, args.seed)):
            publisher.publish(Temperature(header=publisher.header(i * PERIOD_NS), celsius=celsius))
    print(f"published {args.count} readings on {TEMPERATURE}")


if __name__ == "__main__":
    main()
