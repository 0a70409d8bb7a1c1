"""Trained policies: run dir → jitted inference function (exports: `morphbench.evaluate.export`)."""

from __future__ import annotations

from typing import Callable

import morphbench._quiet_mjx  # noqa: F401, I001  (first: silences mjx's Warp notice before brax or mjx load it)
import jax
import numpy as np
from brax.training.agents.ppo import networks as ppo_networks

from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.rundir import RunLike, check_policy_action
from morphbench.train import checkpoint
from morphbench.train.config import PPOConfig, check_networks
from morphbench.train.ppo import (
    TrainingState,
    initial_training_state,
    make_network,
    make_optimizer,
    policy_params,
)


def _ppo_config(run: rundir.RunRecord) -> PPOConfig:
    """The run's PPO settings, each checked as `--set` checks it: a crafted record cannot make the
    network a terabyte wide."""
    from morphbench.env.config import apply_overrides

    try:
        config = apply_overrides(PPOConfig(), dict(run.ppo_settings))
        check_networks(config)
    except (MorphbenchError, TypeError, AttributeError) as error:
        raise MorphbenchError(f"The run's PPO settings in its {rundir.CONFIG} do not fit this morphbench ({error})") from None
    return config


def load_run(run: RunLike, which: str):
    """The checkpoint's training state, with the run's record, PPO config and network."""
    run = rundir.read_run(run)
    config = _ppo_config(run)
    network = make_network(run.observation_size, run.action_size, config, run.policy_observation_size)
    template = initial_training_state(network, make_optimizer(config), run.observation_size, 0)
    state = checkpoint.load_acting_state(run.checkpoint(which), template)
    return state, run.record, config, network


def load_training_state(run: RunLike, which: str = "latest") -> tuple[TrainingState, dict]:
    """The whole training state, to train on: a policy checkpoint (a shipped policy) is refused."""
    run = rundir.read_run(run)
    checkpoint.refuse_policy_only(run.checkpoint(which))
    state, record, _, _ = load_run(run, which)
    return state, record


GAUSS_HERMITE_NODES = 64
"""Quadrature points of the squashed mean: within 2e-5 of E[tanh(u)] for spreads up to 2 (tests/test_train.py),
where 16 points are 5e-3 off; the quick preset's learned spreads start at 0.7 and end near 0.5."""
HERMITE_NODES, HERMITE_WEIGHTS = np.polynomial.hermite.hermgauss(GAUSS_HERMITE_NODES)
# For z ~ N(0, 1): E[f(z)] ≈ Σ w_k f(z_k).
HERMITE_NODES = (HERMITE_NODES * np.sqrt(2.0)).astype(np.float32)
HERMITE_WEIGHTS = (HERMITE_WEIGHTS / np.sqrt(np.pi)).astype(np.float32)


def squashed_mean(loc, scale, xp=np):
    """E[tanh(u)] for u ~ N(loc, scale²), elementwise, by Gauss–Hermite quadrature (NumPy or jax.numpy).

    PPO trains the tanh-normal's samples, so this is the action the policy took on average in
    training. tanh(loc), the "mode" Brax's inference returns, is larger in magnitude wherever the
    spread is wide: plain Spot seed 0 ran 0.67 m/s for 0.5 with it, 0.60 with the mean."""
    return xp.tanh(loc[..., None] + scale[..., None] * HERMITE_NODES) @ HERMITE_WEIGHTS


def load_policy(run: RunLike, which: str = "best", action: str = "mean") -> Callable:
    """obs [..., obs_size] → action [..., action_size] in [−1, 1], deterministic: the tanh-normal's
    mean (`squashed_mean`) or, with action='mode', tanh of its pre-squash mean (Brax's inference)."""
    from brax.training.distribution import NormalTanhDistribution

    check_policy_action(action)
    state, _, _, network = load_run(run, which)
    if action == "mode":
        policy = ppo_networks.make_inference_fn(network)(policy_params(state), deterministic=True)
        key = jax.random.PRNGKey(0)
        return jax.jit(lambda obs: policy(obs, key)[0])
    distribution = network.parametric_action_distribution
    assert isinstance(distribution, NormalTanhDistribution), type(distribution)
    normalizer, params, _ = policy_params(state)

    def mean_action(obs):
        normal = distribution.create_dist(network.policy_network.apply(normalizer, params, obs))
        return squashed_mean(normal.loc, normal.scale, jax.numpy)

    return jax.jit(mean_action)


def load_sampling_policy(run: RunLike, which: str = "latest") -> Callable:
    """(obs, key) → a sampled action: the policy as it acted in training (docs/experiments/scripts/policy_action.py)."""
    state, _, _, network = load_run(run, which)
    policy = ppo_networks.make_inference_fn(network)(policy_params(state), deterministic=False)
    return jax.jit(lambda obs, key: policy(obs, key)[0])
