"""Hashes for provenance: a module's code (its source and the sources of every project module it imports,
transitively) and a file's bytes.

Modules are found by name through the import system and hashed in module-name order with their names,
so the hash does not depend on where the project is installed, only on what the code says.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
from collections.abc import Iterator
from functools import cache
from pathlib import Path

PROJECT = ("schemas", "consumers", "producers", "eventlog")
"""The top-level packages whose modules count as the project's code."""


def imported_modules(source: str, package: str, *, names: bool = True) -> Iterator[str]:
    """The absolute name of every module ``source`` (a module of ``package``) imports, at any depth,
    relative imports resolved; for ``from m import n``, ``m`` and (with ``names``) ``m.n``, which may be a module."""
    parts = package.split(".") if package else []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = parts[:len(parts) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            yield module
            if names:
                yield from (f"{module}.{alias.name}" for alias in node.names if alias.name != "*")


def _source(module: str, packages: tuple[str, ...]) -> tuple[str, str] | None:
    """(source, package) of a module of ``packages``, or None for anything else (third-party, builtin, a name
    that is not a module)."""
    if module.split(".")[0] not in packages:
        return None
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return None
    if spec is None or spec.origin is None or not spec.origin.endswith(".py") or spec.loader is None:
        return None
    with open(spec.origin, encoding="utf-8") as f:
        text = f.read()
    return text, module if spec.submodule_search_locations is not None else module.rpartition(".")[0]


def closure(module: str) -> dict[str, str]:
    """Module name -> source of ``module`` and every module it imports of the project or of its own top-level
    package (a plugin's), transitively."""
    packages = (*PROJECT, module.split(".")[0])
    found: dict[str, str] = {}
    pending = [module]
    while pending:
        name = pending.pop()
        if name in found:
            continue
        located = _source(name, packages)
        if located is None:
            continue
        found[name], package = located
        pending += imported_modules(found[name], package)
    return found


def sha256_file(path: str | Path) -> str:
    """SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@cache
def code_sha256(module: str) -> str:
    """SHA-256 over (name, source) of the modules of ``closure(module)``, sorted by name."""
    digest = hashlib.sha256()
    for name, text in sorted(closure(module).items()):
        digest.update(name.encode() + b"\0" + text.encode() + b"\0")
    return digest.hexdigest()
