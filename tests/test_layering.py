"""The layering rules, read from the imports of every module (module- and function-level alike):
consumers import neither producers nor the eventlog shell; producers and consumers import no zenoh,
mcap or rerun; schemas import nothing of ours but schemas."""

from __future__ import annotations

from pathlib import Path

from eventlog.runtime.hashes import imported_modules

ROOT = Path(__file__).resolve().parent.parent
OURS = {"schemas", "producers", "consumers", "eventlog", "tests"}
TRANSPORTS = {"zenoh", "mcap", "rerun"}
FORBIDDEN = {
    "consumers": {"producers", "eventlog"} | TRANSPORTS,
    "producers": TRANSPORTS,
    "schemas": OURS - {"schemas"},
}
"""Top-level package -> the top-level modules it may not import."""


def package_of(path: Path) -> str:
    """The package a module file belongs to (for ``__init__.py``, its own)."""
    return ".".join(path.relative_to(ROOT).parent.parts)


def offences() -> set[tuple[str, str]]:
    """(file, imported module) for every import a rule forbids."""
    found = set()
    for top, forbidden in FORBIDDEN.items():
        for path in sorted((ROOT / top).rglob("*.py")):
            for module in imported_modules(path.read_text(), package_of(path), names=False):
                if module.split(".")[0] in forbidden:
                    found.add((path.relative_to(ROOT).as_posix(), module))
    return found


def test_no_module_breaks_the_layering_rules() -> None:
    assert sorted(offences()) == []


def test_relative_and_function_level_imports_are_seen() -> None:
    source = """
import numpy as np
from . import sibling
from ..base import Consumer
from schemas.conventions import rng


def later():
    import zenoh
    from producers.kinect import project
    from ..robots import sim
    if True:
        from mcap.reader import make_reader
"""
    assert sorted(imported_modules(source, "consumers.laser", names=False)) == [
        "consumers.base", "consumers.laser", "consumers.robots", "mcap.reader", "numpy", "producers.kinect",
        "schemas.conventions", "zenoh"]
    assert {"consumers.laser.sibling", "consumers.robots.sim", "schemas.conventions.rng"} <= set(
        imported_modules(source, "consumers.laser"))
