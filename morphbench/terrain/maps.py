"""Terrain maps: tiles laid out on one height field, with the spawn point of every tile.

The training map is the paper's curriculum grid (rows = difficulty levels, columns = terrain types);
the evaluation map is a 5 × 5 tiling of one type at its evaluation parameters. Either becomes one
MuJoCo height field (`attach_to_spec`), centred on the world origin, with a flat border around it.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from morphbench import robot_names as names
from morphbench.errors import MorphbenchError
from morphbench.terrain.generators import (
    ALL_KINDS,
    MAX_LEVEL,
    TRAINING_KINDS,
    Flat,
    TerrainParams,
    TileGeometry,
    eval_params,
    evaluation_geometry,
    generate_tile,
    level_params,
)

HFIELD_NAME = "terrain"
HFIELD_BASE_THICKNESS_M = 1.0  # solid below the lowest point, so nothing falls through pits


@dataclasses.dataclass(frozen=True)
class HeightField:
    """Vertex heights on a regular grid: row index is y, column index is x (MuJoCo's layout)."""

    heights_m: np.ndarray
    """[nrow, ncol] float32 heights [m]."""
    resolution_m: float
    """Grid spacing [m], the same in x and y."""
    origin_xy_m: tuple[float, float]
    """World x, y [m] of vertex (0, 0)."""

    @property
    def extent_xy_m(self) -> tuple[float, float]:
        nrow, ncol = self.heights_m.shape
        return ((ncol - 1) * self.resolution_m, (nrow - 1) * self.resolution_m)

    @property
    def centre_xy_m(self) -> tuple[float, float]:
        width, depth = self.extent_xy_m
        return (self.origin_xy_m[0] + width / 2, self.origin_xy_m[1] + depth / 2)

    @property
    def is_flat(self) -> bool:
        """Every vertex at one height: the field is a plane."""
        return bool(np.all(self.heights_m == self.heights_m.flat[0]))

    @property
    def nbytes(self) -> int:
        """Memory of the heights as MuJoCo (and MJX) store them: one float32 per vertex."""
        return self.heights_m.size * 4

    def window(self, low_xy_m: tuple[float, float], high_xy_m: tuple[float, float]) -> HeightField:
        """The vertices within [low, high] in world x and y (at least one cell, within the field), at
        their world positions: the same ground, cut smaller."""
        (x0, y0), step = self.origin_xy_m, self.resolution_m
        nrow, ncol = self.heights_m.shape
        j0 = min(ncol - 2, max(0, int(np.floor((low_xy_m[0] - x0) / step))))
        i0 = min(nrow - 2, max(0, int(np.floor((low_xy_m[1] - y0) / step))))
        j1 = min(ncol - 1, max(j0 + 1, int(np.ceil((high_xy_m[0] - x0) / step))))
        i1 = min(nrow - 1, max(i0 + 1, int(np.ceil((high_xy_m[1] - y0) / step))))
        return HeightField(self.heights_m[i0:i1 + 1, j0:j1 + 1], step, (x0 + j0 * step, y0 + i0 * step))

    def mujoco_hfield(self) -> tuple[np.ndarray, list[float], float]:
        """Normalised data in [0, 1], MuJoCo's `size` (rx, ry, z range, base) and the geom's z."""
        low, high = float(self.heights_m.min()), float(self.heights_m.max())
        z_range = max(high - low, 1e-6)  # MuJoCo needs a positive elevation range, even when flat
        data = (self.heights_m.astype(np.float64) - low) / z_range
        width, depth = self.extent_xy_m
        return data, [width / 2, depth / 2, z_range, HFIELD_BASE_THICKNESS_M], low


@dataclasses.dataclass(frozen=True)
class TerrainMap:
    """A grid of tiles on one height field."""

    heightfield: HeightField
    kinds: tuple[str, ...]
    """Terrain kind of each tile column."""
    levels: tuple[int | None, ...]
    """Difficulty level of each tile row (None: evaluation parameters; 0: flat ground below level 1)."""
    spawn_origins_m: np.ndarray
    """[rows, columns, 3] world position of each tile's platform centre (z = ground height)."""
    geometry: TileGeometry

    @property
    def shape(self) -> tuple[int, int]:
        return self.spawn_origins_m.shape[:2]


def _assemble(
    tiles: list[list[np.ndarray]], geometry: TileGeometry, border_m: float
) -> tuple[HeightField, np.ndarray]:
    """Lay tiles out row by row (row = +y), add a flat border, centre the field on the origin."""
    if border_m < 0:
        raise MorphbenchError(f"The border must be at least 0 m, got {border_m:g}.")
    border = round(border_m / geometry.resolution_m)
    grid = np.block(tiles)
    # One more vertex row and column close the last tiles; then the flat border.
    grid = np.pad(grid, ((0, 1), (0, 1)))
    grid = np.pad(grid, border)
    nrow, ncol = grid.shape
    origin = (-(ncol - 1) * geometry.resolution_m / 2, -(nrow - 1) * geometry.resolution_m / 2)
    heightfield = HeightField(grid.astype(np.float32), geometry.resolution_m, origin)
    rows, columns = len(tiles), len(tiles[0])
    centre = geometry.cells // 2
    spawn = np.zeros((rows, columns, 3))
    for r in range(rows):
        for c in range(columns):
            i, j = border + r * geometry.cells + centre, border + c * geometry.cells + centre
            spawn[r, c] = (
                origin[0] + j * geometry.resolution_m,
                origin[1] + i * geometry.resolution_m,
                float(grid[i, j]),
            )
    return heightfield, spawn


def _map(
    params: list[list[TerrainParams]],
    kinds: tuple[str, ...],
    levels: tuple[int | None, ...],
    seed: int,
    geometry: TileGeometry,
    border_m: float,
) -> TerrainMap:
    """Generate a grid of tiles (params[row][column]), each from its own seed drawn from `seed`."""
    rng = np.random.default_rng(seed)
    tiles = [[generate_tile(p, int(rng.integers(2**31)), geometry) for p in row] for row in params]
    heightfield, spawn = _assemble(tiles, geometry, border_m)
    return TerrainMap(heightfield, kinds, levels, spawn, geometry)


def training_map(
    seed: int = 0,
    kinds: tuple[str, ...] = TRAINING_KINDS,
    levels: int = MAX_LEVEL,
    geometry: TileGeometry = TileGeometry(),
    border_m: float = 10.0,
    stairs_tread_m: float | None = None,
    flat_level_zero: bool = False,
) -> TerrainMap:
    """The curriculum map: tile (row l-1, column k) is kind k at level l (stairs_tread_m:
    `generators.level_params`). flat_level_zero: one more row below level 1, flat in every column,
    so that tile (row l, column k) is kind k at level l and row 0 is flat ground at level 0."""
    rows = tuple(range(0 if flat_level_zero else 1, levels + 1))
    params = [[Flat() if level == 0 else level_params(kind, level, stairs_tread_m) for kind in kinds]
              for level in rows]
    return _map(params, tuple(kinds), rows, seed, geometry, border_m)


def tiling_map(
    kind: str,
    level: int | None,
    seed: int = 0,
    tiles_per_side: int = 5,
    geometry: TileGeometry = TileGeometry(),
    border_m: float = 10.0,
    stairs_tread_m: float | None = None,
) -> TerrainMap:
    """A tiles_per_side² tiling of one kind at one level (None: the evaluation parameters);
    random kinds draw every tile anew (stairs_tread_m: `generators.level_params`)."""
    tile = eval_params(kind) if level is None else level_params(kind, level, stairs_tread_m)
    params = [[tile] * tiles_per_side for _ in range(tiles_per_side)]
    return _map(params, (kind,) * tiles_per_side, (level,) * tiles_per_side, seed, geometry, border_m)


def evaluation_map(
    kind: str,
    seed: int = 0,
    tiles_per_side: int = 5,
    geometry: TileGeometry | None = None,
    border_m: float = 10.0,
) -> TerrainMap:
    """The paper's evaluation terrain: a 5 × 5 tiling of one kind at its evaluation parameters, on
    that kind's evaluation grid unless `geometry` says otherwise (stairs are finer)."""
    geometry = evaluation_geometry(kind) if geometry is None else geometry
    return tiling_map(kind, None, seed, tiles_per_side, geometry, border_m)


def showcase_map(
    kinds: tuple[str, ...] = ALL_KINDS,
    seed: int = 0,
    geometry: TileGeometry = TileGeometry(),
    border_m: float = 2.0,
) -> TerrainMap:
    """One tile of each kind at its evaluation parameters, side by side in x (Fig. 2, self-tests)."""
    return _map([[eval_params(kind) for kind in kinds]], tuple(kinds), (None,), seed, geometry, border_m)


def attach_to_spec(spec: mujoco.MjSpec, heightfield: HeightField, friction: float = 1.0) -> None:
    """Replace the scene's floor plane (if any) by the terrain, with the floor's contact settings.

    A field of one constant height becomes a plane at that height: the same surface, but a foot
    gets exactly one contact on a plane against about two on a height field's triangles, so flat
    ground steps 1.7 times faster (docs/benchmarks.md). Either way the geom is `TERRAIN_GEOM`, so
    sensors, contacts and the height scan (which reads `heightfield`) do not know which it is.
    """
    floor = next((g for g in spec.geoms if g.name == names.FLOOR_GEOM), None)
    material = ""
    if floor is not None:
        material = floor.material
        spec.delete(floor)
    contact = dict(contype=0, conaffinity=1, condim=3, friction=[friction, 0.005, 0.0001], material=material)
    if heightfield.is_flat:
        spec.worldbody.add_geom(
            name=names.TERRAIN_GEOM,
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 0.05],  # infinite; the third number is only the rendering grid
            pos=[0.0, 0.0, float(heightfield.heights_m.flat[0])],
            **contact,
        )
        return
    data, size, z_low = heightfield.mujoco_hfield()
    nrow, ncol = data.shape
    spec.add_hfield(name=HFIELD_NAME, size=size, nrow=nrow, ncol=ncol, userdata=data.ravel().tolist())
    centre_x, centre_y = heightfield.centre_xy_m
    spec.worldbody.add_geom(
        name=names.TERRAIN_GEOM,
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname=HFIELD_NAME,
        pos=[centre_x, centre_y, z_low],
        **contact,
    )
