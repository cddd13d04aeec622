"""Logs and results beyond the local disk: any fsspec URL (``s3://``, ``gs://``, ``memory://``, ``file://``).

A URL is opened as a seekable fsspec file, so the reader fetches only the ranges it reads: the summary
at the end, then the chunks a topic or time filter needs. Plain paths are opened with ``open`` as before.
"""

from __future__ import annotations

import re
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TypeGuard

from eventlog.errors import EventlogError

_URL = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*://")
BLOCK_BYTES = 256 * 1024
"""The read block of a URL: each fetch reads (at least) this much."""


def is_url(source: object) -> TypeGuard[str]:
    """Whether ``source`` is a string URL with a protocol (``memory://...``), not a local path."""
    return isinstance(source, str) and bool(_URL.match(source))


_SPECIAL = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
            (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def refuse_special(path: str | Path) -> None:
    """Refuse at once what is not a regular file: opening (or copying) a FIFO would block until a writer comes."""
    try:
        mode = Path(path).stat().st_mode
    except OSError:
        return  # open() says why in its own words
    for test, kind in _SPECIAL:
        if test(mode):
            raise EventlogError(f"{path}: is {kind}, not an MCAP file (eventlog reads regular files only)")


def local_path(source: str | Path) -> Path | None:
    """The local file ``source`` names: a plain path, or the path of a ``file://`` (``local://``) URL; None for a
    URL of another filesystem."""
    if not is_url(source):
        return Path(source)
    fs, path = filesystem(source)
    protocols = (fs.protocol,) if isinstance(fs.protocol, str) else fs.protocol
    return Path(path) if "file" in protocols else None


def local_file(source: str) -> Path:
    """The local path of a verb's file argument, a plain path or a ``file://`` URL (a typer parser); a remote URL
    is a one-line error, for verbs that read or write local files only."""
    local = local_path(source)
    if local is None:
        raise EventlogError(f"{source}: this verb takes local files only (info, replay, diff and export read URLs)")
    return local


def remote_key(url: str) -> tuple[str, str]:
    """(filesystem, path) of a URL, the same for two spellings of one object."""
    fs, path = filesystem(url)
    return type(fs).__name__, path


def open_url(url: str, mode: str) -> IO[bytes]:
    """An fsspec file for ``url`` in ``"rb"`` or ``"wb"``; missing files and protocols as one-line errors."""
    fs, path = filesystem(url)
    try:
        if mode == "rb":
            if fs.isdir(path):
                raise EventlogError(f"{url}: is a directory, not an MCAP file")
            return fs.open(path, "rb", block_size=BLOCK_BYTES, cache_type="readahead")
        return fs.open(path, "wb")
    except FileNotFoundError:
        raise EventlogError(f"{url}: no such file") from None
    except OSError as e:
        raise EventlogError(f"{url}: cannot open: {e}") from None


def size_of(source: str | Path) -> int:
    """The size in bytes of a local file or of the object at a URL."""
    if not is_url(source):
        return Path(source).stat().st_size
    fs, path = filesystem(source)
    return int(fs.size(path))


def name_of(source: str | Path) -> str:
    """The file name at the end of a path or URL."""
    return str(source).rstrip("/").rsplit("/", 1)[-1] if is_url(source) else Path(source).name


def filesystem(url: str):  # noqa: ANN201  (fsspec has no type hints)
    """(fsspec filesystem, path in it) of a URL; an unknown protocol as a one-line error."""
    import fsspec

    try:
        return fsspec.core.url_to_fs(url)
    except (ValueError, ImportError, OSError) as e:  # OSError: an archive URL (zip://, tar://) with no archive
        raise EventlogError(f"{url}: cannot open: {e}") from None


_process_local = {"refused": False}


def refuse_process_local_outputs() -> None:
    """From now on an output in ``memory://`` is refused: the command line's process ends, and its memory with it."""
    _process_local["refused"] = True


def _writable_where(target: str | Path) -> None:
    if _process_local["refused"] and str(target).startswith("memory://"):
        raise EventlogError(f"{target}: memory:// lives in this process only, so what it wrote there would be "
                            "gone when it exits: give a file or a remote URL")


@contextmanager
def local_input(source: str | Path) -> Iterator[Path]:
    """A local path to read ``source`` from: itself (or the file a ``file://`` URL names), or a temporary copy of
    a remote URL under the same file name (for work that reads the whole file anyway, such as replay, which also
    hashes it)."""
    local = local_path(source)
    if local is not None:
        refuse_special(local)
        yield local
        return
    fs, path = filesystem(str(source))
    if not fs.isfile(path):
        raise EventlogError(f"{source}: no such file")
    with tempfile.TemporaryDirectory(prefix="eventlog-") as folder:
        local = Path(folder) / name_of(source)
        fs.get_file(path, str(local))
        yield local


@contextmanager
def local_output(target: str | Path, *, force: bool = False) -> Iterator[Path]:
    """A local path to write ``target`` at: itself (or the file a ``file://`` URL names), or a temporary file
    uploaded to a remote URL once written whole; a URL's folder is made if missing."""
    _writable_where(target)
    local = local_path(target)
    if local is not None:
        try:
            if is_url(target):
                local.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise EventlogError(f"{target}: cannot make its folder: {e.strerror}") from None
        yield local
        return
    fs, path = filesystem(str(target))
    if fs.exists(path) and not force:
        raise EventlogError(f"{target}: already exists (use --force to overwrite)")
    with tempfile.TemporaryDirectory(prefix="eventlog-") as folder:
        local = Path(folder) / name_of(target)
        yield local
        fs.makedirs(fs._parent(path), exist_ok=True)  # a local or mounted filesystem needs the folder
        fs.put_file(str(local), path)


@contextmanager
def local_folder(target: str | Path, *, force: bool = False) -> Iterator[Path]:
    """A local folder to write the files of ``target`` in: itself (or the folder a ``file://`` URL names), or a
    temporary one uploaded to a remote URL (file by file, keeping the layout) once everything in it is written;
    existing files need ``force``."""
    _writable_where(target)
    local = local_path(target)
    if local is not None:
        yield local
        return
    fs, path = filesystem(str(target))
    with tempfile.TemporaryDirectory(prefix="eventlog-") as folder:
        out = Path(folder) / "out"
        yield out
        uploads = {local: f"{path.rstrip('/')}/{local.relative_to(out).as_posix()}"
                   for local in sorted(p for p in out.rglob("*") if p.is_file())}
        existing = [remote for remote in uploads.values() if fs.exists(remote)]
        if existing and not force:
            raise EventlogError(f"{target}: {existing[0]} already exists (use --force to overwrite)")
        for local, remote in uploads.items():
            fs.put_file(str(local), remote)
