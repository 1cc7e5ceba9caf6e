"""File writing that never leaves a half-written result behind."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np


def atomic_write_text(path: Path, text: str) -> None:
    """Write a file by writing a temporary beside it and renaming it in place.

    A crash or an exception part-way leaves the old file (if any) untouched.
    """
    with atomic_output(Path(path)) as tmp, open(tmp, "w", newline="") as f:
        f.write(text)


def jsonable(x):
    """numpy and NaN-free JSON data: arrays and numpy scalars as Python ones, NaN and infinities as null."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(float(x)) else None
    return x


def json_text(data) -> str:
    """``data`` as indented JSON text (``jsonable`` first), with a final newline."""
    return json.dumps(jsonable(data), indent=2, allow_nan=False) + "\n"


def atomic_write_json(path: Path, data) -> None:
    """``json_text(data)`` written atomically (``atomic_write_text``)."""
    atomic_write_text(path, json_text(data))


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
