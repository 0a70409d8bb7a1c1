"""Terrain families measured from their heights, the maps, and the height scan against MuJoCo."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from morphbench.errors import MorphbenchError
from morphbench.terrain import generators as gen
from morphbench.terrain.maps import attach_to_spec, evaluation_map, showcase_map, training_map
from morphbench.terrain.scan import HeightFieldArrays, ScanGrid, height_scan, terrain_height

GEOMETRY = gen.TileGeometry()
RES = GEOMETRY.resolution_m
CENTRE = GEOMETRY.cells // 2  # vertex index of the tile centre
PLATFORM_HALF_CELLS = round(GEOMETRY.platform_m / 2 / RES)


def _outward_profile(heights: np.ndarray) -> np.ndarray:
    """Heights along +x from the tile centre to the tile's edge."""
    return heights[CENTRE, CENTRE:]


def _outside_platform(heights: np.ndarray) -> np.ndarray:
    mask = GEOMETRY.distance_from_centre() > GEOMETRY.platform_m / 2 + 1e-9
    mask[0, :] = mask[:, 0] = False  # the border row and column are 0 by design
    return heights[mask]


# --- the families ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["stairs_up", "stairs_down"])
@pytest.mark.parametrize("level", [6, 12, None])
def test_stairs_have_full_treads_and_one_cell_risers(kind, level):
    # Levels on the curriculum's 0.1 m grid, the evaluation stairs on their own 2.5 cm grid.
    params = gen.eval_params(kind) if level is None else gen.level_params(kind, level)
    geometry = gen.evaluation_geometry(kind) if level is None else GEOMETRY
    res = geometry.resolution_m
    centre = geometry.cells // 2
    profile = gen.generate_tile(params, 0, geometry)[centre, centre:]
    rises = np.diff(profile)
    risers = np.flatnonzero(np.abs(rises) > 1e-9)  # cells whose two ends differ: the ramps
    np.testing.assert_allclose(np.abs(rises[risers]), params.step_height_m, atol=1e-9)
    sign = 1.0 if kind == "stairs_up" else -1.0  # walking out climbs (up) or descends (down)
    assert np.all(np.sign(rises[risers]) == sign)
    # Between two ramps, every cell of the tread is flat, over the whole tread depth.
    flat_treads_m = (np.diff(risers) - 1) * res
    expected_tread_m = max(1, round(params.step_width_m / res)) * res
    np.testing.assert_allclose(flat_treads_m, expected_tread_m, atol=1e-9)
    # The first riser is at the platform's edge, the last step ends at the tile border at height 0.
    assert risers[0] == round(geometry.platform_m / 2 / res)
    assert profile[-1] == pytest.approx(0.0, abs=1e-9)
    if level is None:  # the paper's evaluation stairs: 0.3 m treads, 0.35 m risers, nearly vertical
        assert expected_tread_m == pytest.approx(0.3)
        assert params.step_height_m == pytest.approx(0.35)
        assert math.degrees(math.atan(params.step_height_m / res)) > 85.0
        assert len(risers) == 9  # 9 steps of 0.325 m between platform and border (3 m)


