"""File writing that never leaves a half-written result behind."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


def atomic_write_text(path: Path, text: str) -> None:
    """Write a file by writing a temporary beside it and renaming it in place.

    A crash or an exception part-way leaves the old file (if any) untouched.
    """
    with atomic_output(Path(path)) as tmp, open(tmp, "w", newline="") as f:
        f.write(text)


@contextlib.contextmanager
def atomic_output(path: Path | None):
    """A temporary file's path to write to; renamed to ``path`` on success, removed on an exception.

    With ``path`` None the temporary file is copied to stdout on success
    (so an error part-way writes nothing there either).
    """
    directory = None if path is None else Path(path).parent
    fd, tmp = tempfile.mkstemp(
        prefix=".spft-" if path is None else f".{Path(path).name}.", suffix=".tmp", dir=directory
    )
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        yield tmp
        if path is None:
            import shutil
            import sys

            sys.stdout.flush()
            with open(tmp, "rb") as f:
                shutil.copyfileobj(f, sys.stdout.buffer)
            sys.stdout.flush()
            os.unlink(tmp)
        else:
            os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
