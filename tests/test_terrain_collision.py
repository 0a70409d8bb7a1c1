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

from morphbench.terrain.generators import ALL_KINDS, eval_params, evaluation_geometry, stair_step_m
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


STAIRS_GEOMETRY = evaluation_geometry("stairs_up")
RISER_RAMP_M = STAIRS_GEOMETRY.resolution_m  # 2.5 cm
STEP_M = stair_step_m(eval_params("stairs_up"), STAIRS_GEOMETRY)  # a 0.3 m tread plus its ramp


@pytest.fixture(scope="module")
def evaluation_stairs():
    """Both stairs on their evaluation grid (2.5 cm cells: 0.35 m risers at 86°)."""
    return showcase_map(("stairs_up", "stairs_down"), seed=4, geometry=STAIRS_GEOMETRY, border_m=0.5)


def _climbing_points(terrain: TerrainMap, rng: np.random.Generator, per_tile: int) -> np.ndarray:
    """Points on treads of the +x face (stairs up, climbing outward) or the -x face (stairs down,
    climbing inward): from each, the next riser up lies in +x."""
    xy = []
    for (cx, cy, _), kind in zip(terrain.spawn_origins_m[0], terrain.kinds):
        side = 1.0 if kind == "stairs_up" else -1.0
        step = rng.integers(1, 9, per_tile)  # tread k (1-8) lies between ramp k and ramp k + 1
        along = 1.0 + (step - 1) * STEP_M + RISER_RAMP_M + rng.uniform(0.05, 0.25, per_tile)
        xy.append(np.stack([cx + side * along, cy + rng.uniform(-0.5, 0.5, per_tile)], axis=-1))
    return np.concatenate(xy)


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


def _settle_with_mjx(model: mujoco.MjModel, start_z: np.ndarray) -> np.ndarray:
    mjx_model = mjx.put_model(model)
    mjx_data = mjx.put_data(model, mujoco.MjData(model)).replace(qpos=jnp.asarray(start_z))

    @jax.jit
    def settle(data):
        return jax.lax.fori_loop(0, SETTLE_STEPS, lambda _, d: mjx.step(mjx_model, d), data)

    return np.asarray(settle(mjx_data).qpos)


def test_spheres_rest_on_every_terrain_with_mjx(every_kind):
    terrain, xy, expected = every_kind
    rest = _settle_with_mjx(_sphere_scene(terrain, xy), expected + 0.05)
    kinds = np.repeat(terrain.kinds, SPHERES_PER_TILE)
    _assert_rests_on_scan(rest, expected, xy, kinds)


SETTLE = {"mujoco": _settle_with_mujoco_c, "mjx": _settle_with_mjx}


@pytest.mark.parametrize("engine", ["mujoco", "mjx"])
def test_spheres_rest_on_the_treads_of_the_evaluation_stairs(evaluation_stairs, engine):
    terrain = evaluation_stairs
    xy = _climbing_points(terrain, np.random.default_rng(0), 6)
    expected = _expected_rest_height(terrain, xy)
    rest = SETTLE[engine](_sphere_scene(terrain, xy), expected + 0.05)
    _assert_rests_on_scan(rest, expected, xy, np.repeat(terrain.kinds, 6))


def _riser_stop(arrays: HeightFieldArrays, xy: np.ndarray, z: float) -> float:
    """Where a sphere centred at height z, moving along +x from xy, first touches the scanned
    ground: the first centre position within one radius of the surface profile along its path."""
    path = xy[0] + np.arange(0.0, 0.5, 1e-4)
    ground = np.asarray(terrain_height(arrays, jnp.asarray(np.stack([path, np.full_like(path, xy[1])], -1))))
    for i, centre in enumerate(path):
        near = slice(max(0, i - 400), i + 400)  # ±4 cm of surface around the centre
        if np.min(np.hypot(path[near] - centre, ground[near] - z)) <= SPHERE_RADIUS_M:
            return float(centre)
    raise AssertionError("no riser within 0.5 m")


@pytest.mark.parametrize("engine", ["mujoco", "mjx"])
def test_spheres_pushed_along_a_tread_stop_at_a_vertical_riser(evaluation_stairs, engine):
    # Each sphere slides along x only, 0.1 m above its tread, pushed towards the next riser up.
    # It must stop where the scanned surface says the riser is: a nearly vertical face (on the
    # curriculum's 0.1 m grid it would stop 2.5 cm short, on a 74° ramp).
    terrain = evaluation_stairs
    xy = _climbing_points(terrain, np.random.default_rng(1), 4)
    tread_z = _expected_rest_height(terrain, xy) - SPHERE_RADIUS_M
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.005
    spec.option.gravity = [0.0, 0.0, 0.0]
    attach_to_spec(spec, terrain.heightfield)
    centre_z = tread_z + SPHERE_RADIUS_M + 0.1
    for (x, y), z in zip(xy, centre_z):
        body = spec.worldbody.add_body(pos=[x, y, z])
        body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], damping=0.5)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[SPHERE_RADIUS_M, 0, 0], mass=0.1,
                      contype=1, conaffinity=0)
    model = spec.compile()
    # The push: a soft spring whose rest position lies 1 m beyond the riser (0.17-0.2 N).
    model.jnt_stiffness[:] = 0.2
    model.qpos_spring[:] = 1.0
    rest = SETTLE[engine](model, np.zeros(model.nq))
    arrays = HeightFieldArrays.from_heightfield(terrain.heightfield)
    stops = np.array([_riser_stop(arrays, p, z) for p, z in zip(xy, centre_z)])
    error = xy[:, 0] + rest - stops
    worst = int(np.argmax(np.abs(error)))
    assert np.abs(error).max() < TOLERANCE_M, f"sphere {worst} stops {error[worst]:+.4f} m from the riser"
    # The spheres touch the risers' 2.5 cm ramps: one radius beyond the centre, on the side of
    # the tile centre's distance that it moves to (outward up the stairs, inward down them).
    outward = np.repeat(np.array(terrain.kinds) == "stairs_up", 4)
    distance = np.abs(stops - np.repeat(terrain.spawn_origins_m[0, :, 0], 4))
    touch = distance + np.where(outward, SPHERE_RADIUS_M, -SPHERE_RADIUS_M)
    into_ramp = (touch - 1.0) % STEP_M
    assert np.all(into_ramp < RISER_RAMP_M + 1e-3), into_ramp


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