def test_a_fixed_stairs_tread_keeps_the_levels_rise_and_reaches_the_training_map_and_the_ladder():
    from morphbench.env.build import make_terrain
    from morphbench.env.config import TaskConfig, apply_overrides, check_task

    # The paper's tread rounds to one 0.1 m cell up to level 5: 0.2 m steps, a 21° ladder at level 2.
    paper = gen.level_params("stairs_up", 2)
    assert gen.stair_step_m(paper, GEOMETRY) == pytest.approx(0.2)
    for level in (1, 2, 6, 12):
        held = gen.level_params("stairs_down", level, stairs_tread_m=0.3)
        assert held.step_height_m == pytest.approx(gen.level_params("stairs_down", level).step_height_m)
        assert held.step_width_m == 0.3 and gen.stair_step_m(held, GEOMETRY) == pytest.approx(0.4)
    assert gen.level_params("smooth_slope", 4, stairs_tread_m=0.3) == gen.level_params("smooth_slope", 4)

    task = check_task(apply_overrides(TaskConfig(), {"curriculum.stairs_tread_m": 0.3}))
    column = list(task.curriculum.kinds).index("stairs_up")
    cells = GEOMETRY.cells
    for terrain, tile in (("curriculum", (1, column)), ("eval:stairs_up:2", (2, 2))):
        # The level-2 stairs: row 1 of the map's stairs column; the ladder's centre tile (2.5 cm grid).
        ground, _ = make_terrain(terrain, task)
        paper_ground, _ = make_terrain(terrain, TaskConfig())
        for built, tread_m in ((ground, 0.3), (paper_ground, paper.step_width_m)):
            field = built.heightfield
            x, y, _ = built.spawn_origins_m[tile]
            i, j = (round((v - o) / field.resolution_m) for v, o in ((y, field.origin_xy_m[1]), (x, field.origin_xy_m[0])))
            outward = field.heights_m[i, j:j + round(GEOMETRY.size_m / 2 / field.resolution_m)]
            risers = np.flatnonzero(np.abs(np.diff(outward)) > 1e-9)
            assert len(risers) >= 3
            treads_m = (np.diff(risers) - 1) * field.resolution_m
            np.testing.assert_allclose(treads_m, max(1, round(tread_m / field.resolution_m)) * field.resolution_m,
                                       atol=1e-9)
    with pytest.raises(MorphbenchError, match="stairs_tread_m"):
        check_task(apply_overrides(TaskConfig(), {"curriculum.stairs_tread_m": 0.0}))


def test_evaluation_stairs_are_a_finer_height_field_than_every_other_evaluation_terrain():
    for kind in gen.EVALUATION_KINDS:
        stairs = kind in ("stairs_up", "stairs_down")
        assert gen.evaluation_geometry(kind).resolution_m == (0.025 if stairs else 0.1)
    field = evaluation_map("stairs_down", tiles_per_side=1, border_m=0.5).heightfield
    assert field.resolution_m == 0.025 and field.heights_m.shape == (361, 361)
    assert evaluation_map("stairs_down", tiles_per_side=1, border_m=0.5,
                          geometry=GEOMETRY).heightfield.resolution_m == 0.1


@pytest.mark.parametrize("level, slope_rad", [(1, 0.05), (12, 0.4), (None, 0.4)])
def test_smooth_slope_angle(level, slope_rad):
    params = gen.eval_params("smooth_slope") if level is None else gen.level_params("smooth_slope", level)
    profile = _outward_profile(gen.generate_tile(params, 0))
    face = np.diff(profile[PLATFORM_HALF_CELLS:])
    np.testing.assert_allclose(np.arctan(-face / RES), slope_rad, atol=1e-9)


def test_rough_slope_perturbation_range_at_evaluation():
    params = gen.eval_params("rough_slope")
    rough = gen.generate_tile(params, 3)
    smooth = gen.generate_tile(gen.SmoothSlope(params.slope_rad), 3)
    added = rough - smooth
    assert (params.perturbation_low_m, params.perturbation_high_m) == (0.05, 0.15)
    assert added.min() >= -1e-9 and added.max() <= 0.15 + 1e-9
    # The random heights sit on nodes every 0.2 m (every second vertex); away from the border and
    # the platform they are uniform in [0.05, 0.15] and use the whole range.
    nodes = added[2:-1:2, 2:-1:2]
    inner = GEOMETRY.distance_from_centre()[2:-1:2, 2:-1:2] > GEOMETRY.platform_m / 2 + 0.2 + 1e-9
    nodes = nodes[inner]
    assert nodes.min() >= 0.05 - 1e-9 and nodes.max() <= 0.15 + 1e-9
    assert nodes.min() < 0.055 and nodes.max() > 0.145
    assert np.std(nodes) == pytest.approx(0.1 / math.sqrt(12), rel=0.1)
    # Between nodes the heights are linear: every vertex between two nodes is their mean, and no
    # neighbouring vertices differ by more than half the largest node-to-node change.
    np.testing.assert_allclose(added[4:-4:2, 5:-3:2], (added[4:-4:2, 4:-4:2] + added[4:-4:2, 6:-2:2]) / 2, atol=1e-12)
    for axis in (0, 1):  # the largest change, 0 to 0.15 m, spreads over a node spacing of 2 vertices
        assert np.abs(np.diff(added, axis=axis)).max() <= 0.15 / 2 + 1e-9


