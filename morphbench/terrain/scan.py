"""The robot's terrain perception: heights on a 21 × 11 grid around the base, in JAX.

`terrain_height` interpolates exactly as MuJoCo does for collisions and rays: each grid cell is
split into two triangles along its (row, col)–(row+1, col+1) diagonal, and the surface is planar on
each. `height_scan` is pure, jittable and vmappable over robots.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from morphbench.terrain.maps import HeightField


@dataclasses.dataclass(frozen=True)
class ScanGrid:
    """The paper's scan: 21 × 11 points 0.1 m apart, centred on the base, in its yaw frame."""

    points_forward: int = 21
    points_sideways: int = 11
    spacing_m: float = 0.1

    @property
    def size(self) -> int:
        return self.points_forward * self.points_sideways

    def offsets_m(self) -> np.ndarray:
        """[size, 2] (forward, left) offsets; forward-major: point k is (k // 11, k % 11)."""
        forward = (np.arange(self.points_forward) - (self.points_forward - 1) / 2) * self.spacing_m
        left = (np.arange(self.points_sideways) - (self.points_sideways - 1) / 2) * self.spacing_m
        f, l = np.meshgrid(forward, left, indexing="ij")
        return np.stack([f.ravel(), l.ravel()], axis=-1)


class HeightFieldArrays(NamedTuple):
    """A height field as a JAX pytree, ready to pass into jitted code."""

    heights_m: jax.Array  # [nrow, ncol]
    origin_xy_m: jax.Array  # [2]
    resolution_m: jax.Array  # []

    @classmethod
    def from_heightfield(cls, field: HeightField) -> "HeightFieldArrays":
        return cls(
            jnp.asarray(field.heights_m, jnp.float32),
            jnp.asarray(field.origin_xy_m, jnp.float32),
            jnp.asarray(field.resolution_m, jnp.float32),
        )


def terrain_height(field: HeightFieldArrays, xy_m: jax.Array) -> jax.Array:
    """Ground height [m] at world points xy_m [..., 2]; points outside are clamped to the edge."""
    nrow, ncol = field.heights_m.shape
    grid = (xy_m - field.origin_xy_m) / field.resolution_m
    column = jnp.clip(jnp.floor(grid[..., 0]), 0, ncol - 2).astype(jnp.int32)
    row = jnp.clip(jnp.floor(grid[..., 1]), 0, nrow - 2).astype(jnp.int32)
    u = jnp.clip(grid[..., 0] - column, 0.0, 1.0)  # fraction across the cell in x
    v = jnp.clip(grid[..., 1] - row, 0.0, 1.0)  # ... and in y
    h = field.heights_m
    h00, h01 = h[row, column], h[row, column + 1]
    h10, h11 = h[row + 1, column], h[row + 1, column + 1]
    below_diagonal = h00 + u * (h01 - h00) + v * (h11 - h01)  # triangle (00, 01, 11)
    above_diagonal = h00 + v * (h10 - h00) + u * (h11 - h10)  # triangle (00, 10, 11)
    return jnp.where(u >= v, below_diagonal, above_diagonal)


def height_scan(
    field: HeightFieldArrays, base_pos_m: jax.Array, base_yaw_rad: jax.Array, offsets_m: jax.Array
) -> jax.Array:
    """Base height above the ground at each scan point [m]: base z − terrain height.

    base_pos_m [3], base_yaw_rad [], offsets_m [n, 2] from `ScanGrid.offsets_m`; returns [n].
    """
    cos, sin = jnp.cos(base_yaw_rad), jnp.sin(base_yaw_rad)
    rotation = jnp.array([[cos, -sin], [sin, cos]])
    points = base_pos_m[:2] + offsets_m @ rotation.T
    return base_pos_m[2] - terrain_height(field, points)
