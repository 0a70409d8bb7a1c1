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

from morphbench.files import write_atomically

KEY = "key.json"


def file_digest(path: Path) -> str:
    """sha256 of a file's bytes: the checkpoint a part was evaluated with."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class FinishedParts:
    """Tables of finished parts, by part name ('flat', 'stairs_up-L4'), under `eval_dir`/partial-`name`."""

    def __init__(self, eval_dir: Path, name: str, key: dict):
        self.folder = eval_dir / f"partial-{name}"
        self._key = json.dumps(key, sort_keys=True, default=str)
        key_file = self.folder / KEY
        if self.folder.is_dir() and not (key_file.is_file() and key_file.read_text() == self._key):
            shutil.rmtree(self.folder)  # parts of another evaluation: never mixed into this one
        if not self.folder.is_dir():
            self.folder.mkdir(parents=True)
            write_atomically(key_file, lambda tmp: tmp.write_text(self._key))

    def _path(self, part: str, table: str) -> Path:
        return self.folder / f"{part}.{table}.parquet"

    def get(self, part: str, tables: tuple[str, ...]) -> list[pd.DataFrame] | None:
        """The part's tables, or None if it did not finish. The first table is written last (`put`),
        so its presence means the others are whole."""
        if not self._path(part, tables[0]).is_file():
            return None
        return [pd.read_parquet(self._path(part, table)) for table in tables]

    def put(self, part: str, frames: dict[str, pd.DataFrame]) -> None:
        """Write a finished part's tables; the first one last, as the part's commit."""
        names = list(frames)
        for table in names[1:] + names[:1]:
            write_atomically(self._path(part, table), lambda tmp, t=table: frames[t].to_parquet(tmp, index=False))

    def clear(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)
