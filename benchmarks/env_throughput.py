"""Env steps per second of the task, next to the raw physics limit on the same machine, side by side.

Usage: python benchmarks/env_throughput.py [--envs 256,1024] [--strokes 0,0.15] [--terrains flat,curriculum]
                                           [--mjx-envs 64] [--threads 2] [--iterations 20] [--repeats 5]

For each stroke (12 or 16 actuated joints), terrain and env count: (a) the `mujoco` backend: the
jitted batched step that training takes (`wrap_for_training(env).step`: the full task, with
observations, rewards, curriculum, randomisation, and the auto-reset only where an episode ended),
random actions in ±0.3, beside it plain `jax.vmap(env.step)` (every robot's next episode built at
every step) and how many episodes the timed steps ended; (b) the task's physics callback alone, numpy in and out, on
the states (a) visited; (c) the raw limit: `mujoco.rollout` on the task's own randomised models,
same substeps, same threads, from exactly the states (a)'s timed steps started from, at the joint
targets its actions give, with no task logic; (d) on flat ground also the same replay on the plain
model scene of `morphbench model` (a ground plane, no terrain). Ratios are (a) × substeps / (c)
and / (d). (e) the `mjx` backend on the CPU at a small env count (its compile alone takes about a
minute here). (f) The preset's training (`--training-preset`, the quick one: flat ground, 256
robots): env steps/s of `Learner.iteration`, PPO's update included, against its own task's
env.step at the same robot count, timed in turn.

Until 2026-12-18 (c) and (d) stepped every robot from its spawn pose again and again (the first
20 ms of an episode, every foot just set down) while the task walked on into other states; the
replay makes both sides do the same physics.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import time

import jax
import mujoco
import numpy as np
from mujoco import rollout

import morphbench
from morphbench.env import wrap_for_training
from morphbench.errors import MorphbenchError
from morphbench.model import compile_model
from morphbench.morphology import Morphology


def _actions(env, num_envs: int) -> jax.Array:
    return 0.3 * jax.random.uniform(jax.random.PRNGKey(1), (num_envs, env.action_size), minval=-1, maxval=1)


@functools.cache
def _compiled(env) -> tuple:
    """jit(vmap(reset)), and the training's step and jit(vmap(step)) of one env, built once."""
    batched = wrap_for_training(env)
    return jax.jit(batched.reset), {"training": jax.jit(batched.step), "vmap": jax.jit(jax.vmap(env.step))}


def env_steps_per_s(env, num_envs: int, iterations: int, visited: list | None = None,
                    ended: list | None = None, step: str = "training") -> float:
    """Timed batched step of the full task (`step`: "training" or "vmap"); `visited`, if given,
    receives the (qpos, qvel, variant) each timed step started from, and `ended` how many episodes
    it ended (collected in a second, untimed pass: the steps are deterministic)."""
    reset, steps = _compiled(env)
    step = steps[step]
    actions = _actions(env, num_envs)
    start_state = step(reset(jax.random.split(jax.random.PRNGKey(0), num_envs)), actions)
    jax.block_until_ready(start_state.obs)
    state = start_state
    start = time.perf_counter()
    for _ in range(iterations):
        state = step(state, actions)
    jax.block_until_ready(state.obs)
    elapsed = time.perf_counter() - start
    if visited is not None:
        state = start_state
        for _ in range(iterations):
            visited.append(tuple(np.asarray(x) for x in
                                 (state.pipeline_state.qpos, state.pipeline_state.qvel, state.info["variant"])))
            state = step(state, actions)
            if ended is not None:
                ended.append(int(state.done.sum()))
    return num_envs * iterations / elapsed


def _targets(env, num_envs: int) -> np.ndarray:
    layout = env.layout
    return np.clip(layout.default_joint_pos + layout.action_scale * np.asarray(_actions(env, num_envs)),
                   layout.ctrl_low, layout.ctrl_high)


def _replayed_physics_steps_per_s(env, visited: list, threads: int, model: mujoco.MjModel | None = None) -> float:
    """mujoco.rollout from exactly the states the task's timed steps started from, at the same
    targets, with no task logic: the physics the task did, alone. The states are packed as the
    task's callback packs them (`start_states`), on each robot's randomised model; or, given
    `model` (the plain scene, say; it must have the task's joints), on that one model for all."""
    physics = env.physics
    substeps, num_envs = physics.substeps, visited[0][0].shape[0]
    controls = np.repeat(_targets(env, num_envs)[:, None, :], substeps, axis=1)
    starts = [([model] * num_envs if model is not None else physics.variant_models(variant),
               physics.start_states(qpos, qvel)) for qpos, qvel, variant in visited]
    datas = [mujoco.MjData(model if model is not None else physics.model) for _ in range(threads)]
    with rollout.Rollout(nthread=threads) as runner:
        runner.rollout(starts[0][0], datas, starts[0][1], controls, nstep=substeps)  # warm-up
        start = time.perf_counter()
        for models, state in starts:
            runner.rollout(models, datas, state, controls, nstep=substeps, skip_checks=True)
        elapsed = time.perf_counter() - start
    return num_envs * substeps * len(visited) / elapsed


def _callback_physics_steps_per_s(env, visited: list) -> float:
    """The task's physics callback alone (numpy in, numpy out: its conversions and mujoco.rollout),
    called on the same states outside JAX."""
    substeps, num_envs = env.physics.substeps, visited[0][0].shape[0]
    ctrl = _targets(env, num_envs).astype(np.float32)
    args = [(qpos, qvel, ctrl, variant) for qpos, qvel, variant in visited]
    env.physics.step_batch(*args[0])
    start = time.perf_counter()
    for a in args:
        env.physics.step_batch(*a)
    return num_envs * substeps * len(visited) / (time.perf_counter() - start)


