"""The pins of pyproject.toml that must move together (docs/dependencies.md)."""

from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

PYPROJECT = tomllib.loads((Path(__file__).resolve().parent.parent / "pyproject.toml").read_text())


def _pins(requirements: list[str]) -> dict[str, str]:
    """{'jax[cuda12]': '0.10.2', ...} for every exact pin."""
    pins = {}
    for requirement in requirements:
        match = re.fullmatch(r"\s*([A-Za-z0-9_.\-\[\]]+)\s*==\s*([^\s;]+)\s*", requirement)
        if match:
            pins[match.group(1).lower()] = match.group(2)
    return pins


def test_jax_jaxlib_and_the_cuda_extras_pin_one_version():
    main = _pins(PYPROJECT["project"]["dependencies"])
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert main["jax[cpu]"] == main["jaxlib"]
    assert _pins(extras["cuda"]) == {"jax[cuda12]": main["jaxlib"]}
    assert _pins(extras["cuda13"]) == {"jax[cuda13]": main["jaxlib"]}


def test_mujoco_and_mjx_are_the_same_release():
    main = _pins(PYPROJECT["project"]["dependencies"])
    assert main["mujoco"] == main["mujoco-mjx"]


def test_no_module_imports_brax_own_ppo_training_loop():
    # brax 0.14.2's ppo.train calls jax.device_put_replicated, which jax 0.10 removed:
    # morphbench must drive PPO from Brax's pieces alone (morphbench/train/ppo.py).
    root = Path(__file__).resolve().parent.parent
    sources = [p for folder in ("morphbench", "analysis", "benchmarks", "paper_figures", "docs/experiments/scripts")
               for p in (root / folder).rglob("*.py")]
    assert len(sources) > 40
    imported = set()
    for path in sources:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                imported |= {f"{node.module}.{alias.name}" for alias in node.names}
            elif isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names}
    assert "brax.training.agents.ppo.losses" in imported  # the scan sees the PPO pieces it should
    assert "brax.training.agents.ppo.train" not in imported


def test_the_warp_and_test_extras_take_warp_from_the_pinned_mjx():
    # The suite tests the warp backend (tests/test_warp.py) with the Warp that users install,
    # which is the one MJX's own `warp` extra names.
    main = _pins(PYPROJECT["project"]["dependencies"])
    extras = PYPROJECT["project"]["optional-dependencies"]
    for extra in ("warp", "test"):
        assert _pins(extras[extra])["mujoco-mjx[warp]"] == main["mujoco-mjx"]
