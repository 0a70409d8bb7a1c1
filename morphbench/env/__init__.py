"""The locomotion task on two physics engines; `make_env` builds it.

Imported lazily: the task pulls in JAX, Brax and MJX (seconds), which reading a config or a sweep
directory does not need.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "LocomotionEnv": "morphbench.env.locomotion", "PhysicsState": "morphbench.env.locomotion",
    "TaskConfig": "morphbench.env.config", "make_env": "morphbench.env.build",
    "make_terrain": "morphbench.env.build", "wrap_for_training": "morphbench.env.build",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'morphbench.env' has no attribute {name!r}")
