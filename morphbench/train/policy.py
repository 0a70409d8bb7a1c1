"""Trained policies: run dir → jitted inference function; export to a NumPy-only .npz."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import morphbench._quiet_mjx  # noqa: F401, I001  (first: silences mjx's Warp notice before brax or mjx load it)
import jax
import numpy as np
from brax.training.agents.ppo import networks as ppo_networks

from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.rundir import check_policy_action
from morphbench.files import write_atomically
from morphbench.train import checkpoint
from morphbench.train.config import PPOConfig, check_networks
from morphbench.train.ppo import (
    TrainingState,
    initial_training_state,
    make_network,
    make_optimizer,
    policy_params,
    spread_constants,
)


def read_run_config(run_dir: str | Path) -> dict:
    """The run's record (config.json); `morphbench.rundir.read_record`."""
    return rundir.read_record(run_dir)


def _ppo_config(record: dict) -> PPOConfig:
    """The run's PPO settings, each checked as `--set` checks it: a crafted record cannot make the
    network a terabyte wide."""
    from morphbench.env.config import apply_overrides

    try:
        config = apply_overrides(PPOConfig(), rundir.ppo_settings(record))
        check_networks(config)
    except (MorphbenchError, TypeError, AttributeError) as error:
        raise MorphbenchError(f"The run's PPO settings in its {rundir.CONFIG} do not fit this morphbench ({error})") from None
    return config


def _load(run_dir: str | Path, which: str):
    """The checkpoint's training state, with the run's record, PPO config and network."""
    record = read_run_config(run_dir)
    config = _ppo_config(record)
    network = make_network(record["observation_size"], record["action_size"], config)
    template = initial_training_state(network, make_optimizer(config), record["observation_size"], 0)
    state = checkpoint.load(rundir.checkpoint_path(run_dir, which), template)
    return state, record, config, network


def load_training_state(run_dir: str | Path, which: str = "latest") -> tuple[TrainingState, dict]:
    state, record, _, _ = _load(run_dir, which)
    return state, record


GAUSS_HERMITE_NODES = 64
"""Quadrature points of the squashed mean: within 2e-5 of E[tanh(u)] for spreads up to 2 (tests/test_train.py),
where 16 points are 5e-3 off; the quick preset's learned spreads start at 0.7 and end near 0.5."""
_NODES, _WEIGHTS = np.polynomial.hermite.hermgauss(GAUSS_HERMITE_NODES)
_NODES, _WEIGHTS = (_NODES * np.sqrt(2.0)).astype(np.float32), (_WEIGHTS / np.sqrt(np.pi)).astype(np.float32)


def squashed_mean(loc, scale, xp=np):
    """E[tanh(u)] for u ~ N(loc, scale²), elementwise, by Gauss–Hermite quadrature (NumPy or jax.numpy).

    PPO trains the tanh-normal's samples, so this is the action the policy took on average in
    training. tanh(loc), the "mode" Brax's inference returns, is larger in magnitude wherever the
    spread is wide: plain Spot seed 0 ran 0.67 m/s for 0.5 with it, 0.60 with the mean."""
    return xp.tanh(loc[..., None] + scale[..., None] * _NODES) @ _WEIGHTS


def load_policy(run_dir: str | Path, which: str = "best", action: str = "mean") -> Callable:
    """obs [..., obs_size] → action [..., action_size] in [−1, 1], deterministic: the tanh-normal's
    mean (`squashed_mean`) or, with action='mode', tanh of its pre-squash mean (Brax's inference)."""
    from brax.training.distribution import NormalTanhDistribution

    check_policy_action(action)
    state, _, _, network = _load(run_dir, which)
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


def load_sampling_policy(run_dir: str | Path, which: str = "latest") -> Callable:
    """(obs, key) → a sampled action: the policy as it acted in training (benchmarks/policy_action.py)."""
    state, _, _, network = _load(run_dir, which)
    policy = ppo_networks.make_inference_fn(network)(policy_params(state), deterministic=False)
    return jax.jit(lambda obs, key: policy(obs, key)[0])


def export_numpy(run_dir: str | Path, out_path: str | Path, which: str = "best") -> Path:
    """The policy and its observation normaliser as a plain .npz for `NumpyPolicy`."""
    state, record, config, network = _load(run_dir, which)
    layers = state.params.policy["params"]
    names = sorted((n for n in layers if n.startswith("hidden_")), key=lambda n: int(n.split("_")[-1]))
    min_std, var_scale = spread_constants(network.parametric_action_distribution)
    arrays = {
        "obs_mean": np.asarray(state.normalizer_params.mean),
        "obs_std": np.asarray(state.normalizer_params.std),
        "normalize": np.asarray(config.normalize_observations),
        "activation": np.asarray(config.activation),
        "action_size": np.asarray(record["action_size"]),
        "min_std": np.asarray(min_std, np.float32),  # scale = (softplus(raw) + min_std) × var_scale
        "var_scale": np.asarray(var_scale, np.float32),
    }
    if "spread" in layers:  # action_std="parameter": the raw spread is a parameter, not an output
        arrays["spread"] = np.asarray(layers["spread"])
    for index, name in enumerate(names):
        arrays[f"kernel_{index}"] = np.asarray(layers[name]["kernel"])
        arrays[f"bias_{index}"] = np.asarray(layers[name]["bias"])
    out_path = Path(out_path)
    write_atomically(out_path, lambda tmp: np.savez(tmp, **arrays))
    return out_path


class NumpyPolicy:
    """The deterministic policy with NumPy alone: normalise, MLP, then the tanh-normal's mean
    (`squashed_mean`) or, with action='mode', tanh of its pre-squash mean, as `load_policy`."""

    _ACTIVATIONS = {
        "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0))),
        "relu": lambda x: np.maximum(x, 0),
        "tanh": np.tanh,
        "swish": lambda x: x / (1 + np.exp(-x)),
    }

    def __init__(self, path: str | Path, action: str = "mean"):
        self.action = check_policy_action(action)
        with np.load(path, allow_pickle=False) as data:
            if action == "mean" and "min_std" not in data.files:
                raise MorphbenchError(f"{str(path)!r} was exported without the policy's spread (morphbench before "
                                      f"2026-12-16): export it again, or act by the mode (action='mode').")
            self.min_std, self.var_scale = float(data.get("min_std", 0)), float(data.get("var_scale", 1))
            self.spread = data["spread"] if "spread" in data.files else None
            self.mean, self.std = data["obs_mean"], data["obs_std"]
            self.normalize = bool(data["normalize"])
            self.activation = self._ACTIVATIONS[str(data["activation"])]
            self.action_size = int(data["action_size"])
            count = sum(1 for k in data.files if k.startswith("kernel_"))
            self.layers = [(data[f"kernel_{i}"], data[f"bias_{i}"]) for i in range(count)]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, np.float32)
        if self.normalize:
            x = (x - self.mean) / self.std
        for i, (kernel, bias) in enumerate(self.layers):
            x = x @ kernel + bias
            if i < len(self.layers) - 1:
                x = self.activation(x)
        loc = x[..., : self.action_size]
        if self.action == "mode":
            return np.tanh(loc)
        raw = np.broadcast_to(self.spread, loc.shape) if self.spread is not None else x[..., self.action_size:]
        scale = (np.logaddexp(raw, 0.0) + self.min_std) * self.var_scale  # softplus
        return squashed_mean(loc, scale.astype(np.float32))
