"""`morphbench train`: one training run in one run directory (`morphbench.rundir`), resumable."""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import functools
import json
import math
import time
from pathlib import Path
from typing import Any, Callable

import jax
import numpy as np

from morphbench import rundir
from morphbench.env import make_env, wrap_for_training
from morphbench.env.observation import CRITIC
from morphbench.errors import MorphbenchError
from morphbench.files import open_no_follow, remove_stale_temporaries, write_atomically, write_text_atomically
from morphbench.model import write_model
from morphbench.morphology import Morphology
from morphbench.train import checkpoint, provenance
from morphbench.train.config import TrainConfig, recipe, recipe_hash
from morphbench.train.ppo import Learner, RobotTiles, open_scan

LATEST, BEST = "latest.npz", "best.npz"
TILES = "tiles.npz"
"""Beside latest.npz: each robot's tile (`RobotTiles`) at the same iteration."""
FIRST_COLUMNS = ("iteration", "env_steps", "wall_s", "episode_reward", "episode_length", "tracking_lin_vel",
                 "tracking_ang_vel", "terrain_level", "env_steps_per_s")


def config_record(morphology: Morphology, config: TrainConfig, seed: int, backend: str, env) -> dict[str, Any]:
    return {
        "schema_version": rundir.SCHEMA_VERSION,
        "stroke_m": morphology.stroke_m,
        "morphology": morphology.record(),
        "seed": seed,
        "preset": config.preset,
        "train": dataclasses.asdict(config),
        "recipe": recipe(config),
        "recipe_hash": recipe_hash(config),
        "backend": backend,
        "observation_size": env.observation_size,
        "policy_observation_size": env.policy_observation_size,
        "action_size": env.action_size,
        "total_mass_kg": env.layout.total_mass_kg,
        "env_steps_per_iteration": config.ppo.env_steps_per_iteration,
        "num_timesteps": config.num_timesteps,
        "code": provenance.code_version(),
        "libraries": provenance.library_versions(),
        "device": provenance.device(),
    }


PROVENANCE = ("code", "libraries", "device")
"""What produced a run (`provenance`): a resumed run keeps the first and lists the others under "resumed"."""


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, (list, tuple)) else value


def _warm_start(init_from: str | Path, morphology: Morphology, record: dict[str, Any]):
    """init_from's best checkpoint and what config.json keeps of it; refuses another body or network."""
    from morphbench.train.policy import load_training_state

    source = rundir.read_record(init_from)
    if Morphology.from_record(source) != morphology:
        raise MorphbenchError(f"--init-from {str(init_from)!r} trained {Morphology.from_record(source).describe()}, "
                              f"not {morphology.describe()}: a warm start keeps the body.")
    for key in ("observation_size", "action_size"):
        if source[key] != record[key]:
            raise MorphbenchError(f"--init-from {str(init_from)!r} has {key} {source[key]}, this run {record[key]}.")
    for key in ("policy_hidden_layers", "value_hidden_layers", "activation", "normalize_observations"):
        theirs, ours = _plain(source["train"]["ppo"][key]), _plain(record["train"]["ppo"][key])
        if theirs != ours:
            raise MorphbenchError(f"--init-from {str(init_from)!r} has ppo.{key} {theirs}, this run {ours}: "
                                  f"the networks must match.")
    state, _ = load_training_state(init_from, "best")
    return state, {"run": str(Path(init_from).resolve()), "checkpoint": "best", "preset": source["preset"],
                   "recipe_hash": source["recipe_hash"], "env_steps": int(state.env_steps)}


def _read_rows(path: Path) -> list[dict[str, str]]:
    try:
        with open_no_follow(path, "r") as handle:
            return list(csv.DictReader(handle))
    except FileNotFoundError:
        return []
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise MorphbenchError(f"Cannot read {str(path)!r} ({error}).") from None


