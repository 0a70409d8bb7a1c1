"""Height-field generators for the paper's terrain families (numpy, metres, one seed → one tile).

Every tile is square, `TileGeometry.size_m` wide, sampled at the vertices of a grid with spacing
`resolution_m`; row index is y, column index is x (MuJoCo's height-field layout). Every tile has
height 0 along its border, so tiles of any kind join without a step, and a flat spawn platform of
`platform_m` at its centre, as the pyramids of Rudin et al. (2021) do.

Difficulty level 1–12 maps linearly onto the paper's ranges (section II); evaluation tiles use the
paper's fixed parameters (section IV-B). The choices the paper leaves open are in docs/terrain.md.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable

import numpy as np

from morphbench.errors import MorphbenchError

MIN_LEVEL, MAX_LEVEL = 1, 12

TRAINING_KINDS = ("smooth_slope", "rough_slope", "stairs_up", "stairs_down", "random_obstacles")
EVALUATION_KINDS = (
    "stairs_up", "stairs_down", "smooth_slope", "rough_slope", "random_obstacles", "wavy", "flat",
)
ALL_KINDS = ("flat", "smooth_slope", "rough_slope", "stairs_up", "stairs_down", "random_obstacles", "wavy")


@dataclasses.dataclass(frozen=True)
class TileGeometry:
    size_m: float = 8.0
    """Side of one square tile [m] (the paper's 8 m × 8 m)."""
    resolution_m: float = 0.1
    """Grid spacing of the height field [m]."""
    platform_m: float = 2.0
    """Side of the flat spawn platform at the tile's centre [m]."""

    @property
    def cells(self) -> int:
        cells = round(self.size_m / self.resolution_m)
        if not math.isclose(cells * self.resolution_m, self.size_m, rel_tol=1e-9):
            raise MorphbenchError(
                f"The tile size {self.size_m:g} m is not a whole number of {self.resolution_m:g} m cells."
            )
        return cells

    def local_coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """x and y [m] of the tile's vertices, each [cells, cells], with (0, 0) at a corner.

        The far edge (x = size) belongs to the next tile, so a tile has `cells` vertices a side.
        """
        axis = np.arange(self.cells) * self.resolution_m
        x, y = np.meshgrid(axis, axis)  # row = y, column = x
        return x, y

    def distance_from_centre(self) -> np.ndarray:
        """Chebyshev distance [m] of every vertex from the tile centre: the pyramids' radius."""
        x, y = self.local_coordinates()
        centre = self.size_m / 2
        return np.maximum(np.abs(x - centre), np.abs(y - centre))


STAIRS_EVALUATION_RESOLUTION_M = 0.025
"""Grid spacing of the evaluation stairs [m]. A height field interpolates between vertices, so a
riser is a ramp one cell wide; at 2.5 cm the paper's 0.35 m riser rises at 86°, which is what its
Isaac Gym mesh (vertical risers) looks like to a 36 mm foot. Only the evaluation tilings pay for it
(about a third of the physics rate, docs/benchmarks.md); the curriculum map keeps 0.1 m."""


def evaluation_geometry(kind: str) -> TileGeometry:
    """The tile geometry of one kind's evaluation terrain: the default grid, finer for stairs."""
    check_kind(kind)
    if kind in ("stairs_up", "stairs_down"):
        return TileGeometry(resolution_m=STAIRS_EVALUATION_RESOLUTION_M)
    return TileGeometry()


# Parameters of each family. Each is a frozen dataclass; `generate_tile` dispatches on its type.


@dataclasses.dataclass(frozen=True)
class Flat:
    pass


@dataclasses.dataclass(frozen=True)
class SmoothSlope:
    slope_rad: float
    """Angle of the four faces of a pyramid whose summit is the spawn platform."""


@dataclasses.dataclass(frozen=True)
class RoughSlope:
    slope_rad: float
    perturbation_low_m: float
    perturbation_high_m: float
    """Heights added outside the platform are uniform in [low, high] at the nodes of a coarse grid."""
    perturbation_cell_m: float = 0.2
    """Spacing of that coarse grid; the heights between its nodes are interpolated linearly, as
    legged_gym's rough terrain does (random heights every 0.2 m, linear in between)."""


@dataclasses.dataclass(frozen=True)
class Stairs:
    step_height_m: float
    step_width_m: float
    """Flat tread depth; rounded to whole grid cells (at least one). The riser's one-cell ramp comes
    on top, so a step is one cell longer than its tread and every tread is flat over its whole
    depth, as on the paper's stairs."""
    up: bool
    """True: the platform is the bottom of a pit and walking out climbs; False: it is the top."""


@dataclasses.dataclass(frozen=True)
class RandomObstacles:
    min_height_m: float
    max_height_m: float
    min_size_m: float = 0.1
    max_size_m: float = 0.8
    count: int = 220
    """Rectangular blocks per tile; sides uniform in [min_size, max_size], rounded to cells. 220
    blocks of the paper's sizes cover about half of the tile, as legged_gym's 20 blocks of 1–2 m
    do (the paper gives no count)."""
    pit_share: float = 0.5
    """Share of the blocks that are pits (sunk by their height instead of raised), as in
    legged_gym's obstacles, whose heights are drawn from ±h and ±h/2."""


@dataclasses.dataclass(frozen=True)
class Wavy:
    waves: int
    """Whole waves across the tile in x and in y, so that its border and centre are at height 0."""
    amplitude_m: float
    """Half the peak-to-trough height: heights lie in [-amplitude, amplitude]."""


TerrainParams = Flat | SmoothSlope | RoughSlope | Stairs | RandomObstacles | Wavy


def _lerp(low: float, high: float, level: int) -> float:
    """The paper's range mapped linearly onto levels 1..12."""
    return low + (high - low) * (level - MIN_LEVEL) / (MAX_LEVEL - MIN_LEVEL)


# The paper's numbers (section II for levels, section IV-B for evaluation), in one place.
SLOPE_RANGE_RAD = (0.05, 0.4)
STEP_HEIGHT_RANGE_M = (0.05, 0.35)
STEP_WIDTH_RANGE_M = (0.05, 0.3)
OBSTACLE_HEIGHT_RANGE_M = (0.05, 0.35)
EVAL_PERTURBATION_M = (0.05, 0.15)
EVAL_OBSTACLE_SIZE_M = (0.1, 0.8)
# The paper's Wavy: 3 waves, "amplitude 0.35 m", read as crest to trough (docs/terrain.md): then its
# steepest slope is 0.39 rad, the training's top slope; read as ±0.35 m it would be 0.69 rad (39°),
# 0.7 m from trough to crest, steeper than anything trained and taller than Spot stands.
EVAL_WAVES, EVAL_WAVE_AMPLITUDE_M = 3, 0.175
WAVE_AMPLITUDE_RANGE_M = (0.025, 0.175)  # not in the paper: wavy is an evaluation-only terrain


def level_params(kind: str, level: int, stairs_tread_m: float | None = None) -> TerrainParams:
    """Parameters of one terrain kind at difficulty level 1..12. stairs_tread_m: None gives the
    paper's tread, which grows with the step (0.05 → 0.3 m); a number holds the tread there at every
    level, as legged_gym holds 0.31 m (docs/terrain.md, "Tread of the training stairs")."""
    check_kind(kind)
    check_level(level)
    if kind == "flat":
        return Flat()
    if kind == "smooth_slope":
        return SmoothSlope(_lerp(*SLOPE_RANGE_RAD, level))
    if kind == "rough_slope":
        # The paper gives roughness only for evaluation; training scales it with the level.
        scale = level / MAX_LEVEL
        return RoughSlope(
            _lerp(*SLOPE_RANGE_RAD, level),
            EVAL_PERTURBATION_M[0] * scale,
            EVAL_PERTURBATION_M[1] * scale,
        )
    if kind in ("stairs_up", "stairs_down"):
        tread_m = _lerp(*STEP_WIDTH_RANGE_M, level) if stairs_tread_m is None else stairs_tread_m
        return Stairs(_lerp(*STEP_HEIGHT_RANGE_M, level), tread_m, kind == "stairs_up")
    if kind == "random_obstacles":
        return RandomObstacles(OBSTACLE_HEIGHT_RANGE_M[0], _lerp(*OBSTACLE_HEIGHT_RANGE_M, level))
    return Wavy(EVAL_WAVES, _lerp(*WAVE_AMPLITUDE_RANGE_M, level))


def eval_params(kind: str) -> TerrainParams:
    """The paper's evaluation parameters (section IV-B)."""
    check_kind(kind)
    if kind == "flat":
        return Flat()
    if kind == "smooth_slope":
        return SmoothSlope(SLOPE_RANGE_RAD[1])
    if kind == "rough_slope":
        return RoughSlope(SLOPE_RANGE_RAD[1], *EVAL_PERTURBATION_M)
    if kind in ("stairs_up", "stairs_down"):
        return Stairs(STEP_HEIGHT_RANGE_M[1], STEP_WIDTH_RANGE_M[1], kind == "stairs_up")
    if kind == "random_obstacles":
        return RandomObstacles(OBSTACLE_HEIGHT_RANGE_M[0], OBSTACLE_HEIGHT_RANGE_M[1], *EVAL_OBSTACLE_SIZE_M)
    return Wavy(EVAL_WAVES, EVAL_WAVE_AMPLITUDE_M)


def check_kind(kind: str) -> None:
    if kind not in ALL_KINDS:
        raise MorphbenchError(f"Unknown terrain kind {kind!r}; choose one of {', '.join(ALL_KINDS)}.")


def check_level(level: int) -> None:
    if isinstance(level, bool) or not isinstance(level, int) or not MIN_LEVEL <= level <= MAX_LEVEL:
        raise MorphbenchError(f"The terrain level must be a whole number from 1 to 12, got {level!r}.")


def generate_tile(
    params: TerrainParams, seed: int = 0, geometry: TileGeometry = TileGeometry()
) -> np.ndarray:
    """Vertex heights [m] of one tile, float64 [cells, cells]; the same seed gives the same tile."""
    generator = _GENERATORS[type(params)]
    return generator(params, np.random.default_rng(seed), geometry)


def _flat(params: Flat, rng: np.random.Generator, geometry: TileGeometry) -> np.ndarray:
    return np.zeros((geometry.cells, geometry.cells))


def _pyramid(slope_rad: float, geometry: TileGeometry) -> np.ndarray:
    """A pyramid with a flat top (the platform) and height 0 at the tile's border."""
    distance = np.maximum(geometry.distance_from_centre(), geometry.platform_m / 2)
    return math.tan(slope_rad) * (geometry.size_m / 2 - distance)


def _smooth_slope(params: SmoothSlope, rng: np.random.Generator, geometry: TileGeometry) -> np.ndarray:
    return _pyramid(params.slope_rad, geometry)


def _rough_slope(params: RoughSlope, rng: np.random.Generator, geometry: TileGeometry) -> np.ndarray:
    node_cells = max(1, round(params.perturbation_cell_m / geometry.resolution_m))
    nodes = -(-geometry.cells // node_cells) + 1  # the last node lies on or beyond the far border
    noise_nodes = rng.uniform(params.perturbation_low_m, params.perturbation_high_m, (nodes, nodes))
    # Nodes on the border or the platform hold 0, so the roughness ramps down to both over one
    # node spacing instead of stepping (tiles join at height 0; the spawn platform stays flat).
    node_geometry_m = np.arange(nodes) * node_cells * geometry.resolution_m
    node_x, node_y = np.meshgrid(node_geometry_m, node_geometry_m)
    centre = geometry.size_m / 2
    node_distance = np.maximum(np.abs(node_x - centre), np.abs(node_y - centre))
    on_platform = node_distance <= geometry.platform_m / 2 + 1e-9
    on_border = (node_x <= 1e-9) | (node_y <= 1e-9) | (node_x >= geometry.size_m - 1e-9) | (node_y >= geometry.size_m - 1e-9)
    noise_nodes[on_platform | on_border] = 0.0
    noise = _bilinear(noise_nodes, node_cells, geometry.cells)
    noise[_platform_mask(geometry)] = 0.0  # vertices between platform nodes
    noise[0, :] = noise[:, 0] = 0.0
    return _pyramid(params.slope_rad, geometry) + noise


def _bilinear(nodes: np.ndarray, node_cells: int, cells: int) -> np.ndarray:
    """Values at every vertex [cells, cells] from a grid of nodes `node_cells` vertices apart."""
    position = np.arange(cells) / node_cells
    low = np.minimum(np.floor(position).astype(int), nodes.shape[0] - 2)
    frac = position - low
    rows = nodes[low] * (1 - frac)[:, None] + nodes[low + 1] * frac[:, None]  # along y
    return rows[:, low] * (1 - frac)[None, :] + rows[:, low + 1] * frac[None, :]  # along x


def stair_tread_cells(params: Stairs, geometry: TileGeometry) -> int:
    """Tread depth in grid cells: the nearest whole number, at least one."""
    return max(1, round(params.step_width_m / geometry.resolution_m))


def stair_step_m(params: Stairs, geometry: TileGeometry) -> float:
    """Horizontal length of one step [m]: its flat tread plus the one-cell ramp of its riser."""
    return (stair_tread_cells(params, geometry) + 1) * geometry.resolution_m


def _stairs(params: Stairs, rng: np.random.Generator, geometry: TileGeometry) -> np.ndarray:
    step_m = stair_step_m(params, geometry)
    # Rings of constant height around the platform; the outermost ring (ring 0) is at height 0.
    # A ring holds tread + 1 vertices of one height, so its tread is flat over its whole depth.
    ring_space_m = geometry.size_m / 2 - geometry.platform_m / 2
    steps = math.floor(ring_space_m / step_m + 1e-9)
    beyond_platform = geometry.distance_from_centre() - geometry.platform_m / 2
    steps_from_platform = np.clip(np.ceil(beyond_platform / step_m - 1e-9), 0, steps)
    rings_below_platform = steps - steps_from_platform
    sign = -1.0 if params.up else 1.0
    return sign * params.step_height_m * rings_below_platform


def _random_obstacles(
    params: RandomObstacles, rng: np.random.Generator, geometry: TileGeometry
) -> np.ndarray:
    cells, res = geometry.cells, geometry.resolution_m
    heights = np.zeros((cells, cells))
    for _ in range(params.count):
        width, depth = (
            max(1, round(rng.uniform(params.min_size_m, params.max_size_m) / res)) for _ in range(2)
        )
        column, row = rng.integers(0, cells - width + 1), rng.integers(0, cells - depth + 1)
        height = rng.uniform(params.min_height_m, params.max_height_m)
        sign = -1.0 if rng.uniform() < params.pit_share else 1.0
        heights[row : row + depth, column : column + width] = sign * height  # a later block covers
    heights[_platform_mask(geometry)] = 0.0
    heights[0, :] = heights[:, 0] = 0.0  # the border stays at 0, where neighbouring tiles join
    return heights


def _wavy(params: Wavy, rng: np.random.Generator, geometry: TileGeometry) -> np.ndarray:
    x, y = geometry.local_coordinates()
    wavenumber = 2 * math.pi * params.waves / geometry.size_m
    # Zero along every border (whole waves) and at the centre (an odd number of half waves).
    waves = params.amplitude_m * np.sin(wavenumber * x) * np.sin(wavenumber * y)
    # Blend smoothly to the flat platform over one metre.
    beyond = (geometry.distance_from_centre() - geometry.platform_m / 2) / 1.0
    blend = np.clip(beyond, 0.0, 1.0)
    return waves * blend * blend * (3 - 2 * blend)


def _platform_mask(geometry: TileGeometry) -> np.ndarray:
    return geometry.distance_from_centre() <= geometry.platform_m / 2 + 1e-9


_GENERATORS: dict[type, Callable[..., np.ndarray]] = {
    Flat: _flat,
    SmoothSlope: _smooth_slope,
    RoughSlope: _rough_slope,
    Stairs: _stairs,
    RandomObstacles: _random_obstacles,
    Wavy: _wavy,
}


def parse_terrains(text: str) -> tuple[str, ...]:
    """'all' or a comma list of evaluation terrains → their kinds, checked."""
    from morphbench.validate import comma_items

    kinds = EVALUATION_KINDS if text == "all" else tuple(comma_items(text, "The list of terrains"))
    unknown = [k for k in kinds if k not in EVALUATION_KINDS]
    if unknown or not kinds:
        raise MorphbenchError(
            f"Unknown evaluation terrain {', '.join(unknown) or repr(text)}; choose 'all' or some of "
            f"{', '.join(EVALUATION_KINDS)}."
        )
    return kinds
