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


SMOKE_SWEEP_KILLS = 5
"""How many times the shared smoke sweep is SIGKILLed at a random moment before it may finish."""


def _tree_state(folder):
    """Every file's modification time and size, by relative path (to see what a resume rewrote)."""
    return {str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.stat().st_size)
            for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="session")
def killed_sweep(tmp_path_factory):
    """The smoke sweep (strokes 0 and 0.15), run as users run it, SIGKILLed (the sweep and its
    running worker) at SMOKE_SWEEP_KILLS seeded random moments, rerun after each kill, then rerun
    to the end. Returns (out, kills, final): each kill says which runs were DONE before that
    attempt and what their files were; `final` is the last, uninterrupted command."""
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    import numpy as np

    smoke_toml = Path(__file__).resolve().parents[1] / "sweeps" / "smoke.toml"
    out = tmp_path_factory.mktemp("sweep") / "smoke"
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    command = [sys.executable, "-m", "morphbench", "sweep", str(smoke_toml), "--out", str(out)]
    rng = np.random.default_rng(2026)
    kills = []
    for _ in range(SMOKE_SWEEP_KILLS):
        runs_dir = out / "runs"
        done = sorted(p.parent.name for p in runs_dir.glob("*/DONE")) if runs_dir.exists() else []
        files = {name: _tree_state(runs_dir / name) for name in done}
        # Shorter than the least work an attempt can have left (start-up, compile, then the rest), so
        # each kill lands even on a quiet, fast machine; 6–40 s let the last two miss there.
        delay_s = float(rng.uniform(6.0, 22.0))
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                                   start_new_session=True)
        try:
            process.wait(timeout=delay_s)
            kills.append({"delay_s": delay_s, "done_before": done, "files": files, "killed": False})
            continue
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)  # the sweep and its running worker, mid-work
            process.wait()
        kills.append({"delay_s": delay_s, "done_before": done, "files": files, "killed": True})
    final = subprocess.run(command, capture_output=True, text=True, env=env, timeout=900)
    return out, kills, final


SMOKE_SWEEP_GROUP = "smoke_sweep"
"""The xdist group of every test that reads the SIGKILLed smoke sweep: built once, on one worker."""
LAST_FILES = ("test_learning.py",)
"""Scheduled last: the longest file (minutes of PPO on both cores) then runs nearly alone. Run beside
the other worker it took 853 s instead of 467 s, and the whole suite 1,236 s instead of 1,115 s."""


def pytest_collection_modifyitems(config, items):
    """Each test file is one xdist group (its module fixtures built once), except that the tests of
    the killed smoke sweep form one group wherever they are. Scheduled in this order (with
    --no-loadscope-reorder): the smoke sweep first (the longest unit but one), the learning test
    last."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            uses_sweep = "killed_sweep" in getattr(item, "fixturenames", ())
            item.add_marker(pytest.mark.xdist_group(SMOKE_SWEEP_GROUP if uses_sweep else item.path.name))

    def rank(item) -> int:
        if item.path.name in LAST_FILES:
            return 2
        return 0 if item.get_closest_marker("xdist_group").args[0] == SMOKE_SWEEP_GROUP else 1

    items.sort(key=rank)  # stable: the order within each rank is kept