def test_random_obstacle_heights_sizes_pits_and_cover_at_evaluation():
    params = gen.eval_params("random_obstacles")
    heights = gen.generate_tile(params, 5)
    outside = _outside_platform(heights)
    blocks = outside[outside != 0]
    assert np.abs(blocks).min() >= 0.05 - 1e-9 and np.abs(blocks).max() <= 0.35 + 1e-9
    assert blocks.max() > 0.3 and blocks.min() < -0.3  # blocks and pits both reach the maximum
    # About half the tile outside the platform is covered, as legged_gym's obstacles cover it, and
    # pits and raised blocks each take a fair part of it.
    assert 0.4 <= np.mean(outside != 0) <= 0.6
    assert 0.3 <= np.mean(outside < 0) / np.mean(outside != 0) <= 0.7
    # Each block has its own random height, so the vertices of one height are one block's
    # visible part: no extent can exceed the largest block (0.8 m).
    extents = []
    for value in np.unique(heights[heights != 0]):
        rows, cols = np.nonzero(heights == value)
        extents += [(np.ptp(rows) + 1) * RES, (np.ptp(cols) + 1) * RES]
    assert max(extents) <= 0.8 + 1e-9
    assert max(extents) >= 0.6
    assert 0.2 <= float(np.median(extents)) <= 0.6  # sides uniform in [0.1, 0.8], some hidden
    assert np.all(heights[GEOMETRY.distance_from_centre() <= GEOMETRY.platform_m / 2] == 0)


def test_wavy_amplitude_and_wave_count():
    params = gen.eval_params("wavy")
    heights = gen.generate_tile(params, 0)
    assert heights.max() - heights.min() == pytest.approx(0.35, rel=0.01)  # the paper's 0.35 m, crest to trough
    # ... so its steepest slope is the training's top one, 0.4 rad.
    slope = np.hypot(*np.gradient(heights, RES))
    assert np.arctan(slope.max()) == pytest.approx(0.39, abs=0.01)
    # Along a line through a crest (y = a quarter wavelength), 3 waves cross zero 5 times inside.
    row = round(GEOMETRY.size_m / (4 * params.waves) / RES)
    line = heights[row, 1:]
    signs = np.sign(line[np.abs(line) > 1e-6])
    assert np.count_nonzero(np.diff(signs)) == 2 * params.waves - 1


@pytest.mark.parametrize("kind", gen.ALL_KINDS)
def test_every_tile_has_a_flat_platform_and_a_zero_border(kind):
    for params in (gen.level_params(kind, 7), gen.eval_params(kind)):
        heights = gen.generate_tile(params, 11)
        platform = heights[GEOMETRY.distance_from_centre() <= GEOMETRY.platform_m / 2 + 1e-9]
        assert platform.max() - platform.min() == pytest.approx(0.0, abs=1e-9)
        np.testing.assert_allclose(heights[0, :], 0.0, atol=1e-9)
        np.testing.assert_allclose(heights[:, 0], 0.0, atol=1e-9)


def _difficulty(kind: str, level: int) -> float:
    params = gen.level_params(kind, level)
    heights = gen.generate_tile(params, 2)
    if kind == "rough_slope":  # the roughness, measured as the added heights' largest value
        smooth = gen.generate_tile(gen.SmoothSlope(params.slope_rad), 2)
        return float(_outside_platform(heights - smooth).max()) + float(heights.max())
    if kind in ("stairs_up", "stairs_down"):
        return float(np.abs(np.diff(_outward_profile(heights))).max())
    return float(heights.max() - heights.min())


