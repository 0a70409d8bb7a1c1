"""The finished parts of a long evaluation, kept so that a killed one goes on where it stopped.

The protocol's seven terrains, or a ladder of 30 tilings, take from minutes to an hour on two
cores. Each finished part (one terrain, or one family at one level) is written at once to
RUN_DIR/eval/partial-NAME/, beside a key of what was asked: the protocol's settings, the task,
and the checkpoint's bytes. The next call with the same key takes the finished parts instead of
running them again; any other key (another seed, a checkpoint trained further) starts afresh. The
folder goes once the whole evaluation is written, so a finished eval/ holds only its tables.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pandas as pd

from morphbench import rundir
from morphbench.files import write_atomically, write_text_atomically

KEY = "key.json"
DONE_SUFFIX = ".done"
"""Written after a part's tables: without it they are not a finished part (a kill in the writing)."""


def file_digest(path: Path) -> str:
    """sha256 of a file's bytes: the checkpoint a part was evaluated with."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def evaluation_key(run: rundir.RunRecord, which: str, task: tuple, settings: dict) -> dict:
    """What a kept part was measured with: the protocol's settings, the run's task and the checkpoint's bytes."""
    checkpoint = rundir.checkpoint_path(run.directory, which)
    return {**settings, "checkpoint": which, "task": [list(item) for item in task],
            "checkpoint_sha256": file_digest(checkpoint) if checkpoint.is_file() else None}


def _holds(key_file: Path, key_text: str) -> bool:
    """Whether a kept key is this evaluation's; a missing or unreadable one is not."""
    try:
        return key_file.read_text() == key_text
    except (OSError, UnicodeDecodeError):
        return False


class FinishedParts:
    """Tables of finished parts, by part name ('flat', 'stairs_up-L4'), under `eval_dir`/partial-`name`.
    With key None (an adapted policy, which is not the checkpoint's) nothing is kept or taken."""

    def __init__(self, eval_dir: Path, name: str, key: dict | None):
        self.folder = eval_dir / f"partial-{name}"
        self.active = key is not None
        if not self.active:
            return
        key_text = json.dumps(key, sort_keys=True, default=str)
        if self.folder.is_dir() and not _holds(self.folder / KEY, key_text):
            shutil.rmtree(self.folder)  # parts of another evaluation: never mixed into this one
        elif self.folder.exists() and not self.folder.is_dir():
            self.folder.unlink()  # a stray file of that name holds no parts
        if not self.folder.is_dir():
            self.folder.mkdir(parents=True)
            write_text_atomically(self.folder / KEY, key_text)

    def get(self, part: str) -> dict[str, pd.DataFrame] | None:
        """The part's tables by name, or None if it did not finish."""
        if not (self.active and (self.folder / f"{part}{DONE_SUFFIX}").is_file()):
            return None
        return {path.name.split(".")[1]: pd.read_parquet(path) for path in sorted(self.folder.glob(f"{part}.*.parquet"))}

    def put(self, part: str, frames: dict[str, pd.DataFrame]) -> None:
        """Write a finished part's tables, then its done marker."""
        if not self.active:
            return
        for table, frame in frames.items():
            write_atomically(self.folder / f"{part}.{table}.parquet", lambda tmp, f=frame: f.to_parquet(tmp, index=False))
        write_text_atomically(self.folder / f"{part}{DONE_SUFFIX}", "")

    def clear(self) -> None:
        """Once the whole evaluation is written; an inactive one leaves another's parts alone."""
        if self.active:
            shutil.rmtree(self.folder, ignore_errors=True)
