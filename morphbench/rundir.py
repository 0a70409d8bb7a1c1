"""A training run's folder: its layout, and the record (config.json) that says what it trained.

    RUN_DIR/config.json          the record: body, resolved recipe, task, provenance
    RUN_DIR/model/               the URDF and MJCF trained on
    RUN_DIR/metrics.csv          one row per iteration
    RUN_DIR/tensorboard/         the same numbers as TensorBoard events
    RUN_DIR/checkpoints/         latest.npz and best.npz (the whole training state, no pickle)
    RUN_DIR/eval/                cot.csv, tracking.parquet, protocol.json (`morphbench evaluate`)
    RUN_DIR/walk.json            the walking benchmark (`morphbench walk`)

Every other module names these files through this one.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from morphbench.errors import MorphbenchError

CONFIG = "config.json"
MODEL = "model"
METRICS = "metrics.csv"
TENSORBOARD = "tensorboard"
CHECKPOINTS = "checkpoints"
EVAL = "eval"
WALK = "walk.json"

SCHEMA_VERSION = 2
"""Version of config.json's layout. 2: the task's overrides are replayed by evaluation, and the
PPO config has an action distribution instead of version 1's unused `init_noise_std`."""


def config_path(run_dir: str | Path) -> Path:
    return Path(run_dir) / CONFIG


def checkpoint_path(run_dir: str | Path, which: str) -> Path:
    return Path(run_dir) / CHECKPOINTS / f"{which}.npz"


def is_run(run_dir: str | Path) -> bool:
    return config_path(run_dir).is_file()


def read_record(run_dir: str | Path) -> dict[str, Any]:
    """The run's record; a missing, damaged or out-of-date file is one sentence naming it."""
    path = config_path(run_dir)
    if not path.is_file():
        raise MorphbenchError(f"{str(run_dir)!r} is not a training run (no {CONFIG}).")
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise MorphbenchError(f"{str(path)!r} cannot be read as a run record ({error}).") from None
    if not isinstance(record, dict) or not {"stroke_m", "seed", "train"} <= set(record):
        raise MorphbenchError(f"{str(path)!r} is not a morphbench run record.")
    if record.get("schema_version", 1) != SCHEMA_VERSION:
        raise MorphbenchError(
            f"{str(path)!r} was written by an older morphbench (record version "
            f"{record.get('schema_version', 1)}, this one reads {SCHEMA_VERSION}); retrain the run."
        )
    return record


def _as_config_value(value: Any) -> Any:
    """JSON gives lists where the frozen configs hold tuples."""
    if isinstance(value, list):
        return tuple(_as_config_value(v) for v in value)
    return value


def task_overrides(record: dict[str, Any]) -> dict[str, Any]:
    """The TaskConfig changes the run trained with, as `make_env` takes them."""
    return {key: _as_config_value(value) for key, value in record["train"]["task_overrides"]}


def ppo_settings(record: dict[str, Any]) -> dict[str, Any]:
    """The run's PPOConfig fields."""
    return {key: _as_config_value(value) for key, value in record["train"]["ppo"].items()}