@pytest.mark.parametrize("kind", gen.TRAINING_KINDS + ("wavy",))
def test_difficulty_grows_with_level(kind):
    difficulty = [_difficulty(kind, level) for level in range(1, 13)]
    assert all(b >= a - 1e-9 for a, b in zip(difficulty, difficulty[1:]))
    assert difficulty[-1] > 2 * difficulty[0]


def test_levels_map_linearly_onto_the_paper_ranges():
    assert gen.level_params("smooth_slope", 1).slope_rad == pytest.approx(0.05)
    assert gen.level_params("smooth_slope", 12).slope_rad == pytest.approx(0.4)
    stairs = [gen.level_params("stairs_up", level) for level in (1, 12)]
    assert [(s.step_height_m, s.step_width_m) for s in stairs] == [
        pytest.approx((0.05, 0.05)), pytest.approx((0.35, 0.3))]
    assert gen.level_params("random_obstacles", 12).max_height_m == pytest.approx(0.35)
    steps = np.diff([gen.level_params("smooth_slope", level).slope_rad for level in range(1, 13)])
    np.testing.assert_allclose(steps, 0.35 / 11)


@pytest.mark.parametrize("kind", gen.ALL_KINDS)
def test_same_seed_same_tile(kind):
    params = gen.eval_params(kind)
    np.testing.assert_array_equal(gen.generate_tile(params, 42), gen.generate_tile(params, 42))
    if kind in ("rough_slope", "random_obstacles"):
        assert not np.array_equal(gen.generate_tile(params, 42), gen.generate_tile(params, 43))


def test_bad_kind_and_level_are_clear_errors():
    with pytest.raises(MorphbenchError, match="Unknown terrain kind 'lava'"):
        gen.level_params("lava", 3)
    for level in (0, 13, 2.5):
        with pytest.raises(MorphbenchError, match="from 1 to 12"):
            gen.level_params("stairs_up", level)


# --- maps -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def curriculum():
    return training_map(seed=0)


def test_training_map_layout(curriculum):
    assert curriculum.shape == (12, 5)
    assert curriculum.kinds == gen.TRAINING_KINDS and curriculum.levels == tuple(range(1, 13))
    field = curriculum.heightfield
    # 12 × 8 m by 5 × 8 m of tiles plus a 10 m border on every side, at 0.1 m.
    assert field.heights_m.shape == (12 * 80 + 1 + 200, 5 * 80 + 1 + 200)
    assert field.heights_m.dtype == np.float32
    assert field.centre_xy_m == pytest.approx((0.0, 0.0))
    # Spawn points are 8 m apart and sit on the ground of their platform.
    np.testing.assert_allclose(np.diff(curriculum.spawn_origins_m[:, :, 0], axis=1), 8.0)
    np.testing.assert_allclose(np.diff(curriculum.spawn_origins_m[:, :, 1], axis=0), 8.0)
    arrays = HeightFieldArrays.from_heightfield(field)
    ground = terrain_height(arrays, jnp.asarray(curriculum.spawn_origins_m[..., :2]))
    np.testing.assert_allclose(ground, curriculum.spawn_origins_m[..., 2], atol=1e-5)
    # The hardest stairs: 7 steps of 0.35 m (0.3 m treads, 0.1 m risers) between border and platform.
    stairs_up = gen.TRAINING_KINDS.index("stairs_up")
    assert curriculum.spawn_origins_m[11, stairs_up, 2] == pytest.approx(-2.45, abs=1e-5)


