"""Output files appear whole or not at all: written under a temporary name, renamed at the end.

No verb writes over one of its inputs: an output that is an input by its resolved path, or by its
inode (a symlink or hard link to it), is refused before anything is read or written.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from eventlog.errors import EventlogError


def is_same_file(a: str | Path, b: str | Path) -> bool:
    """Whether ``a`` and ``b`` name the same file: the same resolved path, or the same device and inode."""
    try:
        return Path(a).resolve() == Path(b).resolve() or os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def check_output(path: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = ()) -> Path:
    """Refuse an output that is one of ``inputs``, an existing one (unless ``force``) or one whose folder is
    missing, with a one-line error."""
    path = Path(path)
    for source in inputs:
        if is_same_file(source, path):
            same = "" if str(source) == str(path) else f" ({source}, the same file)"
            raise EventlogError(f"{path}: is also an input{same}; give another output")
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
def atomic_output(path: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = ()) -> Iterator[Path]:
    """A temporary path beside ``path`` (checked by ``check_output``); renamed onto it on success, removed on
    failure."""
    path = check_output(path, force=force, inputs=inputs)
    tmp = path.with_name(f".{path.name}.partial")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
