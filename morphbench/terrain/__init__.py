"""Terrains: the paper's families, the curriculum and evaluation maps, and the height scan."""

from morphbench.terrain.generators import (
    ALL_KINDS,
    EVALUATION_KINDS,
    TRAINING_KINDS,
    TileGeometry,
    eval_params,
    generate_tile,
    level_params,
)
from morphbench.terrain.maps import (
    HeightField,
    TerrainMap,
    attach_to_spec,
    evaluation_map,
    showcase_map,
    training_map,
)

__all__ = [
    "ALL_KINDS",
    "EVALUATION_KINDS",
    "TRAINING_KINDS",
    "HeightField",
    "TerrainMap",
    "TileGeometry",
    "attach_to_spec",
    "eval_params",
    "evaluation_map",
    "generate_tile",
    "level_params",
    "showcase_map",
    "training_map",
]