def test_a_curriculum_of_one_kind_has_one_column_of_its_twelve_levels():
    from morphbench.env.build import make_terrain
    from morphbench.env.config import TaskConfig, apply_overrides

    task = apply_overrides(TaskConfig(), {"curriculum.kinds": ["smooth_slope"]})
    terrain, driven = make_terrain("curriculum", task)
    assert driven and terrain.shape == (12, 1) and terrain.kinds == ("smooth_slope",)
    # Pyramids: the 2 m platform of level l stands tan(slope_l) × 3 m above its tile's edge.
    border = 100
    heights = terrain.heightfield.heights_m
    for level in (1, 12):
        tile = heights[border + 80 * (level - 1): border + 80 * level + 1, border: border + 81]
        slope = gen.level_params("smooth_slope", level).slope_rad
        assert tile.max() - tile.min() == pytest.approx(np.tan(slope) * 3.0, rel=0.03)


def test_a_flat_level_zero_lies_below_level_one_and_leaves_the_levels_above_as_they_were():
    plain = training_map(seed=0, kinds=("stairs_up",))
    floored = training_map(seed=0, kinds=("stairs_up",), flat_level_zero=True)
    assert floored.shape == (13, 1) and floored.levels == tuple(range(0, 13))
    cells, border = floored.geometry.cells, 100
    def tile(terrain, row):
        return terrain.heightfield.heights_m[border + cells * row: border + cells * (row + 1) + 1,
                                             border: border + cells + 1]
    assert np.ptp(tile(floored, 0)) == 0.0  # flat ground
    assert np.ptp(tile(floored, 1)) == pytest.approx(np.ptp(tile(plain, 0)))  # 5 cm stairs
    # The stairs are built the same on either map, level for level, one tile row higher.
    np.testing.assert_allclose(tile(floored, 12) - tile(floored, 12).min(), tile(plain, 11) - tile(plain, 11).min())


def test_evaluation_map_is_a_five_by_five_tiling_with_the_centre_at_the_origin():
    terrain = evaluation_map("random_obstacles", seed=1)
    assert terrain.shape == (5, 5)
    np.testing.assert_allclose(terrain.spawn_origins_m[2, 2], [0.0, 0.0, 0.0], atol=1e-9)
    heights = terrain.heightfield.heights_m
    border = 100
    tiles = [heights[border + 80 * r: border + 80 * (r + 1), border: border + 80] for r in range(2)]
    assert not np.array_equal(tiles[0], tiles[1])  # each tile draws its own obstacles


def test_a_window_of_a_height_field_is_the_same_ground_where_mujoco_sees_it():
    # What `morphbench play` draws instead of the whole field: each vertex at its world place.
    field = evaluation_map("rough_slope", seed=2).heightfield
    window = field.window((-3.04, 1.5), (2.5, 7.0))
    assert window.resolution_m == field.resolution_m
    assert window.origin_xy_m[0] <= -3.04 and window.origin_xy_m[1] <= 1.5
    width, depth = window.extent_xy_m
    assert window.origin_xy_m[0] + width >= 2.5 and window.origin_xy_m[1] + depth >= 7.0
    assert window.heights_m.size < field.heights_m.size / 50
    scenes = [_terrain_scene(heights) for heights in (field, window)]
    points = np.random.default_rng(0).uniform((-3.0, 1.5), (2.5, 7.0), size=(40, 2))
    for xy in points:
        assert _ray_down(*scenes[1], xy) == pytest.approx(_ray_down(*scenes[0], xy), abs=1e-4)
    edge = field.window((-1e3, -1e3), (-1e3 + 0.01, -1e3 + 0.01))  # beyond the field: its corner cell
    assert edge.heights_m.shape == (2, 2) and edge.origin_xy_m == field.origin_xy_m


# --- the height scan --------------------------------------------------------------------------


def _terrain_scene(heightfield):
    """A scene of the terrain alone, its kinematics computed: (model, data) for `_ray_down`."""
    spec = mujoco.MjSpec()
    attach_to_spec(spec, heightfield)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.fixture(scope="module")
def curriculum_scene(curriculum):
    return _terrain_scene(curriculum.heightfield)