def _number_or_nan(text: str | None) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _kept_rows(path: Path, through_iteration: int) -> list[dict[str, str]]:
    """metrics.csv's rows 1..through_iteration, which a resumed run keeps; refuses a damaged file
    (a missing, repeated or unreadable row), since its curve would silently have gaps."""
    rows = _read_rows(path)
    if rows and None in rows[-1].values():
        rows = rows[:-1]  # a last row cut short by a crash: after the checkpoint, so dropped anyway
    try:
        kept = [r for r in rows if int(r["iteration"]) <= through_iteration]
        wall = [float(r["wall_s"]) for r in kept]
    except (KeyError, TypeError, ValueError):
        raise MorphbenchError(f"{str(path)!r} is damaged (a row without a readable iteration or wall time); "
                              f"start the run anew in another folder.") from None
    if [int(r["iteration"]) for r in kept] != list(range(1, through_iteration + 1)) or not all(map(math.isfinite, wall)):
        raise MorphbenchError(f"{str(path)!r} does not hold one row for each of the checkpoint's {through_iteration} "
                              f"iterations (it has {len(kept)}); it is damaged: start the run anew in another folder.")
    return kept


class MetricsLog:
    """metrics.csv (one row per iteration, flushed at once) and TensorBoard events."""

    def __init__(self, run_dir: Path, keep_through_iteration: int, best_after_iteration: int = 0):
        """Reads (and checks) what a resumed run keeps; `start` writes. The best reward is of the
        rows after `best_after_iteration` (a warm-up's are not the run's)."""
        self.run_dir, self.keep_through_iteration = run_dir, keep_through_iteration
        self.path = run_dir / rundir.METRICS
        self.rows = _kept_rows(self.path, keep_through_iteration)
        self.columns: list[str] | None = list(self.rows[0].keys()) if self.rows else None
        self.wall_s = float(self.rows[-1]["wall_s"]) if self.rows else 0.0
        rewards = [_number_or_nan(r.get("episode_reward")) for r in self.rows
                   if int(r["iteration"]) > best_after_iteration]
        self.best_reward = max((x for x in rewards if math.isfinite(x)), default=-math.inf)

    def _write_all(self, path: Path) -> None:
        with open_no_follow(path, "w") as handle:
            writer = csv.DictWriter(handle, self.columns, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(self.rows)

    def start(self) -> None:
        remove_stale_temporaries(self.run_dir, [rundir.METRICS])  # what a killed rewrite left
        # Rows after the checkpoint we resume from are dropped, so no iteration appears twice.
        if self.columns:
            self._write_all(self.path)
        elif self.path.exists():
            self.path.unlink()
        from tensorboardX import SummaryWriter

        self.tensorboard = SummaryWriter(str(self.run_dir / rundir.TENSORBOARD), purge_step=self.keep_through_iteration + 1)

    def append(self, row: dict[str, float]) -> None:
        if self.columns is None:
            self.columns = list(FIRST_COLUMNS) + sorted(k for k in row if k not in FIRST_COLUMNS)
            with open_no_follow(self.path, "w") as handle:
                csv.DictWriter(handle, self.columns).writeheader()
        added = sorted(k for k in row if k not in self.columns)
        if added:
            # A stage logs what the one before did not (the map's families after a flat warm-up):
            # the file gets the new columns, blank in the rows before.
            self.columns += added
            write_atomically(self.path, self._write_all)
        with open_no_follow(self.path, "a") as handle:
            csv.DictWriter(handle, self.columns, extrasaction="ignore").writerow(row)
            handle.flush()
        self.rows.append({k: str(v) for k, v in row.items()})
        for name, value in row.items():
            if name != "iteration" and math.isfinite(value):
                self.tensorboard.add_scalar(name, value, int(row["iteration"]))
        self.tensorboard.flush()


def _saved_tiles(path: Path, learner: Learner, iteration: int, print_fn: Callable[[str], None]):
    """The robots' tiles saved with the checkpoint a run resumes from, or None (with a line saying
    so) where there are none of that iteration and robot count: a killed save, or a checkpoint
    written before tiles were saved. Then the robots start afresh on levels 1..initial_max_level."""
    robots = learner.config.num_envs
    template = RobotTiles(np.int32(0), np.zeros(robots, np.int32), np.zeros(robots, np.int32))
    try:
        tiles = checkpoint.load(path, template)
    except MorphbenchError:
        tiles = None
    if tiles is None or int(tiles.iteration) != iteration:
        print_fn("no robot tiles saved with this checkpoint: the robots start again on the first curriculum levels")
        return None
    return tiles


def _format_duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    minutes, secs = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m" if hours else f"{minutes}m{secs:02d}s"


def train(
    body: Morphology | float,
    config: TrainConfig,
    run_dir: str | Path,
    seed: int = 0,
    backend: str = "auto",
    resume: bool = False,
    init_from: str | Path | None = None,
    print_fn: Callable[[str], None] = functools.partial(print, flush=True),
    hold_lock: bool = True,
) -> Path:
    """Train one morphology (a Morphology, or a stroke of plain Spot's other parameters); returns the
    run directory. Resumes from checkpoints/latest.npz. `init_from`: another run whose best
    checkpoint's weights and observation statistics start this one (fine-tuning, e.g. on slopes
    after flat ground); the optimiser and the step count start afresh. The run's lock
    (`rundir.hold`) is held while it writes, unless the caller holds it (`hold_lock=False`)."""
    run_dir = Path(run_dir)
    checkpoints = run_dir / rundir.CHECKPOINTS
    if (checkpoints / LATEST).exists() and not resume:
        raise MorphbenchError(f"{str(run_dir)!r} already holds a run; pass --resume to continue it.")
    morphology = body if isinstance(body, Morphology) else Morphology(body)
    warmup_end = config.warmup.iterations

    def stage_env(warming_up: bool):
        terrain, overrides = ((config.warmup.terrain, config.warmup.task_overrides) if warming_up
                              else (config.terrain, config.task_overrides))
        return make_env(morphology, terrain, backend, seed, robots=config.stage_ppo(warming_up).num_envs,
                        privileged_critic=config.ppo.privileged_critic, **dict(overrides))

    env = stage_env(warming_up=warmup_end > 0)
    record = config_record(morphology, config, seed, env.backend, env)
    if init_from is not None:
        warm_state, record["init_from"] = _warm_start(init_from, morphology, record)
    config_path = rundir.config_path(run_dir)
    previous = rundir.read_record(run_dir) if resume and config_path.exists() else None
    if previous is not None:
        if (previous["recipe_hash"], Morphology.from_record(previous), previous["seed"]) != (
                record["recipe_hash"], morphology, seed) or previous.get("init_from") != record.get("init_from"):
            raise MorphbenchError(f"{str(run_dir)!r} holds a run with another recipe, body, seed or starting point.")
    learner = Learner(wrap_for_training(env), config.stage_ppo(warming_up=warmup_end > 0))
    state = learner.init(seed)
    resuming = resume and (checkpoints / LATEST).exists()
    if resuming:
        checkpoint.refuse_policy_only(checkpoints / LATEST)
        state = checkpoint.load(checkpoints / LATEST, state)
    elif init_from is not None:
        # Weights and observation statistics carry over; optimiser, step count and key start afresh.
        state = state._replace(params=warm_state.params, normalizer_params=warm_state.normalizer_params)
    start_iteration = int(state.iteration)
    if resuming and previous is not None:
        # config.json keeps what started the run; each resumption adds what carried it on.
        carried_on = {"from_iteration": start_iteration, **{key: record[key] for key in PROVENANCE}}
        record = {**record, **{key: previous[key] for key in PROVENANCE if key in previous},
                  "resumed": previous.get("resumed", []) + [carried_on]}
    # The best checkpoint is the best of the last stage: a flat warm-up earns more than the map.
    log = MetricsLog(run_dir, keep_through_iteration=start_iteration,
                     best_after_iteration=warmup_end)  # a damaged log is refused here
    # Everything is checked: only now is anything written.
    checkpoints.mkdir(parents=True, exist_ok=True)
    # One writer per run: a second training, a sweep's worker or an evaluation of this run is refused.
    lock = rundir.hold(run_dir) if hold_lock else contextlib.nullcontext()
    with lock:
        remove_stale_temporaries(checkpoints, [LATEST, BEST, TILES])  # what a killed save left; the lock is ours
        write_model(morphology, run_dir / rundir.MODEL)
        write_text_atomically(config_path, json.dumps(record, indent=2, default=str))
        log.start()
        if resuming:
            print_fn(f"resuming from iteration {start_iteration} ({int(state.env_steps):,} env steps)")
        elif resume:
            print_fn("nothing to resume: starting a new run")
        if "init_from" in record and not resuming:
            start = record["init_from"]
            print_fn(f"starting from {start['run']} ({start['checkpoint']} checkpoint, "
                     f"{start['env_steps']:,} env steps of recipe {start['recipe_hash']})")
        warmup_steps = config.stage_ppo(warming_up=True).env_steps_per_iteration
        stages = (f", the first {warmup_end} on {config.warmup.terrain}" if warmup_end else "")
        if warmup_end and warmup_steps != config.ppo.env_steps_per_iteration:
            stages += f" with {warmup_steps:,} env steps each"
        print_fn(f"training {morphology.describe()}, preset {config.preset}, recipe {record['recipe_hash']}, "
                 f"backend {env.backend}: {config.iterations} iterations × {config.ppo.env_steps_per_iteration:,} "
                 f"env steps{stages} ({config.num_timesteps:,} in all)")
        print_fn(json.dumps(record["train"], default=str))

        def enter_terrain(state):
            """The learner on the run's own terrain, and the state with its scan opened (`open_scan`)."""
            terrain_env = stage_env(warming_up=False)
            scale = dict(terrain_env.config.observation_scales)["heights"]
            print_fn(f"iteration {warmup_end}: warm-up on {config.warmup.terrain} done; training on {config.terrain}")
            slices = terrain_env.observation_slices
            return (Learner(wrap_for_training(terrain_env), config.ppo),
                    open_scan(state, slices["heights"], scale * config.warmup.scan_spread_m,
                              slices.get(CRITIC + "heights")))

        if warmup_end and start_iteration >= warmup_end:
            if start_iteration == warmup_end:
                learner, state = enter_terrain(state)
            else:
                learner = Learner(wrap_for_training(stage_env(warming_up=False)), config.ppo)

        env_key = jax.random.fold_in(state.key, start_iteration)
        tiles = None
        if resuming and learner.env.env.curriculum and not (warmup_end and start_iteration == warmup_end):
            tiles = _saved_tiles(checkpoints / TILES, learner, start_iteration, print_fn)
        env_state = learner.reset_envs(env_key, tiles)
        session_start, session_steps = time.perf_counter(), 0
        for iteration in range(start_iteration + 1, config.iterations + 1):
            if warmup_end and iteration == warmup_end + 1 and start_iteration < warmup_end:
                learner, state = enter_terrain(state)
                env_state = learner.reset_envs(jax.random.fold_in(state.key, warmup_end))
            tick = time.perf_counter()
            state, env_state, summary = learner.iteration(state, env_state)
            summary = {k: float(v) for k, v in jax.device_get(summary).items()}
            elapsed = time.perf_counter() - tick
            log.wall_s += elapsed
            iteration_steps = learner.config.env_steps_per_iteration  # the warm-up's robots may be fewer
            session_steps += iteration_steps
            rate = iteration_steps / elapsed
            if summary["episodes_ended"] == 0:
                summary["episode_reward"] = summary["episode_length"] = float("nan")
            row = {"iteration": iteration, "env_steps": int(state.env_steps), "wall_s": round(log.wall_s, 3),
                   "env_steps_per_s": round(rate, 1), **summary}
            log.append(row)
            if iteration % config.checkpoint_every == 0 or iteration in (config.iterations, warmup_end):
                checkpoint.save(checkpoints / LATEST, state)
                checkpoint.save(checkpoints / TILES, learner.robot_tiles(env_state, iteration))
            if iteration > warmup_end and np.isfinite(row["episode_reward"]) and row["episode_reward"] > log.best_reward:
                log.best_reward = row["episode_reward"]
                checkpoint.save(checkpoints / BEST, state)
            mean_rate = session_steps / (time.perf_counter() - session_start)
            eta = (config.num_timesteps - int(state.env_steps)) / mean_rate
            # No episode ended in this iteration: there is no episode reward to show (NaN in metrics.csv).
            reward = f"{row['episode_reward']:8.3f}" if np.isfinite(row["episode_reward"]) else f"{'—':>8}"
            print_fn(f"iter {iteration:>5}/{config.iterations}  steps {row['env_steps'] / 1e6:7.2f}M  "
                     f"reward {reward}  tracking {row['tracking_lin_vel']:.3f}  "
                     f"level {row['terrain_level']:5.2f}  {rate:8,.0f} steps/s  ETA {_format_duration(eta)}")
        if not (checkpoints / BEST).exists():
            checkpoint.save(checkpoints / BEST, state)
        log.tensorboard.close()
        return run_dir
