"""The task for a batch of robots, as training steps it: the auto-reset only where an episode ended.

Vmapped whole, `LocomotionEnv.step` builds a fresh episode for every robot at every step (spawn,
command, height scan, observation) and keeps it only where the robot is done: under vmap a
per-robot `where` cannot skip work. Most steps end no episode, or a few, so `TrainingEnv` steps
the batch without the restart and then restarts only the robots that are done, gathered into
small groups of their own; with none done it restarts nothing. Each robot's restart is the same
pure function of its own state and key, so the batch comes out as `vmap(env.step)`'s: to the bit
but for a restarted robot's observation noise, whose last bit XLA may round differently (tested).
In a whole training the compiled program differs too, and with it XLA's roundings here and there:
quick trainings on flat ground came out identical to the bit, curriculum ones not
(docs/benchmarks.md).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from brax.envs.base import State
from brax.envs.wrappers.training import VmapWrapper

from morphbench.env.locomotion import LocomotionEnv

# The restart group, as a share of the robots: most steps end a few episodes or none; a step that
# ends more runs more groups.
RESTART_SHARE = 1 / 8


def restart_group_size(robots: int) -> int:
    return max(1, round(robots * RESTART_SHARE))


def restart_done(env: LocomotionEnv, state: State, keys: jax.Array) -> State:
    """`env.restart_if_done` for a batch [robots, ...], run only for the robots that are done,
    a few at a time: one small batch size, so that XLA compiles the restart once."""
    robots = state.done.shape[0]
    done = state.done > 0
    few = restart_group_size(robots)
    restart = jax.vmap(env.restart_if_done)
    # The done robots first, then padding that points at robot 0. Every group is gathered from the
    # state before any restart, so a robot gathered twice is restarted twice alike, and one that
    # is not done comes back as it was: writing either back changes nothing.
    order = jnp.nonzero(done, size=robots + -robots % few, fill_value=0)[0]
    groups = (jnp.sum(done) + few - 1) // few

    def restart_group(group: jax.Array, restarted: State) -> State:
        index = jax.lax.dynamic_slice(order, (group * few,), (few,))
        fresh = restart(jax.tree.map(lambda x: x[index], state), keys[index])
        return jax.tree.map(lambda whole, part: whole.at[index].set(part), restarted, fresh)

    return jax.lax.fori_loop(0, groups, restart_group, state)


class TrainingEnv(VmapWrapper):
    """Brax's VmapWrapper for the locomotion task, with the restart of `restart_done`."""

    def reset_on_tiles(self, rng: jax.Array, rows: jax.Array, cols: jax.Array) -> State:
        """`LocomotionEnv.reset_on_tile` for a batch: keys, rows and columns [robots]."""
        return jax.vmap(self.env.reset_on_tile)(rng, rows, cols)

    def step(self, state: State, action: jax.Array) -> State:
        if not self.env.config.auto_reset:
            return super().step(state, action)
        advanced, keys = jax.vmap(self.env.advance)(state, action)
        return restart_done(self.env, advanced, keys)
