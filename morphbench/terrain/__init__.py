"""Terrains: the paper's families, the curriculum and evaluation maps, and the height scan.

The generators need only numpy; the maps (MuJoCo) load on first use, so that importing the
generators does not import MuJoCo (whose OpenGL platform is fixed at import, see `play`).
"""

from morphbench.terrain.generators import (
    ALL_KINDS,
    EVALUATION_KINDS,
    TRAINING_KINDS,
    TileGeometry,
    eval_params,
    generate_tile,
    level_params,
)

_MAPS = ("HeightField", "TerrainMap", "attach_to_spec", "evaluation_map", "showcase_map", "tiling_map",
         "training_map")

__all__ = ["ALL_KINDS", "EVALUATION_KINDS", "TRAINING_KINDS", "TileGeometry", "eval_params", "generate_tile",
           "level_params", *_MAPS]


def __getattr__(name: str):
    if name in _MAPS:
        from morphbench.terrain import maps

        return getattr(maps, name)
    raise AttributeError(f"module 'morphbench.terrain' has no attribute {name!r}")
