"""The locomotion task jitted for the engine tests (tests/test_env.py, tests/test_warp.py): one
Runner per env, whose vmapped reset and step compile once per batch size."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

import morphbench


@dataclasses.dataclass
class Runner:
    """An env with its jitted, vmapped reset and step (compiled once per env)."""

    env: morphbench.env.LocomotionEnv

    def __post_init__(self):
        self.reset = jax.jit(jax.vmap(self.env.reset))
        self.step = jax.jit(jax.vmap(self.env.step))

    def start(self, num_envs: int, seed: int = 0):
        return self.reset(jax.random.split(jax.random.PRNGKey(seed), num_envs))

    def hold(self, state, steps: int, action=0.0):
        trajectory = []
        for i in range(steps):
            value = action(i) if callable(action) else action
            state = self.step(state, jnp.full((state.obs.shape[0], self.env.action_size), value))
            trajectory.append(state)
        return state, trajectory

    def first_robot_in_worlds(self, state, variants):
        """One control step at zero action of the batch's first robot, copied into every slot,
        slot i in randomised world variants[i]."""
        same_start = jax.tree.map(lambda x: jnp.broadcast_to(x[:1], x.shape), state)
        return self.step(same_start.replace(info={**same_start.info, "variant": jnp.asarray(variants)}),
                         jnp.zeros((state.obs.shape[0], self.env.action_size)))
