"""What PPO's update costs on this machine, per sample, against what its arithmetic allows.

Usage: python benchmarks/ppo_update.py [--presets quick,paper] [--stroke 0.15] [--repeats 5]

For each preset: one batch is collected with the preset's own env and networks, then
`Learner.update` (epochs × minibatches of SGD, then the observation statistics) is timed on that
fixed batch after its compile. The arithmetic is counted from the network sizes (a multiply-add is
2 FLOP; a backward pass costs twice the forward), and set against two plain float32 matrix
products timed in the same run: one of the update's own largest layer shape, one large (the
machine's peak for a dense product). In turn with the update, the same minibatches go through the
two networks alone, forward and backward, with a plain sum for a loss and no optimiser: the part
of the update that nothing short of less arithmetic removes. Both are medians of `--repeats`.
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np
from harness import preset_learner, run, seconds_per_call

from morphbench.env import make_env
from morphbench.train.config import resolve_config


def mlp_multiply_adds(widths: list[int]) -> int:
    return sum(a * b for a, b in zip(widths[:-1], widths[1:]))


def update_flop(ppo, observation_size: int, action_size: int) -> float:
    """FLOP of one update: every sample through both networks, forward and backward, each epoch."""
    policy = mlp_multiply_adds([observation_size, *ppo.policy_hidden_layers, 2 * action_size])
    value = mlp_multiply_adds([observation_size, *ppo.value_hidden_layers, 1])
    samples = ppo.env_steps_per_iteration * ppo.num_updates_per_batch
    bootstrap = ppo.num_envs * ppo.num_updates_per_batch  # the value of each trajectory's last state
    return 2 * 3 * (samples * (policy + value) + bootstrap * value)


def matmul_gflops(m: int, k: int, n: int, repeats: int) -> float:
    a = jnp.ones((m, k), jnp.float32)
    b = jnp.ones((k, n), jnp.float32)
    product = jax.jit(lambda x, y: x @ y)
    return 2 * m * k * n / seconds_per_call(lambda: product(a, b), repeats) / 1e9


def networks_alone(learner, state, data, ppo):
    """A callable doing what every update must: each minibatch (the same count and size) through
    both networks, forward and backward, the observations normalised as the loss does."""
    network = learner.network
    observation = data.observation  # [env, time, obs], split by envs as the update's shuffle does
    minibatches = jnp.reshape(observation, (ppo.num_minibatches, -1) + observation.shape[1:])
    every_minibatch = jnp.concatenate([minibatches] * ppo.num_updates_per_batch)  # of every epoch

    def outputs(params, observation):
        policy = network.policy_network.apply(state.normalizer_params, params.policy, observation)
        value = network.value_network.apply(state.normalizer_params, params.value, observation)
        return jnp.sum(policy) + jnp.sum(value)

    gradients = jax.jit(lambda params, batches: jax.lax.map(lambda batch: jax.grad(outputs)(params, batch), batches))
    return lambda: gradients(state.params, every_minibatch)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--presets", default="quick,paper")
    parser.add_argument("--stroke", type=float, default=0.15)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    rows = []
    for preset in args.presets.split(","):
        config = resolve_config(preset)
        ppo = config.ppo
        env = make_env(args.stroke, "flat", "mujoco", 0, **dict(config.task_overrides))
        learner, state, env_state = preset_learner(env, ppo)
        _, data, _ = jax.jit(learner.collect)(state, env_state, jax.random.PRNGKey(2))
        update = jax.jit(learner.update)
        # In turn, so that the host's drift (±15% within minutes here) falls on both alike.
        timed = {"update": lambda: update(state, data, jax.random.PRNGKey(3)),
                 "alone": networks_alone(learner, state, data, ppo)}
        times = {name: [] for name in timed}
        for _ in range(args.repeats):
            for name, call in timed.items():
                times[name].append(seconds_per_call(call, 1))
        seconds, alone = (float(np.median(times[name])) for name in timed)
        flop = update_flop(ppo, env.observation_size, env.action_size)
        minibatch = ppo.env_steps_per_iteration // ppo.num_minibatches
        widest = max(ppo.value_hidden_layers[0], ppo.policy_hidden_layers[0])
        layer = matmul_gflops(minibatch, env.observation_size, widest, 4 * args.repeats)
        rows.append((preset, ppo, seconds, alone, flop, minibatch, widest, layer, env.observation_size))
    peak = matmul_gflops(2048, 2048, 2048, args.repeats)
    print(f"stroke {args.stroke:g} m, {jax.device_count()} {jax.devices()[0].platform} device(s); "
          f"large matmul (2048³): {peak:.0f} GFLOP/s")
    print("| preset | networks (policy; value) | samples × epochs | update ms | the networks alone, ms (share) | "
          "µs per sample-epoch | GFLOP | GFLOP/s | one first-layer matmul GFLOP/s | share of the large matmul's rate |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for preset, ppo, seconds, alone, flop, minibatch, widest, layer, obs in rows:
        samples = ppo.env_steps_per_iteration
        print(f"| {preset} | {list(ppo.policy_hidden_layers)}; {list(ppo.value_hidden_layers)} | "
              f"{samples:,} × {ppo.num_updates_per_batch} | {1e3 * seconds:,.0f} | "
              f"{1e3 * alone:,.0f} ({alone / seconds:.0%}) | "
              f"{1e6 * seconds / (samples * ppo.num_updates_per_batch):.1f} | {flop / 1e9:.1f} | "
              f"{flop / seconds / 1e9:.0f} | {layer:.0f} ({minibatch} × {obs} × {widest}) | "
              f"{flop / seconds / 1e9 / peak:.0%} |")


if __name__ == "__main__":
    run(main)
