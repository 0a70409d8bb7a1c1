"""Base-frame quantities from a free joint's qpos and qvel (quaternions are w, x, y, z)."""

from __future__ import annotations

import jax.numpy as jnp


def rotate_to_body(quat: jnp.ndarray, vector_world: jnp.ndarray) -> jnp.ndarray:
    """Express a world-frame vector in the body frame: Rᵀ v."""
    w, u = quat[0], quat[1:]
    # Rotation by the conjugate quaternion (w, −u): v + 2 u × (u × v) − 2 w (u × v).
    uv = jnp.cross(u, vector_world)
    return vector_world - 2.0 * w * uv + 2.0 * jnp.cross(u, uv)


def yaw(quat: jnp.ndarray) -> jnp.ndarray:
    w, x, y, z = quat
    return jnp.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_quat(angle: jnp.ndarray) -> jnp.ndarray:
    return jnp.array([jnp.cos(angle / 2), 0.0, 0.0, jnp.sin(angle / 2)])


def projected_gravity(quat: jnp.ndarray) -> jnp.ndarray:
    """The unit gravity direction in the body frame: (0, 0, −1) when level."""
    return rotate_to_body(quat, jnp.array([0.0, 0.0, -1.0]))
