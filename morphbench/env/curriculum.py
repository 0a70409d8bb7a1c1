"""The terrain curriculum (Rudin et al. 2021): move a robot's level by how far it walked."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def next_level(
    level_index: jax.Array,
    distance_m: jax.Array,
    commanded_distance_m: jax.Array,
    fell: jax.Array,
    promote_distance_m: float,
    demote_fraction: float,
    num_levels: int,
    rng: jax.Array,
) -> jax.Array:
    """Level index (0-based) for the robot's next episode.

    distance_m is the robot's displacement from its start, commanded_distance_m what a perfect
    tracker of its commands would have covered from the same start: both straight lines, so a
    circle commanded by a yaw rate is judged against its own chord, not its arc. Promoted when it
    walked farther than promote_distance_m, even if it fell afterwards: it crossed its level's
    ground to get there (legged_gym); demoted otherwise when it fell, or walked less than
    demote_fraction of commanded_distance_m; beyond the last level it is sent to a random level,
    so that the hardest robots keep revisiting the rest (legged_gym).
    """
    promote = distance_m > promote_distance_m
    demote = (fell | (distance_m < demote_fraction * commanded_distance_m)) & ~promote
    level = level_index + promote.astype(jnp.int32) - demote.astype(jnp.int32)
    random_level = jax.random.randint(rng, (), 0, num_levels)
    level = jnp.where(level >= num_levels, random_level, level)
    return jnp.maximum(level, 0)


def commanded_step(
    commanded_xy: jax.Array, commanded_yaw: jax.Array, command: jax.Array, dt_s: float
) -> tuple[jax.Array, jax.Array]:
    """Where a perfect tracker of `command` (vx, vy in its own frame, ωz) is after one more step."""
    cos, sin = jnp.cos(commanded_yaw), jnp.sin(commanded_yaw)
    velocity = jnp.stack([cos * command[0] - sin * command[1], sin * command[0] + cos * command[1]])
    return commanded_xy + velocity * dt_s, commanded_yaw + command[2] * dt_s
