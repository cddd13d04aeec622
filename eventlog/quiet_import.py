"""Importing a module that prints on the C level (pybullet's build banner) without the noise."""

from __future__ import annotations

import importlib
import os
import sys


def import_silently(name: str) -> None:
    """Import ``name`` with file descriptors 1 and 2 sent to /dev/null while it loads."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        importlib.import_module(name)
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
