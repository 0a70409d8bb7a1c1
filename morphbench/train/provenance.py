"""What produced a run: code version, library versions, device."""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
from pathlib import Path
from typing import Any

import jax

LIBRARIES = ("morphbench", "jax", "jaxlib", "brax", "flax", "optax", "mujoco", "mujoco-mjx", "numpy", "xacro")


def code_version() -> dict[str, Any]:
    """The git commit of the morphbench checkout, and whether its tree had changes."""
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                                text=True, check=True, timeout=10).stdout.strip()
        status = subprocess.run(["git", "-C", str(root), "status", "--porcelain"], capture_output=True,
                                text=True, check=True, timeout=10).stdout
        return {"commit": commit, "dirty": bool(status.strip())}
    except (OSError, subprocess.SubprocessError):
        return {"commit": "unknown (not a git checkout)", "dirty": None}


def library_versions() -> dict[str, str]:
    versions = {}
    for name in LIBRARIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def device() -> dict[str, str]:
    first = jax.devices()[0]
    return {"platform": first.platform, "device_kind": getattr(first, "device_kind", ""),
            "host": platform.node(), "machine": platform.machine()}
