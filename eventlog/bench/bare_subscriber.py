"""A bare zenoh subscriber that only counts samples: the ceiling of any Python recorder on this bus (issue 18.1).

``python -m eventlog.bench.bare_subscriber ENDPOINT COUNT [TIMEOUT_S]`` listens on ENDPOINT, subscribes to every key
a recorder takes (``eventlog/**``), writes one line on stderr once subscribed, and prints ``done`` on stdout and
exits 0 at the COUNT-th sample, or exits 1 with the count seen after TIMEOUT_S (default 60) without them.
"""

from __future__ import annotations

import itertools
import sys
import threading

from eventlog.bus.session import KEY_ROOT, open_session


def count_samples(endpoint: str, expected: int, timeout_s: float) -> int:
    """Samples seen on ``KEY_ROOT`` through a session listening on ``endpoint``, up to ``expected``."""
    counter = itertools.count(1)  # next() is atomic under the GIL: no lock in the callback
    seen = 0
    done = threading.Event()

    def on_sample(_sample: object) -> None:
        nonlocal seen
        seen = next(counter)
        if seen == expected:
            done.set()

    session = open_session([endpoint])
    try:
        subscriber = session.declare_subscriber(KEY_ROOT, on_sample)
        sys.stderr.write(f"counting samples on {KEY_ROOT} at {endpoint}\n")
        sys.stderr.flush()
        done.wait(timeout_s)
        subscriber.undeclare()
    finally:
        session.close()
    return seen


def main(argv: list[str]) -> int:
    endpoint, expected = argv[0], int(argv[1])
    seen = count_samples(endpoint, expected, float(argv[2]) if len(argv) > 2 else 60.0)
    if seen < expected:
        sys.stderr.write(f"saw {seen} of {expected} samples\n")
        return 1
    sys.stdout.write("done\n")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
