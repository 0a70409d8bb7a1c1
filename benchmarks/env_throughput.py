"""Env steps per second of both backends, next to the raw physics limit on the same machine.

Usage: python benchmarks/env_throughput.py [--envs 256,1024,4096] [--mjx-envs 64] [--threads 2]

For each env count: (a) the `mujoco` backend: jitted, vmapped `env.step` of the full task
(observations, rewards, curriculum, auto-reset) on the curriculum map, stroke 0.15 m; (b) the raw
limit: `mujoco.rollout` stepping the same model, same substeps, same threads, from the same states,
with no task logic; the ratio (a) × substeps / (b). (c) the `mjx` backend on the CPU, at a small
env count (its compile alone takes about a minute here).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import jax
import mujoco
import numpy as np
from mujoco import rollout

import morphbench


def _env_steps_per_s(env, num_envs: int, iterations: int) -> float:
    reset = jax.jit(jax.vmap(env.reset))
    step = jax.jit(jax.vmap(env.step))
    state = reset(jax.random.split(jax.random.PRNGKey(0), num_envs))
    actions = 0.3 * jax.random.uniform(jax.random.PRNGKey(1), (num_envs, env.action_size), minval=-1, maxval=1)
    state = step(state, actions)
    jax.block_until_ready(state.obs)
    start = time.perf_counter()
    for _ in range(iterations):
        state = step(state, actions)
    jax.block_until_ready(state.obs)
    return num_envs * iterations / (time.perf_counter() - start)


def _raw_physics_steps_per_s(env, num_envs: int, iterations: int, threads: int) -> float:
    backend = env.physics
    model = backend._model
    state = np.zeros((num_envs, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    reset = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), num_envs))
    state[:, 1:1 + model.nq] = np.asarray(reset.pipeline_state.qpos)
    controls = np.tile(model.key_ctrl[0], (num_envs, backend.substeps, 1))
    datas = [mujoco.MjData(model) for _ in range(threads)]
    models = [model] * num_envs
    with rollout.Rollout(nthread=threads) as runner:
        runner.rollout(models, datas, state, controls, nstep=backend.substeps)
        start = time.perf_counter()
        for _ in range(iterations):
            runner.rollout(models, datas, state, controls, nstep=backend.substeps)
        elapsed = time.perf_counter() - start
    return num_envs * backend.substeps * iterations / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="256,1024,4096")
    parser.add_argument("--mjx-envs", default="64")
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--iterations", type=int, default=20)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__} "
          f"({jax.devices()[0].platform}), mujoco {mujoco.__version__}; threads {args.threads}")
    env = morphbench.make_env(0.15, terrain="curriculum", backend="mujoco", threads=args.threads)
    substeps = env.physics.substeps
    print("| backend | envs | env steps/s | physics steps/s (× substeps) | raw rollout physics steps/s | ratio |")
    print("| --- | --- | --- | --- | --- | --- |")
    for num_envs in [int(n) for n in args.envs.split(",")]:
        env_rate = _env_steps_per_s(env, num_envs, args.iterations)
        raw = _raw_physics_steps_per_s(env, num_envs, args.iterations, args.threads)
        print(f"| mujoco | {num_envs} | {env_rate:,.0f} | {env_rate * substeps:,.0f} | {raw:,.0f} | "
              f"{env_rate * substeps / raw:.2f} |", flush=True)
    mjx_env = morphbench.make_env(0.15, terrain="curriculum", backend="mjx")
    for num_envs in [int(n) for n in args.mjx_envs.split(",") if n]:
        rate = _env_steps_per_s(mjx_env, num_envs, max(2, args.iterations // 10))
        print(f"| mjx (CPU) | {num_envs} | {rate:,.0f} | {rate * substeps:,.0f} | – | – |", flush=True)


if __name__ == "__main__":
    main()
