"""What the benchmark scripts share: timing a jitted call, a preset's learner, a rollout's summary,
and one-sentence errors.

The scripts run as `python benchmarks/NAME.py`, which puts this folder on the import path. Each
imports JAX, MuJoCo and Brax (5–10 s) only where it first needs them, after its arguments and
run directories are checked, so a bad input is refused at once.
"""

from __future__ import annotations

import sys
import time
from typing import Callable

import numpy as np

from morphbench import rundir
from morphbench.errors import EXIT_BAD_INPUT, MorphbenchError
from morphbench.evaluate.settings import Protocol


def seconds_per_call(function: Callable, repeats: int) -> float:
    """Mean wall time of `function()` after one call that compiles it, waiting for its results."""
    import jax

    jax.block_until_ready(function())
    start = time.perf_counter()
    for _ in range(repeats):
        jax.block_until_ready(function())
    return (time.perf_counter() - start) / repeats


def preset_learner(env, ppo):
    """The learner a training of `ppo` would build on `env`, its initial state (seed 0) and reset robots."""
    import jax

    from morphbench.env import wrap_for_training
    from morphbench.train.ppo import Learner

    learner = Learner(wrap_for_training(env), ppo)
    return learner, learner.init(0), learner.reset_envs(jax.random.PRNGKey(1))


def rollout_summary(data: dict) -> dict:
    """Of a `protocol.rollout`: runs fallen, mean time to the fall (or the end) [s], the base's mean
    height over the first 5 s [m] and the mean planar speed [m/s]."""
    fell = data["fell"].any(axis=0)
    steps, runs = data["fell"].shape
    ends = [(np.flatnonzero(data["fell"][:, r])[0] + 1 if fell[r] else steps) * data["dt"] for r in range(runs)]
    return {"fell": int(fell.sum()), "runs": runs, "mean_end_s": float(np.mean(ends)),
            "base_height_m": float(data["base_height"][: int(5.0 / data["dt"])].mean()),
            "speed_mps": float(np.hypot(data["qvel"][..., 0], data["qvel"][..., 1]).mean())}


def checked_runs(run_dirs, terrains: str = "all", runs: int = 5) -> tuple[dict[str, rundir.RunRecord], Protocol]:
    """Each run's record, read once, and the protocol's terrains and run count checked: a bad input is
    one sentence (through `run`) before any rollout."""
    checked = Protocol(terrains, runs).checked()
    return {run_dir: rundir.read_run(run_dir) for run_dir in run_dirs}, checked


def parse_cases(text: str, families: tuple[str, ...], paper_kinds: tuple[str, ...] = ()) -> list[tuple[str, int]]:
    """A script's --cases, 'stairs_up:1,flat:0' → [(kind, level)]: one of `families` at a ladder
    level 1-12, or one of `paper_kinds` at 0 (the paper's evaluation difficulty); anything else is
    one sentence."""
    from morphbench.terrain.generators import MAX_LEVEL, MIN_LEVEL

    cases = []
    for case in text.split(","):
        kind, _, level = case.partition(":")
        ok = level.isdigit() and ((kind in families and MIN_LEVEL <= int(level) <= MAX_LEVEL)
                                  or (kind in paper_kinds and int(level) == 0))
        if not ok:
            paper = f", or KIND:0 (the paper's difficulty) with KIND one of {', '.join(paper_kinds)}" if paper_kinds else ""
            raise MorphbenchError(f"--cases takes KIND:LEVEL with KIND one of {', '.join(families)} and LEVEL "
                                  f"{MIN_LEVEL}-{MAX_LEVEL}{paper}, comma separated; got {case!r}.")
        cases.append((kind, int(level)))
    return cases


def run(main: Callable[[], None]) -> None:
    """Call a script's main; a bad input (a MorphbenchError) is one sentence on stderr and exit status 2."""
    try:
        main()
    except MorphbenchError as error:
        print(f"error: {error}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
