"""Writing files so that a crash never leaves a half-written one behind, and never through a link.

Run and sweep folders travel between people (archives, shared disks), so every file morphbench
writes in one is opened without following symbolic links: a link planted as `.lock` or `log.txt`
could otherwise empty or extend any file the user can write. Files get the user's umask.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import IO, Callable

from morphbench.errors import MorphbenchError


TEMPORARY_STEM_CHARS = 64
"""Of the target's name in its temporary's: a legal 255-byte name must leave room for the rest."""


def temporary_pattern(target: str | os.PathLike) -> str:
    """The glob that matches the temporaries `write_atomically` makes for `target`."""
    target = Path(target)
    return f".{target.stem[:TEMPORARY_STEM_CHARS]}.*{_temporary_suffix(target)}"


def _temporary_suffix(target: Path) -> str:
    return target.suffix if len(target.suffix) <= 16 else ""


def remove_stale_temporaries(folder: str | os.PathLike, names: tuple[str, ...] | list[str]) -> None:
    """Delete what a killed writer left of `names` in `folder`. Only for a writer that holds the
    folder's lock (or owns it alone): another live writer's temporary would go too."""
    for name in names:
        for stale in Path(folder).glob(temporary_pattern(Path(folder) / name)):
            if stale.is_file() and not stale.is_symlink():
                stale.unlink(missing_ok=True)


def _make_temporary(target: Path) -> tuple[int, str]:
    """An open temporary beside `target`, named so that `temporary_pattern` finds it."""
    return tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem[:TEMPORARY_STEM_CHARS]}.",
                            suffix=_temporary_suffix(target))


def write_atomically(path: str | os.PathLike, write: Callable[[Path], None]) -> None:
    """Call write(temporary_path) in the target's folder, then rename it onto path.

    The temporary file keeps the target's suffix (unless it is very long), since some writers
    (matplotlib) choose the format by it.
    """
    target = Path(path)
    try:
        fd, tmp = _make_temporary(target)
    except OSError as error:
        raise MorphbenchError(f"Cannot write {str(target)!r}: {error.strerror or error}.") from None
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600; colleagues should read results
        os.replace(tmp, target)  # rename replaces a link at `target` itself, never its target
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomically(path: str | os.PathLike, text: str) -> None:
    write_atomically(path, lambda tmp: tmp.write_text(text))


def write_texts_together(texts: dict[Path, str]) -> None:
    """Files that belong together (a model's URDF and MJCF): every temporary is written before any
    is renamed into place, so a full disk or a kill while writing leaves none of the new files,
    never one without the other; a kill between the renames (microseconds) is the only gap."""
    temporaries = {}
    try:
        for target, text in texts.items():
            fd, tmp = _make_temporary(target)
            temporaries[target] = Path(tmp)
            with os.fdopen(fd, "w") as handle:
                handle.write(text)
            os.chmod(tmp, 0o666 & ~current_umask())
        for target, tmp in temporaries.items():
            os.replace(tmp, target)
    finally:
        for tmp in temporaries.values():
            tmp.unlink(missing_ok=True)


def save_npz_atomically(path: str | os.PathLike, arrays: dict, compressed: bool = False) -> None:
    """np.savez (or savez_compressed) under exactly the name given: through a file, since a path
    not ending in .npz (say `x.NPZ`) gets .npz appended by NumPy."""
    import numpy as np

    def write(tmp: Path) -> None:
        with tmp.open("wb") as handle:
            (np.savez_compressed if compressed else np.savez)(handle, **arrays)

    write_atomically(path, write)


def current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _refuse_link(path: Path, what: str = "run and sweep") -> None:
    if path.is_symlink():
        raise MorphbenchError(f"{str(path)!r} is a symbolic link; morphbench does not write through links "
                              f"in {what} folders (remove it and rerun).")


def probe_writable(path: str | os.PathLike) -> None:
    """One sentence now, rather than an error after minutes of work, if `path` (a file or folder
    still to be created) cannot be made: its nearest existing folder must take a new file."""
    folder = Path(path).absolute().parent
    while not folder.exists():
        folder = folder.parent
    try:  # os.access says yes to root everywhere: try it
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise MorphbenchError(f"Cannot write {str(path)!r}: {error.strerror or error}.") from None


def refuse_unsafe_entries_inside(folder: str | os.PathLike, what: str) -> None:
    """One sentence if `folder` holds, anywhere, a symbolic link (links are not followed to look)
    or something that is neither a folder nor a regular file (a FIFO would block a reader)."""
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            _refuse_link(Path(root) / name, what)
        for name in files:
            check_regular_file(Path(root) / name)


def existing_output_folder(folder: str | os.PathLike, what: str) -> bool:
    """The checks every output folder gets before anything is written: not a file or a link, no
    link inside, and, if still to be made, makeable. Returns whether it exists already."""
    path = Path(folder)
    if path.is_symlink():  # written through, a link would put the outputs where it points
        raise MorphbenchError(f"The {what} directory {str(folder)!r} is a symbolic link; give the folder itself.")
    if path.exists() and not path.is_dir():
        raise MorphbenchError(f"The {what} directory {str(folder)!r} exists and is not a folder.")
    if not path.exists():
        probe_writable(path)
        return False
    refuse_unsafe_entries_inside(path, what)
    return True


def _open_regular(path: Path, flags: int) -> int:
    """os.open without following a link and without blocking on a FIFO; the descriptor of a
    regular file, or one sentence (a FIFO, device or socket planted in a run folder would
    otherwise hang the command or feed it anything)."""
    try:
        fd = os.open(path, flags | os.O_NOFOLLOW | os.O_CLOEXEC | os.O_NONBLOCK, 0o666)
    except OSError as error:
        if error.errno == errno.ELOOP:
            _refuse_link(path)
        if error.errno == errno.ENXIO:  # a FIFO opened for writing with no reader
            raise MorphbenchError(f"{str(path)!r} is not a regular file (a FIFO); remove it and rerun.") from None
        raise
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise MorphbenchError(f"{str(path)!r} is not a regular file; remove it and rerun.")
    os.set_blocking(fd, True)
    return fd


def check_regular_file(path: str | os.PathLike) -> None:
    """One sentence if `path` exists and is not a regular file (a folder, FIFO, device, socket)."""
    path = Path(path)
    if (path.exists() or path.is_symlink()) and not stat.S_ISREG(path.lstat().st_mode):
        raise MorphbenchError(f"{str(path)!r} is not a regular file; remove it and rerun.")


def read_json_object(path: str | os.PathLike, remedy: str) -> dict:
    """A JSON object from a file; one sentence naming the file, what is wrong and `remedy` (what
    to do about it) for a damaged one or one that is not a regular file (a FIFO would block the
    read forever). A missing file raises FileNotFoundError, for the caller to word."""
    path = Path(path)
    check_regular_file(path)
    try:
        record = json.loads(path.read_text())
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise MorphbenchError(f"{str(path)!r} is damaged ({type(error).__name__}: {str(error)[:200]}); {remedy}.") from None
    if not isinstance(record, dict):
        raise MorphbenchError(f"{str(path)!r} is damaged (not a JSON object); {remedy}.")
    return record


def open_no_follow(path: str | os.PathLike, mode: str) -> IO:
    """open(path, mode) for 'r', 'a' or 'w' that refuses a symbolic link or a file that is not a
    regular one at `path` in one sentence."""
    path = Path(path)
    flags = {"r": os.O_RDONLY, "a": os.O_WRONLY | os.O_CREAT | os.O_APPEND,
             "w": os.O_WRONLY | os.O_CREAT}[mode]
    fd = _open_regular(path, flags)
    if mode == "w":
        os.ftruncate(fd, 0)  # only now: O_TRUNC would have emptied before the checks
    return os.fdopen(fd, mode, newline="" if mode != "r" else None)


def lock_exclusively(path: str | os.PathLike, busy_message: str) -> IO:
    """Take an exclusive lock on `path` (created if needed) or raise MorphbenchError(busy_message).

    The lock lasts until the returned handle is closed, or the process dies: a killed process never
    leaves a stale lock behind. The file is never truncated and never reached through a link.
    """
    path = Path(path)
    try:
        fd = _open_regular(path, os.O_WRONLY | os.O_CREAT)
    except OSError as error:
        raise MorphbenchError(f"Cannot create the lock {str(path)!r}: {error.strerror or error}.") from None
    handle = os.fdopen(fd, "w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        raise MorphbenchError(busy_message) from None
    return handle
