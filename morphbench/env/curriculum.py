"""The terrain curriculum (Rudin et al. 2021): move a robot's level by how far it walked."""

from __future__ import annotations

import jax
import jax.numpy as jnp


def next_level(
    level_index: jax.Array,
    distance_m: jax.Array,
    commanded_distance_m: jax.Array,
    promote_distance_m: float,
    demote_fraction: float,
    num_levels: int,
    rng: jax.Array,
) -> jax.Array:
    """Level index (0-based) for the robot's next episode.

    Promoted when it walked farther than promote_distance_m; demoted when it walked less than
    demote_fraction of its commanded distance; beyond the last level it is sent to a random level,
    so that the hardest robots keep revisiting the rest (legged_gym).
    """
    promote = distance_m > promote_distance_m
    demote = (distance_m < demote_fraction * commanded_distance_m) & ~promote
    level = level_index + promote.astype(jnp.int32) - demote.astype(jnp.int32)
    random_level = jax.random.randint(rng, (), 0, num_levels)
    level = jnp.where(level >= num_levels, random_level, level)
    return jnp.maximum(level, 0)
