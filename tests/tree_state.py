"""A folder's state, to check that a command left it as it was (tests/test_bad_inputs.py and the
new-case battery, docs/experiments/scripts/new_case_battery.py)."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def tree_state(folder: Path) -> dict:
    """Every entry under folder, links not followed: what it is and, for a file, its bytes' hash."""
    state = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = Path(root) / name
            key = str(path.relative_to(folder))
            if path.is_symlink():
                state[key] = ("link", os.readlink(path))
            elif path.is_dir():
                state[key] = ("dir",)
            elif not path.is_file():  # a FIFO: reading it would block
                state[key] = ("special", path.lstat().st_mode)
            else:
                state[key] = ("file", hashlib.sha1(path.read_bytes()).hexdigest(), path.stat().st_mode)
    return state
