"""A training run's folder: its layout, and the record (config.json) that says what it trained.

    RUN_DIR/config.json          the record: body, resolved recipe, task, provenance
    RUN_DIR/model/               the URDF and MJCF trained on
    RUN_DIR/metrics.csv          one row per iteration
    RUN_DIR/tensorboard/         the same numbers as TensorBoard events
    RUN_DIR/checkpoints/         latest.npz and best.npz (the whole training state, no pickle)
    RUN_DIR/eval/                cot.csv, tracking.parquet, protocol.json (`morphbench evaluate`)
    RUN_DIR/walk.json            the walking benchmark (`morphbench walk`)
    RUN_DIR/.lock                held by the one process writing the run (`hold`)

Every other module names these files through this one, and reads a run through `read_run`: once,
into one checked `RunRecord` that evaluate, walk, play, export and the policy loader all take.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import IO, Any, Mapping

from morphbench.errors import MorphbenchError
from morphbench.files import existing_output_folder, lock_exclusively
from morphbench.morphology import Morphology

CONFIG = "config.json"
MODEL = "model"
METRICS = "metrics.csv"
TENSORBOARD = "tensorboard"
CHECKPOINTS = "checkpoints"
EVAL = "eval"
WALK = "walk.json"
LOCK = ".lock"
CHECKPOINT_NAMES = ("latest", "best")
"""The checkpoints a run keeps in RUN_DIR/checkpoints/: the last one written and the best reward's."""
POLICY_ACTIONS = ("mean", "mode")
"""How a run's deterministic policy can act (`morphbench.train.policy.load_policy`)."""
COT, TRACKING, PROTOCOL = "cot.csv", "tracking.parquet", "protocol.json"
"""The evaluation's files, in RUN_DIR/eval/."""
LADDER, LADDER_PROTOCOL = "ladder.csv", "ladder.json"
"""The difficulty ladder's results and what was run (`morphbench.evaluate.ladder`), in RUN_DIR/eval/."""
LADDER_COLUMNS = ["terrain", "level", "difficulty", "run", "seed", "stroke_m", "cot", "mean_speed_mps",
                  "commanded_speed_mps", "distance_m", "fell", "duration_s"]
"""ladder.csv's columns; `difficulty` is the family's own measure at that level (slope [rad], step or
obstacle height [m])."""
COT_COLUMNS = ["terrain", "run", "seed", "stroke_m", "cot", "mean_speed_mps", "distance_m", "fell", "duration_s",
               "knee_over_limit_share", "knee_peak_over_limit"]
LATER_COT_COLUMNS = ("knee_over_limit_share", "knee_peak_over_limit")
"""Columns that evaluations of earlier morphbench versions lack: read as NaN, not as damage."""

SCHEMA_VERSION = 2
"""Version of config.json's layout. 2: the task's overrides are replayed by evaluation, and the
PPO config has an action distribution instead of version 1's unused `init_noise_std`."""


def config_path(run_dir: str | Path) -> Path:
    return Path(run_dir) / CONFIG


def checkpoint_path(run_dir: str | Path, which: str) -> Path:
    return Path(run_dir) / CHECKPOINTS / f"{which}.npz"


def is_run(run_dir: str | Path) -> bool:
    return config_path(run_dir).is_file()


def check_output_folder(run_dir: str | Path) -> None:
    """A run may be written into a new or empty folder, or an existing run; never into a folder
    that holds something else, whose files it would replace."""
    path = Path(run_dir)
    if not existing_output_folder(path, "run"):
        return
    if is_run(path):
        read_record(path)  # a damaged record is refused here, before it is overwritten
        return
    if any(path.iterdir()):
        raise MorphbenchError(f"{str(run_dir)!r} is a folder with other files and not a morphbench run "
                              f"(no {CONFIG}); choose a new or empty folder.")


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
    _check_record(record, path)
    return record


