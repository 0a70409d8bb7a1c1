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
            "host": platform.node(), "machine": platform.machine(), "cpu": cpu_identity()}


def cpu_identity(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The processor's vendor, family, model and widest vector unit, e.g. 'AuthenticAMD family 26
    model 2, avx512f'. Two hosts both called "AMD EPYC" can be different generations, and XLA
    compiles for the one it runs on: the same code and pins then train different bits."""
    try:
        text = cpuinfo.read_text()
    except OSError:
        return platform.processor() or "unknown"
    fields = {}
    for line in text.splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    flags = fields.get("flags", "").split()
    vector = next((unit for unit in ("avx512f", "avx2", "avx") if unit in flags), "no avx")
    return f"{fields.get('vendor_id', '?')} family {fields.get('cpu family', '?')} model {fields.get('model', '?')}, {vector}"
