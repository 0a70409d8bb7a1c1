"""Shared fixtures: build each Spot variant once per test session (xacro + compile take ~0.3 s)."""

from __future__ import annotations

import mujoco
import pytest

from morphbench.model import build_spec
from morphbench.morphology import Morphology


@pytest.fixture(scope="session")
def spot_mjcf() -> dict[float, str]:
    """The written MJCF text of plain Spot (stroke 0) and the paper's variant (stroke 0.15)."""
    return {stroke: build_spec(Morphology(stroke)).to_xml() for stroke in (0.0, 0.15)}


@pytest.fixture(scope="session")
def spot_models(spot_mjcf) -> dict[float, mujoco.MjModel]:
    """Models compiled from the written MJCF, so tests check what users get on disk."""
    return {stroke: mujoco.MjModel.from_xml_string(xml) for stroke, xml in spot_mjcf.items()}


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """A run directory trained with the smoke preset (stroke 0.15 m, MuJoCo C), shared by the
    training and evaluation tests: training compiles for about 20 s."""
    from morphbench.train.config import resolve_config
    from morphbench.train.runner import train

    run_dir = tmp_path_factory.mktemp("runs") / "s015"
    train(0.15, resolve_config("smoke"), run_dir, seed=0, backend="mujoco", print_fn=lambda _: None)
    return run_dir
