"""Where one PPO iteration of a preset spends its time: physics, task logic, policy, update.

Usage: python benchmarks/iteration_profile.py [--preset quick] [--stroke 0.15] [--repeats 8]

Times, each after its compile, on the preset's own env and networks:
  iteration      `Learner.iteration`: the unroll of every robot, then epochs × minibatches of SGD
  unroll         the unroll alone (policy + env.step, with MuJoCo C's physics)
  update         iteration − unroll
  unroll, no physics   the unroll with the physics call replaced by "stay where you are", so what
                 is left is the task logic (observation, rewards, resets) and the policy
  env.step, no physics / policy: one control step of each, for all robots
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
from harness import preset_learner, run, seconds_per_call

from morphbench.env import make_env
from morphbench.train.config import resolve_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--stroke", type=float, default=0.15)
    parser.add_argument("--repeats", type=int, default=8)
    args = parser.parse_args()
    config = resolve_config(args.preset)
    ppo = config.ppo

    def learner_on(env):
        learner, state, env_state = preset_learner(env, ppo)
        unroll = jax.jit(lambda s, e: learner.unroll(e, learner.make_policy(learner.policy_params(s)), s.key))
        return learner, state, env_state, unroll

    env = make_env(args.stroke, config.terrain, "mujoco", 0, **dict(config.task_overrides))
    learner, state, env_state, unroll = learner_on(env)
    iteration = seconds_per_call(lambda: learner.iteration(state, env_state), args.repeats)
    unrolled = seconds_per_call(lambda: unroll(state, env_state), args.repeats)

    still = make_env(args.stroke, config.terrain, "mujoco", 0, **dict(config.task_overrides))
    sensors = still.layout.nsensordata
    still.physics.step = lambda qpos, qvel, ctrl, variant: (qpos, qvel, jnp.zeros(sensors))
    _, still_state, still_env_state, still_unroll = learner_on(still)
    no_physics = seconds_per_call(lambda: still_unroll(still_state, still_env_state), args.repeats)
    step = jax.jit(jax.vmap(still.step))
    actions = jnp.zeros((ppo.num_envs, still.action_size))
    one_step = seconds_per_call(lambda: step(still_env_state[0], actions), 5 * args.repeats)
    policy = jax.jit(learner.make_policy(learner.policy_params(state)))
    one_policy = seconds_per_call(lambda: policy(env_state[0].obs, state.key), 5 * args.repeats)

    steps = ppo.env_steps_per_iteration
    print(f"preset {args.preset}, stroke {args.stroke:g} m: {ppo.num_envs} robots × {ppo.unroll_length} steps, "
          f"{ppo.num_minibatches} minibatches × {ppo.num_updates_per_batch} epochs")
    print("| part | ms per iteration | share |")
    print("| --- | --- | --- |")
    for name, seconds in (("iteration", iteration), ("unroll", unrolled), ("update (iteration − unroll)",
                          iteration - unrolled), ("unroll without physics (task logic + policy)", no_physics),
                          ("physics (unroll − unroll without physics)", unrolled - no_physics)):
        print(f"| {name} | {1e3 * seconds:.0f} | {seconds / iteration:.0%} |")
    print(f"\n{steps / iteration:,.0f} env steps/s including PPO; per control step for all robots: env.step "
          f"without physics {1e3 * one_step:.2f} ms, policy {1e3 * one_policy:.2f} ms")


if __name__ == "__main__":
    run(main)
