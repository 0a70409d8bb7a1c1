"""Writing files so that a crash never leaves a half-written one behind."""

from __future__ import annotations

import fcntl
import os
import tempfile
from pathlib import Path
from typing import IO, Callable

from morphbench.errors import MorphbenchError


def write_atomically(path: str | os.PathLike, write: Callable[[Path], None]) -> None:
    """Call write(temporary_path) in the target's folder, then rename it onto path.

    The temporary file keeps the target's suffix, since some writers (numpy, matplotlib) choose
    the format by it.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}.", suffix=target.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomically(path: str | os.PathLike, text: str) -> None:
    write_atomically(path, lambda tmp: tmp.write_text(text))


def lock_exclusively(path: str | os.PathLike, busy_message: str) -> IO:
    """Take an exclusive lock on `path` (created if needed) or raise MorphbenchError(busy_message).

    The lock lasts until the returned handle is closed, or the process dies: a killed process never
    leaves a stale lock behind.
    """
    handle = Path(path).open("w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        raise MorphbenchError(busy_message) from None
    return handle