def _ray_down(model, data, xy, top=10.0):
    geom = np.zeros(1, np.int32)
    distance = mujoco.mj_ray(model, data, np.array([xy[0], xy[1], top]), np.array([0.0, 0.0, -1.0]),
                             None, 1, -1, geom)
    assert distance >= 0
    return top - distance


def test_scan_grid_is_the_papers_21_by_11():
    grid = ScanGrid()
    offsets = grid.offsets_m()
    assert grid.size == 231 and offsets.shape == (231, 2)
    np.testing.assert_allclose(offsets.min(0), [-1.0, -0.5])
    np.testing.assert_allclose(offsets.max(0), [1.0, 0.5])
    np.testing.assert_allclose(offsets[1] - offsets[0], [0.0, 0.1])  # forward-major order


def test_height_scan_matches_mj_ray_at_random_poses_and_tile_borders(curriculum, curriculum_scene):
    model, data = curriculum_scene
    arrays = HeightFieldArrays.from_heightfield(curriculum.heightfield)
    offsets = jnp.asarray(ScanGrid().offsets_m(), jnp.float32)
    rng = np.random.default_rng(7)
    borders_x = -20.0 + 8.0 * np.arange(6)  # tile edges of the 5-column map
    borders_y = -48.0 + 8.0 * np.arange(13)
    bases = [(rng.uniform(-18, 18), rng.uniform(-46, 46)) for _ in range(6)]
    bases += [(rng.choice(borders_x) + rng.uniform(-0.05, 0.05), rng.uniform(-46, 46)) for _ in range(4)]
    bases += [(rng.uniform(-18, 18), rng.choice(borders_y) + rng.uniform(-0.05, 0.05)) for _ in range(4)]
    scan = jax.jit(height_scan)
    for x, y in bases:
        yaw, base_z = rng.uniform(-np.pi, np.pi), rng.uniform(0.3, 4.0)
        scanned = np.asarray(scan(arrays, jnp.array([x, y, base_z]), jnp.asarray(yaw), offsets))
        rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        for offset, value in zip(ScanGrid().offsets_m(), scanned):
            point = np.array([x, y]) + rotation @ offset
            assert base_z - value == pytest.approx(_ray_down(model, data, point), abs=1e-3)


def test_height_scan_vmaps_over_robots(curriculum):
    arrays = HeightFieldArrays.from_heightfield(curriculum.heightfield)
    offsets = jnp.asarray(ScanGrid().offsets_m(), jnp.float32)
    positions = jnp.array([[0.0, 0.0, 1.0], [3.0, -7.0, 2.0], [-12.5, 30.1, 0.7]])
    yaws = jnp.array([0.0, 1.0, -2.5])
    batched = jax.jit(jax.vmap(height_scan, in_axes=(None, 0, 0, None)))(arrays, positions, yaws, offsets)
    assert batched.shape == (3, 231)
    for i in range(3):
        np.testing.assert_allclose(batched[i], height_scan(arrays, positions[i], yaws[i], offsets), atol=1e-6)


def test_height_scan_turns_with_the_base():
    # On the stairs-down pyramid, looking along +y at yaw π/2 equals looking along +x at yaw 0.
    terrain = showcase_map(("stairs_down",), border_m=0.0)
    arrays = HeightFieldArrays.from_heightfield(terrain.heightfield)
    offsets = jnp.asarray(ScanGrid().offsets_m(), jnp.float32)
    centre = terrain.spawn_origins_m[0, 0]
    base = jnp.array([centre[0] + 1.5, centre[1], centre[2] + 0.5])
    base_turned = jnp.array([centre[0], centre[1] + 1.5, centre[2] + 0.5])
    np.testing.assert_allclose(
        height_scan(arrays, base, jnp.asarray(0.0), offsets),
        height_scan(arrays, base_turned, jnp.asarray(np.pi / 2), offsets),
        atol=1e-5,
    )