def training_against_task(stroke: float, preset: str, iterations: int, repeats: int) -> tuple[float, float, int]:
    """Env steps/s of the preset's training (`Learner.iteration`: unroll, then PPO's update) and of
    its task's own env.step at the same robot count, timed in turn; medians."""
    from harness import preset_learner

    from morphbench.train.config import resolve_config

    config = resolve_config(preset)
    env = morphbench.make_env(stroke, config.terrain, "mujoco", 0, **dict(config.task_overrides))
    learner, state, env_state = preset_learner(env, config.ppo)
    state, env_state, _ = learner.iteration(state, env_state)
    jax.block_until_ready(state)
    task, training = [], []
    runs = max(1, iterations // config.ppo.unroll_length)
    for _ in range(repeats):
        task.append(env_steps_per_s(env, config.ppo.num_envs, iterations))
        start = time.perf_counter()
        for _ in range(runs):
            state, env_state, _ = learner.iteration(state, env_state)
        jax.block_until_ready(state)
        training.append(runs * config.ppo.env_steps_per_iteration / (time.perf_counter() - start))
    return float(np.median(task)), float(np.median(training)), env.action_size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="256,1024")
    parser.add_argument("--strokes", default="0,0.15")
    parser.add_argument("--terrains", default="flat,curriculum")
    parser.add_argument("--mjx-envs", default="64")
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--training-preset", default="quick",
                        help="the preset whose training is set against its task (empty: skip)")
    parser.add_argument("--training-iterations", type=int, default=48,
                        help="control steps per timing of the training table: whole PPO iterations of them")
    args = parser.parse_args()
    if min(args.repeats, args.iterations, args.training_iterations) < 1:
        raise MorphbenchError("--repeats, --iterations and --training-iterations must be at least 1.")
    if args.training_preset:
        from morphbench.train.config import resolve_config

        resolve_config(args.training_preset)  # an unknown preset is refused before any timing
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__} "
          f"({jax.devices()[0].platform}), mujoco {mujoco.__version__}; threads {args.threads}")
    print("| stroke | joints | terrain | envs | episodes ended per step | vmap(env.step) env steps/s "
          "| task env steps/s | task physics steps/s | callback alone "
          "| rollout of the same states, task model | ratio | the same on the plain scene | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for stroke in [float(s) for s in args.strokes.split(",")]:
        plain = compile_model(Morphology(stroke))
        for terrain in args.terrains.split(","):
            env = morphbench.make_env(stroke, terrain=terrain, backend="mujoco", threads=args.threads)
            substeps = env.physics.substeps
            for num_envs in [int(n) for n in args.envs.split(",")]:
                visited, ended = [], []
                env_steps_per_s(env, num_envs, args.iterations, visited, ended)
                # The host's speed drifts by tens of per cent within minutes: the four are timed in
                # turn, `--repeats` times, and each figure is its median.
                times = {"vmap": [], "task": [], "callback": [], "raw": [], "plain": []}
                for _ in range(args.repeats):
                    times["vmap"].append(env_steps_per_s(env, num_envs, args.iterations, step="vmap"))
                    times["task"].append(env_steps_per_s(env, num_envs, args.iterations) * substeps)
                    times["callback"].append(_callback_physics_steps_per_s(env, visited))
                    times["raw"].append(_replayed_physics_steps_per_s(env, visited, args.threads))
                    if terrain == "flat":
                        times["plain"].append(_replayed_physics_steps_per_s(env, visited, args.threads, model=plain))
                task, callback, raw = (float(np.median(times[k])) for k in ("task", "callback", "raw"))
                cells = [f"{stroke:g}", str(env.action_size), terrain, str(num_envs), f"{np.mean(ended):.1f}",
                         f"{np.median(times['vmap']):,.0f}", f"{task / substeps:,.0f}",
                         f"{task:,.0f}", f"{callback:,.0f}", f"{raw:,.0f}", f"{task / raw:.2f}"]
                if terrain == "flat":
                    scene = float(np.median(times["plain"]))
                    cells += [f"{scene:,.0f}", f"{task / scene:.2f}"]
                else:
                    cells += ["–", "–"]
                print("| " + " | ".join(cells) + " |", flush=True)
    if args.training_preset:
        print(f"\n| stroke | joints | preset | task env steps/s | training env steps/s, PPO included | ratio |")
        print("| --- | --- | --- | --- | --- | --- |")
        for stroke in [float(s) for s in args.strokes.split(",")]:
            task, training, joints = training_against_task(stroke, args.training_preset, args.training_iterations,
                                                           args.repeats)
            print(f"| {stroke:g} | {joints} | {args.training_preset} | {task:,.0f} | {training:,.0f} "
                  f"| {training / task:.2f} |", flush=True)
    mjx_env = morphbench.make_env(0.15, terrain="curriculum", backend="mjx")
    for num_envs in [int(n) for n in args.mjx_envs.split(",") if n]:
        rate = env_steps_per_s(mjx_env, num_envs, max(2, args.iterations // 10))
        print(f"| 0.15 | 16 | curriculum, mjx on the CPU | {num_envs} | {rate:,.0f} | {rate * mjx_env.physics.substeps:,.0f} "
              f"| – | – | – | – | – |", flush=True)


if __name__ == "__main__":
    from harness import run

    run(main)
