"""A sweep directory read back as tidy tables (one observation per row), for `morphbench.analysis`.

    runs      one row per run of the sweep: run_name, stroke_m, foot_radius_m, actuator_mass_kg, slide_force_n,
              slider_mass_kg, slide_armature_kg (the
              body's parameters, in every table), seed, state, recipe_hash, preset,
              backend (the engine it trained on), iterations, iterations_done, env_steps_done,
              num_timesteps, train_wall_s, error
    metrics   one row per (run, training iteration): run_name, stroke_m, seed + metrics.csv's columns
    cot       one row per (run, terrain, evaluation run): run_name, stroke_m, seed (training),
              eval_seed (commands), terrain, run (evaluation run), cot, mean_speed_mps, distance_m,
              fell, duration_s, policy_action (the deterministic policy's action: mean or mode)
    tracking  one row per (run, terrain, evaluation run, step): run_name, stroke_m, seed, eval_seed
              + tracking.parquet's columns (t, cmd_vx, vx, ..., base_height, desired_height)
    ladder    one row per (run, family, level, evaluation run) of the difficulty ladder: run_name,
              stroke_m, seed, eval_seed, terrain, level, difficulty, run, cot, mean_speed_mps,
              commanded_speed_mps, distance_m, fell, duration_s (empty when no run climbed it)

Runs that have not finished still contribute what they have (their training curve so far); the
`missing` list says, in words, what the tables lack.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pandas as pd

from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.files import check_regular_file, read_json_object
from morphbench.morphology import AXES
from morphbench.sweep import spec as sweep_spec
from morphbench.sweep.runner import RUNS_DIR, SWEEP_FILE, run_status, runs_of

BODY_COLUMNS = list(AXES)
"""Every table has a column per body parameter (`morphology.AXES`): stroke_m, foot_radius_m, actuator_mass_kg, slide_force_n,
slider_mass_kg, slide_armature_kg."""
RUN_COLUMNS = ["run_name", *BODY_COLUMNS, "seed", "state", "recipe_hash", "preset", "backend", "iterations",
               "iterations_done", "env_steps_done", "num_timesteps", "train_wall_s", "error"]


@dataclasses.dataclass(frozen=True)
class SweepResults:
    directory: Path
    spec: sweep_spec.SweepSpec
    runs: pd.DataFrame
    metrics: pd.DataFrame
    cot: pd.DataFrame
    tracking: pd.DataFrame
    missing: tuple[str, ...]
    ladder: pd.DataFrame = dataclasses.field(default_factory=pd.DataFrame)


def load_sweep(directory: str | Path) -> SweepResults:
    directory = Path(directory)
    if not (directory / SWEEP_FILE).is_file():
        raise MorphbenchError(f"{str(directory)!r} is not a sweep directory (no {SWEEP_FILE}).")
    spec = sweep_spec.load(directory / SWEEP_FILE)
    iterations = spec.train_config().iterations
    run_rows, metrics, cot, tracking, ladder, missing = [], [], [], [], [], []
    for run in runs_of(spec, directory):
        status = run_status(run, iterations)
        config_path = rundir.config_path(run.directory)
        config = _read_json(config_path) if config_path.exists() else {}
        keys = {"run_name": run.name, **run.morphology.record(), "seed": run.seed}
        metrics_path = run.directory / rundir.METRICS
        frame = _read_metrics(metrics_path) if metrics_path.exists() and status["iterations_done"] else None
        if frame is not None:
            metrics.append(frame.assign(**keys))
        run_rows.append({**keys, "state": status["state"], "recipe_hash": config.get("recipe_hash"),
                         "preset": config.get("preset"), "backend": config.get("backend"), "iterations": iterations,
                         "iterations_done": status["iterations_done"],
                         "env_steps_done": int(frame["env_steps"].iloc[-1]) if frame is not None else 0,
                         "num_timesteps": config.get("num_timesteps"),
                         "train_wall_s": float(frame["wall_s"].iloc[-1]) if frame is not None else 0.0,
                         "error": status["error"]})
        eval_dir = run.directory / rundir.EVAL
        # protocol.json is written last (`evaluate.protocol.evaluate`): without it there is no evaluation.
        protocol = (_read_json(eval_dir / rundir.PROTOCOL)
                    if status["state"] == "done" and (eval_dir / rundir.PROTOCOL).exists() else None)
        other = _other_protocol(protocol, spec.evaluation) if protocol is not None else None
        if status["state"] == "done" and protocol is not None and other:
            missing.append(f"{run.name} was evaluated under another protocol than the sweep's ({other}; "
                           f"{eval_dir / rundir.PROTOCOL}); it is left out of the tables")
        elif status["state"] == "done" and protocol is not None:
            # cot.csv's seed is the command seed; here `seed` is the training seed.
            # An evaluation from before protocol.json named the policy's action acted by the mode.
            rows = _read_cot(eval_dir / rundir.COT, protocol).rename(columns={"seed": "eval_seed"}).assign(
                **keys, policy_action=protocol.get("action", "mode"))
            cot.append(rows)
            tracking.append(_read_table(eval_dir / rundir.TRACKING, pd.read_parquet).assign(
                **keys, eval_seed=protocol.get("seed")))
            if (eval_dir / rundir.LADDER_PROTOCOL).exists():
                ladder_protocol = _read_json(eval_dir / rundir.LADDER_PROTOCOL)
                ladder.append(_read_ladder(eval_dir / rundir.LADDER, ladder_protocol).rename(
                    columns={"seed": "eval_seed"}).assign(**keys))
        elif status["state"] == "done":
            missing.append(f"{run.name} is done but has no evaluation ({eval_dir / rundir.PROTOCOL} is missing); "
                           f"`morphbench sweep --out {directory}` evaluates it")
        else:
            detail = f": {status['error']}" if status["error"] else ""
            missing.append(f"{run.name} is {status['state']} ({status['iterations_done']}/{iterations} iterations)"
                           f"{detail}; it has no evaluation yet")
    extra = sorted(p.name for p in (directory / RUNS_DIR).glob("*") if p.is_dir()
                   and p.name not in {r["run_name"] for r in run_rows})
    if extra:
        missing.append(f"run directories not in {SWEEP_FILE} were ignored: {', '.join(extra)}")
    return SweepResults(
        directory=directory, spec=spec, runs=pd.DataFrame(run_rows, columns=RUN_COLUMNS),
        metrics=pd.concat(metrics, ignore_index=True) if metrics else pd.DataFrame(),
        cot=pd.concat(cot, ignore_index=True) if cot else pd.DataFrame(),
        tracking=pd.concat(tracking, ignore_index=True) if tracking else pd.DataFrame(),
        missing=tuple(missing),
        ladder=pd.concat(ladder, ignore_index=True) if ladder else pd.DataFrame(),
    )


def _other_protocol(protocol: dict, sweep_protocol) -> str:
    """How a run's protocol.json differs from the sweep's protocol ('' when it does not): a
    Table II row must come from the protocol its header states."""
    from morphbench.terrain.generators import parse_terrains

    try:
        expected = {"terrains": list(parse_terrains(sweep_protocol.terrains)), "runs": sweep_protocol.runs,
                    "duration_s": float(sweep_protocol.duration_s), "seed": sweep_protocol.seed,
                    "checkpoint": sweep_protocol.checkpoint}
        # A key an older morphbench did not write is not a difference.
        differences = [f"{key} {protocol[key]!r}, the sweep's {value!r}" for key, value in expected.items()
                       if key in protocol and (float(protocol[key]) if key == "duration_s" else protocol[key]) != value]
    except (TypeError, ValueError):
        return "unreadable settings"
    return "; ".join(differences)


def _damaged(path: Path, detail: str) -> MorphbenchError:
    return MorphbenchError(f"{str(path)!r} is damaged ({detail}); rerun the sweep or `morphbench evaluate` "
                           f"for that run to write it anew.")


def _read_table(path: Path, reader) -> pd.DataFrame:
    check_regular_file(path)  # a FIFO would block the reader forever
    try:
        return reader(path)
    except FileNotFoundError:
        raise MorphbenchError(f"{str(path)!r} is missing; rerun the sweep to write it.") from None
    except Exception as error:  # noqa: BLE001 - pandas and pyarrow raise many kinds for a bad file
        raise _damaged(path, f"{type(error).__name__}: {str(error)[:200]}") from None


def _read_json(path: Path) -> dict:
    try:
        return read_json_object(path, "rerun the sweep or `morphbench evaluate` for that run to write it anew")
    except FileNotFoundError:
        raise MorphbenchError(f"{str(path)!r} is missing; rerun the sweep to write it.") from None


def _numeric(frame: pd.DataFrame, columns: list[str], path: Path) -> pd.DataFrame:
    absent = [c for c in columns if c not in frame.columns]
    if absent:
        raise _damaged(path, f"no column {', '.join(absent)}")
    for column in columns:
        try:
            frame[column] = pd.to_numeric(frame[column])
        except (TypeError, ValueError):
            raise _damaged(path, f"column {column!r} is not numeric") from None
    return frame


def _read_metrics(path: Path) -> pd.DataFrame:
    return _numeric(_read_table(path, pd.read_csv), ["iteration", "env_steps", "wall_s"], path)


def _read_cot(path: Path, protocol: dict) -> pd.DataFrame:
    """cot.csv, checked against protocol.json: every (terrain, run) row there, numbers numeric."""
    frame = _read_table(path, pd.read_csv)
    for column in rundir.LATER_COT_COLUMNS:
        if column not in frame.columns:
            frame[column] = float("nan")
    frame = _numeric(frame, [c for c in rundir.COT_COLUMNS if c not in ("terrain", "fell")], path)
    if "terrain" not in frame.columns or "fell" not in frame.columns:
        raise _damaged(path, "no terrain or fell column")
    if not frame["fell"].isin([True, False]).all():
        raise _damaged(path, "column 'fell' is not true/false")
    frame["fell"] = frame["fell"].astype(bool)
    try:
        expected = len(protocol["terrains"]) * int(protocol["runs"])
    except (KeyError, TypeError, ValueError):
        raise _damaged(path.parent / rundir.PROTOCOL, "no terrains or runs") from None
    if len(frame) != expected or frame.duplicated(["terrain", "run"]).any():
        raise _damaged(path, f"{len(frame)} rows, the protocol's {len(protocol['terrains'])} terrains × "
                             f"{protocol['runs']} runs make {expected}")
    return frame


def _read_ladder(path: Path, protocol: dict) -> pd.DataFrame:
    """ladder.csv, checked against ladder.json: one row per (family, level, run) it names."""
    frame = _numeric(_read_table(path, pd.read_csv),
                     [c for c in rundir.LADDER_COLUMNS if c not in ("terrain", "fell")], path)
    if "terrain" not in frame.columns or "fell" not in frame.columns or not frame["fell"].isin([True, False]).all():
        raise _damaged(path, "no terrain column, or 'fell' is not true/false")
    frame["fell"] = frame["fell"].astype(bool)
    try:
        expected = len(protocol["terrains"]) * len(protocol["levels"]) * int(protocol["runs"])
    except (KeyError, TypeError, ValueError):
        raise _damaged(path.parent / rundir.LADDER_PROTOCOL, "no terrains, levels or runs") from None
    if len(frame) != expected or frame.duplicated(["terrain", "level", "run"]).any():
        raise _damaged(path, f"{len(frame)} rows where its {rundir.LADDER_PROTOCOL} makes {expected}")
    return frame


def check_recipes(results: SweepResults, allow_mixed: bool = False) -> list[str]:
    """The recipe hashes of the runs; more than one is refused unless allowed (then returned to report)."""
    hashes = sorted(h for h in results.runs["recipe_hash"].dropna().unique())
    if len(hashes) > 1 and not allow_mixed:
        by_hash = {h: list(results.runs.loc[results.runs["recipe_hash"] == h, "run_name"]) for h in hashes}
        listing = "; ".join(f"{h}: {', '.join(names)}" for h, names in by_hash.items())
        raise MorphbenchError(f"The runs were trained with different recipes ({listing}), so their CoT is not "
                              f"comparable; pass --allow-mixed-recipes to report them anyway.")
    return hashes