def _check_record(record: dict[str, Any], path: Path) -> None:
    """The fields that size and build things (body, networks, task), checked before use."""
    from morphbench import validate

    try:
        validate.number(record["stroke_m"], "stroke")
        if record.get("morphology") is not None:
            body = record["morphology"]
            if not isinstance(body, dict) or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                     for v in body.values()):
                raise TypeError("'morphology' must be a table of numbers")
            if Morphology.from_record(record).stroke_m != record["stroke_m"]:
                raise TypeError("'morphology' and 'stroke_m' disagree")
        validate.seed(record["seed"])
        validate.count(record["observation_size"], "observation size", 1, 100_000)
        validate.count(record.get("policy_observation_size", record["observation_size"]), "policy observation size",
                       1, record["observation_size"])
        validate.count(record["action_size"], "action size", 1, 64)
        train = record["train"]
        if not isinstance(train, dict) or not isinstance(train["ppo"], dict):
            raise TypeError("'train' must hold a 'ppo' table")
        pairs = train["task_overrides"]
        if not isinstance(pairs, list) or not all(
                isinstance(p, list) and len(p) == 2 and isinstance(p[0], str) for p in pairs):
            raise TypeError("'task_overrides' must be a list of [name, value] pairs")
    except (KeyError, TypeError, MorphbenchError) as error:
        detail = f"no {error}" if isinstance(error, KeyError) else str(error)
        raise MorphbenchError(f"{str(path)!r} is a damaged run record ({detail}).") from None


def _as_config_value(value: Any) -> Any:
    """JSON gives lists where the frozen configs hold tuples."""
    if isinstance(value, list):
        return tuple(_as_config_value(v) for v in value)
    return value


@dataclasses.dataclass(frozen=True)
class RunRecord:
    """A training run as its record says, read and checked once (`read_run`)."""

    directory: Path
    body: Morphology
    seed: int
    task_overrides: tuple[tuple[str, Any], ...]
    """The TaskConfig changes the run trained with, as `make_env` takes them (sorted pairs: hashable)."""
    ppo_settings: tuple[tuple[str, Any], ...]
    """The run's PPOConfig fields."""
    observation_size: int
    """What the training env gave both networks; the policy read its first policy_observation_size."""
    action_size: int
    policy_observation_size: int
    record: Mapping[str, Any] = dataclasses.field(repr=False, compare=False)
    """The whole config.json, for what is not a field here (provenance, the recipe's other parts)."""

    @property
    def name(self) -> str:
        return self.record.get("name", self.directory.name)

    def checkpoint(self, which: str) -> Path:
        return checkpoint_path(self.directory, which)


RunLike = RunRecord | str | Path
"""What every reader of a run takes: its `RunRecord`, or its folder."""


def directory_of(run: RunLike) -> Path:
    return run.directory if isinstance(run, RunRecord) else Path(run)


def read_run(run: RunLike) -> RunRecord:
    """The run in a folder (a `RunRecord` is returned as it is); a missing or damaged record is one sentence."""
    if isinstance(run, RunRecord):
        return run
    record = read_record(run)
    return RunRecord(directory=Path(run), body=Morphology.from_record(record), seed=int(record["seed"]),
               task_overrides=tuple(sorted((key, _as_config_value(value))
                                           for key, value in record["train"]["task_overrides"])),
               ppo_settings=tuple((key, _as_config_value(value)) for key, value in record["train"]["ppo"].items()),
               observation_size=int(record["observation_size"]), action_size=int(record["action_size"]),
               policy_observation_size=int(record.get("policy_observation_size", record["observation_size"])),
               record=record)


def hold(run_dir: str | Path) -> IO:
    """The run's lock, held until the handle is closed (or the process dies): one writer per run,
    whether a training, a sweep's worker, an evaluation or the walking benchmark."""
    run_dir = Path(run_dir)
    return lock_exclusively(run_dir / LOCK, f"{str(run_dir)!r} is being written by another morphbench process "
                                            f"(a training, a sweep or an evaluation of it); wait until it ends.")


def check_policy_action(action: object) -> str:
    """The action, or one sentence: a deterministic policy acts by its mean or its mode."""
    if action not in POLICY_ACTIONS:
        raise MorphbenchError(f"The policy action must be {' or '.join(map(repr, POLICY_ACTIONS))}, got {action!r}.")
    return action
