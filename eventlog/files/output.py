"""Output files appear whole or not at all: written under a temporary name, renamed at the end."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from eventlog.errors import EventlogError


def check_output(path: str | Path, *, force: bool = False) -> Path:
    """Refuse an existing output (unless ``force``) or one whose folder is missing, with a one-line error."""
    path = Path(path)
    if path.exists() and not force:
        raise EventlogError(f"{path}: already exists (use --force to overwrite)")
    if path.is_dir():
        raise EventlogError(f"{path}: is a directory")
    if not path.parent.exists():
        raise EventlogError(f"{path.parent}: no such directory")
    if not os.access(path.parent, os.W_OK):
        raise EventlogError(f"{path.parent}: not writable")
    return path


@contextmanager
def atomic_output(path: str | Path, *, force: bool = False) -> Iterator[Path]:
    """A temporary path beside ``path``; renamed onto it on success, removed on failure."""
    path = check_output(path, force=force)
    tmp = path.with_name(f".{path.name}.partial")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
