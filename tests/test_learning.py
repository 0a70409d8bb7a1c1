"""The learning test: the quick recipe, cut short, must teach Spot to walk forward when told to.

This is the guard against a change that silently stops learning (a reward sign, an observation
scale, a broken auto-reset): a few minutes of real PPO on the CPU, then the walking benchmark's
forward command. The budget and threshold come from snapshots of this very training every 10
iterations (docs/learning.md, "The learning test"): its deterministic policy, acting by its mean,
falls at 100–140 iterations, first walks steadily at 150 (3.5 m, none falling) and covers 4.0–5.4 m
in every snapshot from 160 to 400, none falling; this test stops at LEARNING_ITERATIONS and asks for
a fifth of the commanded distance.
"""

from __future__ import annotations

import numpy as np
import pytest

from morphbench.evaluate.walk import WALK_COMMANDS, walk_benchmark
from morphbench.train.config import resolve_config
from morphbench.train.policy import NumpyPolicy, export_numpy, load_policy
from morphbench.train.runner import train

LEARNING_ITERATIONS = 220
"""× 256 robots × 24 steps ≈ 1.35 M env steps: 70 iterations after the first snapshot that walked
steadily (150). The test guards seed 0's training, not every seed's: seeds differ in when they
first walk (docs/learning.md)."""
MIN_FORWARD_M = 1.0
"""Of 5 m commanded (0.5 m/s for 10 s); a standing policy covers about 0.05 m."""


@pytest.fixture(scope="module")
def learned_run(tmp_path_factory):
    config = resolve_config("quick", {"iterations": LEARNING_ITERATIONS, "checkpoint_every": LEARNING_ITERATIONS})
    return train(0.15, config, tmp_path_factory.mktemp("learning") / "run", seed=0, backend="mujoco",
                 print_fn=lambda _: None)


def test_the_quick_recipe_learns_to_walk_forward(learned_run):
    summary = walk_benchmark(learned_run, robots=8, commands=WALK_COMMANDS[:1])
    forward = summary["results"][0]
    assert forward["fell"] == 0, forward
    assert forward["mean_along"] >= MIN_FORWARD_M, forward


def test_the_numpy_export_of_a_learned_spread_policy_acts_as_it_does(learned_run, tmp_path):
    # The quick preset learns one spread per action (a parameter, not a network output): the export
    # carries it, so the NumPy policy's mean action is the JAX one.
    exported = NumpyPolicy(export_numpy(learned_run, tmp_path / "policy.npz", "latest"))
    assert exported.spread is not None and exported.spread.shape == (16,)
    obs = np.random.default_rng(0).normal(size=(16, 291)).astype(np.float32)
    np.testing.assert_allclose(exported(obs), np.asarray(load_policy(learned_run, "latest")(obs)), atol=1e-5)
