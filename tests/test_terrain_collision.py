"""Collision self-test: spheres dropped on every terrain rest on the surface the scan reports.

Each sphere hangs on a vertical slide joint, so it cannot roll away: it stops where it first
touches the ground. Its expected rest height is computed from `terrain_height` alone (the highest
point of the ground under the sphere's footprint, lifted by the sphere's curvature), then compared
with where MuJoCo C and MJX actually put it. Height-field collision bugs are a known pain in MJX.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from morphbench.terrain.generators import ALL_KINDS
from morphbench.terrain.maps import TerrainMap, attach_to_spec, showcase_map, training_map
from morphbench.terrain.scan import HeightFieldArrays, terrain_height

SPHERE_RADIUS_M = 0.03
SPHERES_PER_TILE = 4
SETTLE_STEPS = 200  # 1 s at 5 ms
# MuJoCo's soft contacts let a resting sphere sink about 1 mm; the footprint sampling adds less.
TOLERANCE_M = 0.003


def _drop_points(terrain: TerrainMap, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    centres = terrain.spawn_origins_m[..., :2].reshape(-1, 2)
    half = terrain.geometry.size_m / 2
    return np.concatenate(
        [c + rng.uniform(-half, half, (SPHERES_PER_TILE, 2)) for c in centres]
    )


def _expected_rest_height(terrain: TerrainMap, xy: np.ndarray) -> np.ndarray:
    """Sphere-centre height where the sphere first touches the scanned surface."""
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    radii = np.linspace(0, SPHERE_RADIUS_M, 13)
    offsets = np.array([[r * np.cos(a), r * np.sin(a)] for r in radii for a in angles])
    lift = np.sqrt(np.maximum(SPHERE_RADIUS_M**2 - (offsets**2).sum(axis=1), 0.0))
    arrays = HeightFieldArrays.from_heightfield(terrain.heightfield)
    ground = np.asarray(terrain_height(arrays, jnp.asarray(xy[:, None, :] + offsets[None])))
    return (ground + lift[None]).max(axis=1)


def _sphere_scene(terrain: TerrainMap, xy: np.ndarray) -> mujoco.MjModel:
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.005
    attach_to_spec(spec, terrain.heightfield)
    for x, y in xy:
        body = spec.worldbody.add_body(pos=[x, y, 0.0])
        body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1], damping=1.0)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[SPHERE_RADIUS_M, 0, 0], mass=0.1,
                      contype=1, conaffinity=0)
    return spec.compile()


@pytest.fixture(scope="module")
def every_kind():
    """One tile of each of the seven kinds at its evaluation parameters, with drop points."""
    terrain = showcase_map(ALL_KINDS, seed=4, border_m=0.5)
    xy = _drop_points(terrain, seed=0)
    return terrain, xy, _expected_rest_height(terrain, xy)


def _settle_with_mujoco_c(model: mujoco.MjModel, start_z: np.ndarray) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:] = start_z
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(model, data)
    return data.qpos.copy()


def _assert_rests_on_scan(rest_z, expected, xy, kinds_per_sphere):
    error = rest_z - expected
    worst = int(np.argmax(np.abs(error)))
    assert np.abs(error).max() < TOLERANCE_M, (
        f"sphere {worst} on {kinds_per_sphere[worst]} at {xy[worst]} rests {error[worst]:+.4f} m off")


def test_spheres_rest_on_every_terrain_with_mujoco_c(every_kind):
    terrain, xy, expected = every_kind
    rest = _settle_with_mujoco_c(_sphere_scene(terrain, xy), expected + 0.05)
    kinds = np.repeat(terrain.kinds, SPHERES_PER_TILE)
    _assert_rests_on_scan(rest, expected, xy, kinds)


def test_spheres_rest_on_every_terrain_with_mjx(every_kind):
    terrain, xy, expected = every_kind
    model = _sphere_scene(terrain, xy)
    mjx_model = mjx.put_model(model)
    mjx_data = mjx.put_data(model, mujoco.MjData(model)).replace(qpos=jnp.asarray(expected + 0.05))

    @jax.jit
    def settle(data):
        return jax.lax.fori_loop(0, SETTLE_STEPS, lambda _, d: mjx.step(mjx_model, d), data)

    rest = np.asarray(settle(mjx_data).qpos)
    kinds = np.repeat(terrain.kinds, SPHERES_PER_TILE)
    _assert_rests_on_scan(rest, expected, xy, kinds)


def test_spheres_rest_on_the_curriculum_map_near_tile_borders():
    terrain = training_map(seed=2)
    rng = np.random.default_rng(1)
    # Points within 10 cm of a tile edge, all over the 12 × 5 map: 40 near x-edges, 40 near y-edges.
    near = lambda edges, n: rng.choice(edges, n) + rng.uniform(-0.1, 0.1, n)  # noqa: E731
    x_edges, y_edges = -20.0 + 8.0 * np.arange(6), -48.0 + 8.0 * np.arange(13)
    xy = np.concatenate([
        np.stack([near(x_edges, 40), rng.uniform(-47, 47, 40)], axis=-1),
        np.stack([rng.uniform(-19, 19, 40), near(y_edges, 40)], axis=-1),
    ])
    expected = _expected_rest_height(terrain, xy)
    rest = _settle_with_mujoco_c(_sphere_scene(terrain, xy), expected + 0.05)
    _assert_rests_on_scan(rest, expected, xy, ["curriculum"] * len(xy))
