"""Importing a module that prints on the C level (pybullet's build banner) without the noise."""

from __future__ import annotations

import importlib
import importlib.abc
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


class _QuietFinder(importlib.abc.MetaPathFinder):
    """Loads the named modules through ``import_silently`` the first time anything imports them."""

    def __init__(self, names: frozenset[str]):
        self.names = names

    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        if name in self.names and name not in sys.modules:
            sys.meta_path.remove(self)  # the real import below must find the real module
            try:
                import_silently(name)
            finally:
                sys.meta_path.insert(0, self)
        return None  # the module is in sys.modules now (or failed loudly): the normal machinery takes over


def quiet_on_import(*names: str) -> None:
    """Make the first import of ``names``, wherever it happens later, silent (the CLI's verbs import lazily)."""
    if not any(isinstance(f, _QuietFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _QuietFinder(frozenset(names)))
