"""Env steps per second of the task, next to the raw physics limit on the same machine, side by side.

Usage: python benchmarks/env_throughput.py [--envs 256,1024] [--strokes 0,0.15] [--terrains flat,curriculum]
                                           [--mjx-envs 64] [--threads 2]

For each stroke (12 or 16 actuated joints), terrain and env count: (a) the `mujoco` backend: jitted,
vmapped `env.step` of the full task (observations, rewards, curriculum, randomisation,
auto-reset), random actions in ±0.3; (b) the raw limit: `mujoco.rollout` stepping the task's own
model, same substeps, same threads, from the same states, at the joint targets those actions
give, with no task logic; (c) on flat ground also `mujoco.rollout` on the plain model scene of
`morphbench model` (a ground plane, no terrain) with the same targets. Ratios are (a) × substeps
/ (b) and / (c). (d) the `mjx` backend on the CPU at a small env count (its compile alone takes
about a minute here).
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
from morphbench.model import compile_model
from morphbench.morphology import Morphology


def _actions(env, num_envs: int) -> jax.Array:
    return 0.3 * jax.random.uniform(jax.random.PRNGKey(1), (num_envs, env.action_size), minval=-1, maxval=1)


def env_steps_per_s(env, num_envs: int, iterations: int) -> float:
    reset = jax.jit(jax.vmap(env.reset))
    step = jax.jit(jax.vmap(env.step))
    state = reset(jax.random.split(jax.random.PRNGKey(0), num_envs))
    actions = _actions(env, num_envs)
    state = step(state, actions)
    jax.block_until_ready(state.obs)
    start = time.perf_counter()
    for _ in range(iterations):
        state = step(state, actions)
    jax.block_until_ready(state.obs)
    return num_envs * iterations / (time.perf_counter() - start)


def _raw_physics_steps_per_s(env, model: mujoco.MjModel, num_envs: int, iterations: int, threads: int) -> float:
    """mujoco.rollout on `model` from the env's start states, at the targets of the env's actions."""
    substeps, layout = env.physics.substeps, env.layout
    state = np.zeros((num_envs, mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    reset = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), num_envs))
    state[:, 0] = 1.0
    state[:, 1:1 + model.nq] = np.asarray(reset.pipeline_state.qpos)
    targets = np.clip(layout.default_joint_pos + layout.action_scale * np.asarray(_actions(env, num_envs)),
                      layout.ctrl_low, layout.ctrl_high)
    controls = np.repeat(targets[:, None, :], substeps, axis=1)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    models = [model] * num_envs
    with rollout.Rollout(nthread=threads) as runner:
        runner.rollout(models, datas, state, controls, nstep=substeps)
        start = time.perf_counter()
        for _ in range(iterations):
            runner.rollout(models, datas, state, controls, nstep=substeps)
        elapsed = time.perf_counter() - start
    return num_envs * substeps * iterations / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="256,1024")
    parser.add_argument("--strokes", default="0,0.15")
    parser.add_argument("--terrains", default="flat,curriculum")
    parser.add_argument("--mjx-envs", default="64")
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--iterations", type=int, default=20)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__} "
          f"({jax.devices()[0].platform}), mujoco {mujoco.__version__}; threads {args.threads}")
    print("| stroke | joints | terrain | envs | task env steps/s | task physics steps/s | rollout, task model | ratio "
          "| rollout, plain scene | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for stroke in [float(s) for s in args.strokes.split(",")]:
        plain = compile_model(Morphology(stroke))
        for terrain in args.terrains.split(","):
            env = morphbench.make_env(stroke, terrain=terrain, backend="mujoco", threads=args.threads)
            substeps = env.physics.substeps
            for num_envs in [int(n) for n in args.envs.split(",")]:
                task = env_steps_per_s(env, num_envs, args.iterations) * substeps
                raw = _raw_physics_steps_per_s(env, env.physics._model, num_envs, args.iterations, args.threads)
                cells = [f"{stroke:g}", str(env.action_size), terrain, str(num_envs), f"{task / substeps:,.0f}",
                         f"{task:,.0f}", f"{raw:,.0f}", f"{task / raw:.2f}"]
                if terrain == "flat":
                    scene = _raw_physics_steps_per_s(env, plain, num_envs, args.iterations, args.threads)
                    cells += [f"{scene:,.0f}", f"{task / scene:.2f}"]
                else:
                    cells += ["–", "–"]
                print("| " + " | ".join(cells) + " |", flush=True)
    mjx_env = morphbench.make_env(0.15, terrain="curriculum", backend="mjx")
    for num_envs in [int(n) for n in args.mjx_envs.split(",") if n]:
        rate = env_steps_per_s(mjx_env, num_envs, max(2, args.iterations // 10))
        print(f"| 0.15 | 16 | curriculum, mjx on the CPU | {num_envs} | {rate:,.0f} | {rate * mjx_env.physics.substeps:,.0f} "
              f"| – | – | – | – |", flush=True)


if __name__ == "__main__":
    main()
