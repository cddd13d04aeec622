"""Output files appear whole or not at all: written under a temporary name, renamed at the end.

No verb writes over one of its inputs: an output that is an input by its resolved path, or by its
inode (a symlink or hard link to it), is refused before anything is read or written. A ``file://``
URL is the local file it names; two remote URLs are the same when they name one object.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path

from eventlog.errors import EventlogError
from eventlog.files.storage import local_path, remote_key


def is_same_file(a: str | Path, b: str | Path) -> bool:
    """Whether paths or URLs ``a`` and ``b`` name the same file: the same resolved path or the same device and
    inode (``file://`` URLs as their paths), or the same object of one remote filesystem."""
    try:
        here, there = local_path(a), local_path(b)
        if here is None or there is None:
            return here is None and there is None and remote_key(str(a)) == remote_key(str(b))
        return here.resolve() == there.resolve() or os.path.samefile(here, there)
    except (OSError, ValueError, EventlogError):
        return False


def refuse_inputs(output: str | Path, inputs: Iterable[str | Path]) -> None:
    """A one-line error when ``output`` is one of ``inputs`` (paths or URLs)."""
    for source in inputs:
        if is_same_file(source, output):
            same = "" if str(source) == str(output) else f" ({source}, the same file)"
            raise EventlogError(f"{output}: is also an input{same}; give another output")


def refuse_repeats(files: Sequence[str | Path], why: str) -> None:
    """A one-line error when a file is given twice (by its path, a link or a ``file://`` URL): ``why`` says what
    that would do."""
    for i, file in enumerate(files):
        twice = next((f for f in files[:i] if is_same_file(f, file)), None)
        if twice is not None:
            same = "" if str(twice) == str(file) else f" (as {twice}, the same file)"
            raise EventlogError(f"{file}: given twice{same}; {why}")


def check_output(path: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = ()) -> Path:
    """Refuse an output that is one of ``inputs``, an existing one (unless ``force``) or one whose folder is
    missing, with a one-line error; a ``file://`` URL is checked as its local path, which is returned."""
    if not str(path):
        raise EventlogError("an output path is empty")
    refuse_inputs(path, inputs)
    path = local_path(path) or Path(path)
    if path.is_dir():
        raise EventlogError(f"{path}: is a directory")
    if path.exists() and not force:
        raise EventlogError(f"{path}: already exists (use --force to overwrite)")
    if path.exists() and not path.is_file():
        raise EventlogError(f"{path}: is not a regular file (a device, FIFO or socket): give a file to write")
    if not path.parent.is_dir():
        raise EventlogError(f"{path.parent}: {'not a directory' if path.parent.exists() else 'no such directory'}")
    probe = path.with_name(f".{path.name}.probe")
    try:  # os.access says yes to root everywhere, also in /proc: a file made and removed says what a write will meet
        with open(probe, "xb"):
            pass
        probe.unlink()
    except FileExistsError:
        pass  # a probe left by a killed run: the folder takes files
    except OSError as e:
        raise EventlogError(f"{path.parent}: cannot write there ({e.strerror or e})") from None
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
        with suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise
