"""The ``eventlog`` command line: one verb per job, one-line errors, exit 2 on bad input."""

from __future__ import annotations

import errno
import os
import sys

from typer.exceptions import TyperException

from eventlog.quiet_import import quiet_on_import

# pybullet prints its build time when first imported; whichever verb imports it, it loads quietly, so that
# every command's output (one-line errors, JSON) stays clean. Verbs import their implementations lazily.
quiet_on_import("pybullet")

# Importing the verb modules registers their commands, listed by --help in this order.
from eventlog.cli import (  # noqa: E402
    bench_verbs,  # noqa: F401
    derive_verbs,  # noqa: F401
    experiment_verbs,  # noqa: F401
    export_verbs,  # noqa: F401
    file_verbs,  # noqa: F401
    golden_verbs,  # noqa: F401
    log_verbs,  # noqa: F401, I001
)
from eventlog.cli.options import app  # noqa: E402
from eventlog.errors import EventlogError  # noqa: E402
from eventlog.files.storage import refuse_process_local_outputs  # noqa: E402

__all__ = ["app", "command", "main"]
_BAD_PATH = {errno.ENOENT, errno.ENOTDIR, errno.EISDIR, errno.EACCES, errno.EPERM, errno.EROFS, errno.ENAMETOOLONG,
             errno.EEXIST, errno.ELOOP, errno.EINVAL}
"""What an OSError says of a path the user gave (exit 2); others (a full disk, an I/O error) exit 1."""


def command() -> None:
    """The ``eventlog`` program: ``main`` in a process of its own, which refuses outputs in ``memory://`` (they
    would end with it; ``main`` called in a longer-lived process, as the tests do, keeps them)."""
    refuse_process_local_outputs()
    main()


def main() -> None:
    """Run the app, turning every error into one line on stderr."""
    try:
        code = app(standalone_mode=False, prog_name="eventlog")
    except EventlogError as e:
        fail(str(e), 2)
    except OSError as e:  # the file system refused a path (not a directory, read-only, no permission, no space)
        if os.environ.get("EVENTLOG_DEBUG"):
            raise
        fail(f"{f'{e.filename}: ' if e.filename else ''}{e.strerror or e}", 2 if e.errno in _BAD_PATH else 1)
    except TyperException as e:  # a usage error (missing argument, unknown option, a value of the wrong type)
        ctx = getattr(e, "ctx", None)
        where = f" (see {ctx.command_path} --help)" if ctx is not None else ""
        fail(f"{e.format_message()}{where}", 2)
    except Exception as e:  # the last line of defence: users never see a traceback
        if os.environ.get("EVENTLOG_DEBUG"):
            raise
        fail(f"internal error: {type(e).__name__}: {e} (EVENTLOG_DEBUG=1 shows the traceback)", 1)
    if isinstance(code, int) and code:
        sys.exit(code)


def fail(message: str, code: int) -> None:
    """Print ``eventlog: message`` as one line on stderr and exit with ``code``."""
    sys.stderr.write(f"eventlog: {' '.join(message.split())}\n")
    sys.exit(code)
