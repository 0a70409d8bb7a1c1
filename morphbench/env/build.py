"""Building the locomotion task: `make_env` (a Brax Env on MJX or MuJoCo C) and its terrain."""

from __future__ import annotations

from typing import Any

import numpy as np

import morphbench._quiet_mjx  # noqa: F401, I001  (first: silences mjx's Warp notice before brax or mjx load it)
from morphbench.env.batched import TrainingEnv
from morphbench.env.config import TaskConfig, apply_overrides, check_task
from morphbench.env.locomotion import LocomotionEnv, PhysicsState
from morphbench.env.physics import VariantPool, make_backend, resolve_backend
from morphbench.env.scene import SceneLayout, build_task_model
from morphbench.errors import MorphbenchError
from morphbench.model import ModelConfig
from morphbench.morphology import Morphology
from morphbench.terrain import generators
from morphbench.terrain.maps import TerrainMap, evaluation_map, tiling_map, training_map

__all__ = ["LocomotionEnv", "PhysicsState", "TaskConfig", "make_env", "make_terrain", "wrap_for_training"]


def make_terrain(terrain: str, config: TaskConfig) -> tuple[TerrainMap, bool]:
    """'curriculum' | KIND | 'eval:KIND' | 'eval:KIND:LEVEL' → the map, and whether the curriculum
    drives it. 'eval:KIND:LEVEL' is the evaluation tiling (its grid) at a training level: the
    difficulty ladder."""
    tread_m = config.curriculum.stairs_tread_m
    if terrain == "curriculum":
        return training_map(seed=config.terrain_seed, kinds=config.curriculum.kinds, stairs_tread_m=tread_m,
                            flat_level_zero=config.curriculum.flat_level_zero), True
    if terrain.startswith("eval:"):
        kind, _, level = terrain.removeprefix("eval:").partition(":")
        if level:
            generators.check_level(int(level))
            return tiling_map(kind, int(level), seed=config.terrain_seed,
                              geometry=generators.evaluation_geometry(kind), stairs_tread_m=tread_m), False
        return evaluation_map(kind, seed=config.terrain_seed), False
    generators.check_kind(terrain)
    generators.check_level(config.terrain_level)
    level = None if terrain == "flat" else config.terrain_level  # flat ground has no difficulty
    return tiling_map(terrain, level, seed=config.terrain_seed, stairs_tread_m=tread_m), False


def make_env(
    body: Morphology | float,
    terrain: str = "curriculum",
    backend: str = "auto",
    seed: int = 0,
    *,
    threads: int | None = None,
    robots: int | None = None,
    privileged_critic: bool = False,
    **overrides: Any,
) -> LocomotionEnv:
    """The locomotion task for a body: a `Morphology`, or a prismatic stroke in m (plain Spot's
    other parameters).

    terrain: 'curriculum' (the paper's training map), a kind such as 'stairs_up' (a 5 × 5 tiling
    at `terrain_level`), or 'eval:KIND' (the evaluation tiling). backend: 'auto', 'mjx', 'mujoco' or
    'warp'. seed: draws the randomised worlds. threads: MuJoCo C's threads. robots: how many robots
    are stepped at once, which the 'warp' backend sizes its contact buffer for (required there).
    privileged_critic: append the value network's own observation (`observation_parts`).
    overrides: TaskConfig fields, dotted for sections (e.g. `**{"noise.enabled": False}`).
    """
    config = check_task(apply_overrides(TaskConfig(), overrides))
    morphology = body if isinstance(body, Morphology) else Morphology(body)
    terrain_map, curriculum = make_terrain(terrain, config)
    model_config = ModelConfig()
    model = build_task_model(morphology, terrain_map, model_config)
    layout = SceneLayout.from_model(
        model, morphology, config.action_scale_rad, config.slide_action_scale_fraction, model_config
    )
    r = config.randomization
    pool = (
        VariantPool.sample(model, layout.base_body, r.variants, r.friction, r.base_mass_delta_kg, seed)
        if r.enabled
        else VariantPool.nominal(model, layout.base_body, layout.terrain_geom)
    )
    physics = make_backend(
        resolve_backend(backend), model, pool, config.substeps(layout.physics_dt_s),
        layout.base_body, layout.terrain_geom, threads, robots,
    )
    # Each variant's world as the critic may read it: ground friction, kg added to the base.
    worlds = np.stack([pool.friction, pool.base_mass_kg - model.body_mass[layout.base_body]], axis=-1)
    return LocomotionEnv(layout, terrain_map, physics, config, model.key_qpos[0], worlds, curriculum,
                          privileged_critic)


def wrap_for_training(env: LocomotionEnv, episode_length: int | None = None, action_repeat: int = 1,
                      randomization_fn: Any = None) -> TrainingEnv:
    """The `wrap_env_fn` for Brax's ppo.train: vmap (and the env's own restart), nothing else."""
    if action_repeat != 1 or randomization_fn is not None:
        raise MorphbenchError("The locomotion env repeats no actions and randomises itself.")
    return TrainingEnv(env)
