"""`morphbench sweep`: every (body, seed) of a sweep trained and evaluated, resumably.

    DIR/sweep.toml            what was asked, every default spelled out; a sweep may grow by seeds or
                              bodies, any other change is refused
    DIR/status.csv            one row per run: state, progress, wall time, error (rewritten as runs change)
    DIR/runs/<body>-s<seed>/    one run directory each (`spec.run_name`: 0.15-s0, 0.15-foot0.05-s0;
                                see `morphbench.sweep.worker`)

Rerunning the same command skips finished runs (DONE) whose evaluation files are all there, redoes
what a finished run has lost (`worker.missing_outputs`), resumes interrupted ones from their last
checkpoint and retries failed ones. Every file is written atomically, so a kill at any moment
loses at most the iterations since a run's last checkpoint.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime
import functools
import json
import math
import time
from pathlib import Path
from typing import Callable

from morphbench.errors import MorphbenchError
from morphbench.files import (existing_output_folder, lock_exclusively, open_no_follow, write_atomically,
                              write_text_atomically)
from morphbench.morphology import Morphology
from morphbench.sweep import spec as sweep_spec
from morphbench.sweep.spec import SweepSpec, run_name
from morphbench.sweep.worker import FAILED, RUN_FILE, done_record, missing_outputs, read_marker, read_run

SWEEP_FILE, STATUS_FILE, RUNS_DIR, SWEEP_LOCK = "sweep.toml", "status.csv", "runs", ".sweep.lock"
STATUS_COLUMNS = ["run", "stroke_m", "seed", "state", "iterations_done", "iterations", "wall_s", "error", "updated_utc"]
EXECUTORS = ("local", "ray")
STATUS_REFRESH_S = 30.0
"""While runs run, status.csv is rewritten at least this often: its `updated_utc` is a heartbeat,
so a "running" row much older than this belongs to a sweep that was killed."""


@dataclasses.dataclass(frozen=True)
class Run:
    name: str
    morphology: Morphology
    seed: int
    directory: Path

    @property
    def stroke_m(self) -> float:
        return self.morphology.stroke_m


def runs_of(spec: SweepSpec, out_dir: Path) -> list[Run]:
    return [Run(run_name(body, seed), body, seed, out_dir / RUNS_DIR / run_name(body, seed))
            for body, seed in spec.runs()]


def lock_sweep(out_dir: Path):
    """One sweep process per directory: a second one would train the same runs twice."""
    out_dir.mkdir(parents=True, exist_ok=True)
    return lock_exclusively(out_dir / SWEEP_LOCK, f"Another morphbench sweep is running in {str(out_dir)!r}.")


def check_folder(spec: SweepSpec, out_dir: Path) -> None:
    """Reading only: DIR is new, empty, or holds this very sweep; anything else is refused."""
    if not existing_output_folder(out_dir, "sweep"):
        return
    existing = out_dir / SWEEP_FILE
    if existing.exists() or existing.is_symlink():
        old = sweep_spec.load(existing)
        changes = sweep_spec.differences(old, spec)
        if changes and not sweep_spec.grows(old, spec):
            raise MorphbenchError(
                f"{str(out_dir)!r} holds a different sweep ({'; '.join(changes)}). Rerun it as it was "
                f"(`morphbench sweep --out {out_dir}` resumes it), add seeds or body values to it, or choose "
                f"another --out.")
        return
    # A sweep killed before it wrote sweep.toml leaves at most its lock and an empty runs/.
    others = sorted(p.name for p in out_dir.iterdir() if p.name not in (SWEEP_LOCK, RUNS_DIR, STATUS_FILE))
    if others or any((out_dir / RUNS_DIR).glob("*")):
        raise MorphbenchError(f"{str(out_dir)!r} is a folder with other files and not a morphbench sweep "
                              f"(no {SWEEP_FILE}); choose a new or empty folder.")


def prepare(spec: SweepSpec, out_dir: Path) -> list[Run]:
    """Write sweep.toml and each run.json, or check that DIR holds this very sweep."""
    from morphbench.train.config import recipe_hash

    out_dir.mkdir(parents=True, exist_ok=True)
    check_folder(spec, out_dir)
    existing = out_dir / SWEEP_FILE
    config = spec.train_config()
    header = (f"morphbench sweep: {len(spec.runs())} runs, preset {spec.preset}, recipe {recipe_hash(config)}, "
              f"{config.num_timesteps:,} env steps per run")
    # A grown sweep (more seeds or bodies, `sweep_spec.grows`) records what it now holds.
    if not existing.exists() or sweep_spec.differences(sweep_spec.load(existing), spec):
        write_text_atomically(existing, sweep_spec.to_toml(spec, header))
    runs = runs_of(spec, out_dir)
    for run in runs:
        run.directory.mkdir(parents=True, exist_ok=True)
        record = {"name": run.name, "stroke_m": run.stroke_m, "morphology": run.morphology.record(), "seed": run.seed,
                  "preset": spec.preset,
                  "settings": [list(kv) for kv in spec.settings], "backend": spec.backend,
                  "recipe_hash": recipe_hash(config), "iterations": config.iterations,
                  "evaluation": dataclasses.asdict(spec.evaluation)}
        path = run.directory / RUN_FILE
        if not path.exists():
            write_text_atomically(path, json.dumps(record, indent=2))
    return runs


def _iterations_done(run_dir: Path) -> int:
    path = run_dir / "metrics.csv"
    try:
        with open_no_follow(path, "r") as handle:
            return max(sum(1 for line in handle if line.strip()) - 1, 0)
    except FileNotFoundError:
        return 0
    except (OSError, UnicodeDecodeError) as error:
        raise MorphbenchError(f"Cannot read {str(path)!r} ({error}).") from None


def run_status(run: Run, iterations: int, running: set[str] = frozenset()) -> dict:
    done, failed = done_record(run.directory), read_marker(run.directory / FAILED)
    progress = _iterations_done(run.directory)
    if done is not None:
        state, marker = "done", done
    elif run.name in running:
        state, marker = "running", {}
    elif failed is not None:
        state, marker = "failed", failed
    else:
        state, marker = ("interrupted" if progress else "pending"), {}
    return {"run": run.name, "stroke_m": run.stroke_m, "seed": run.seed, "state": state,
            "iterations_done": progress, "iterations": iterations, "wall_s": marker.get("wall_s", ""),
            "error": marker.get("error", "")}


def write_status(out_dir: Path, rows: list[dict]) -> None:
    updated = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as handle:
            writer = csv.DictWriter(handle, STATUS_COLUMNS)
            writer.writeheader()
            writer.writerows({**row, "updated_utc": updated} for row in rows)

    write_atomically(out_dir / STATUS_FILE, write)


def format_status(rows: list[dict]) -> str:
    lines = [f"{'run':<10} {'state':<12} {'iterations':>11} {'wall':>8}  error"]
    for row in rows:
        wall = f"{float(row['wall_s']) / 60:.1f} min" if row["wall_s"] != "" else ""
        lines.append(f"{row['run']:<10} {row['state']:<12} {row['iterations_done']:>5}/{row['iterations']:<5} "
                     f"{wall:>8}  {row['error'][:100]}")
    return "\n".join(lines)


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    minutes = int(round(seconds / 60))
    return f"{minutes // 60}h{minutes % 60:02d}m" if minutes >= 60 else f"{minutes} min"


class Progress:
    """Where every run of the sweep stands: kept in status.csv and told to the user as runs start and end."""

    def __init__(self, runs: list[Run], iterations: int, out_dir: Path, todo: int, print_fn: Callable[[str], None]):
        self.runs, self.iterations, self.out_dir, self.todo, self.print_fn = runs, iterations, out_dir, todo, print_fn
        self.running: set[str] = set()
        self.finished = 0
        self.started = time.perf_counter()
        self.last_write = time.monotonic()

    def write(self) -> list[dict]:
        rows = [run_status(run, self.iterations, self.running) for run in self.runs]
        write_status(self.out_dir, rows)
        self.last_write = time.monotonic()
        return rows

    def on_start(self, run: Run) -> None:
        self.running.add(run.name)
        self.write()
        self.print_fn(f"starting {run.name} ({run.morphology.describe()}, seed {run.seed})")

    def on_finish(self, run: Run) -> None:
        self.running.discard(run.name)
        self.finished += 1
        rows = self.write()
        row = next(r for r in rows if r["run"] == run.name)
        done, failed = (sum(r["state"] == s for r in rows) for s in ("done", "failed"))
        # Elapsed time per finished run already folds in how many ran side by side.
        eta = (time.perf_counter() - self.started) / self.finished * (self.todo - self.finished)
        detail = f": {row['error']}" if row["state"] == "failed" else ""
        self.print_fn(f"{run.name} {row['state']}{detail}  [sweep: {done}/{len(rows)} done, {failed} failed, "
                      f"ETA {_duration(eta)}]")

    def on_tick(self) -> None:
        """Called often by the executors: keeps status.csv's progress current during long runs."""
        if time.monotonic() - self.last_write > STATUS_REFRESH_S:
            self.write()

    def stopped(self) -> None:
        self.running.clear()  # finished or interrupted, nothing of this sweep runs any more
        self.write()


def run_sweep(spec: SweepSpec, out_dir: str | Path, jobs: int | None = None, executor: str = "local",
              print_fn: Callable[[str], None] = functools.partial(print, flush=True)) -> list[dict]:
    """Run every unfinished run of the sweep; returns the final status rows."""
    if executor not in EXECUTORS:
        raise MorphbenchError(f"Unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}.")
    if jobs is not None and jobs < 1:
        raise MorphbenchError("--jobs must be at least 1.")
    if executor == "ray":
        from morphbench.sweep.ray_executor import check_ray

        check_ray()  # before the folder or its lock exist: a refusal writes nothing
    sweep_spec.check(spec)
    out_dir = Path(out_dir)
    check_folder(spec, out_dir)  # before the lock: a refusal leaves the folder as it was
    lock = lock_sweep(out_dir)
    try:
        runs = prepare(spec, out_dir)
        iterations = spec.train_config().iterations
        rows = [run_status(run, iterations) for run in runs]
        lost = {run.name: sum(missing_outputs(run.directory, read_run(run.directory)), [])
                for run, row in zip(runs, rows) if row["state"] == "done"}
        todo = [run for run, row in zip(runs, rows) if row["state"] != "done" or lost[run.name]]
        bodies = len(spec.bodies())
        print_fn(f"sweep {out_dir}: {len(runs)} runs ({bodies} {'bodies' if bodies > 1 else 'body'} × "
                 f"{len(spec.seeds)} seed{'s' if len(spec.seeds) > 1 else ''}), "
                 f"{len(runs) - len(todo)} already done, {len(todo)} to run, executor {executor}")
        for run, row in zip(runs, rows):
            if row["state"] == "done":
                print_fn(f"repairing {run.name}: {', '.join(lost[run.name])} missing" if lost[run.name]
                         else f"skipping {run.name}: done")
        progress = Progress(runs, iterations, out_dir, len(todo), print_fn)
        progress.write()
        if todo:
            if executor == "ray":
                from morphbench.sweep.ray_executor import run_all
            else:
                from morphbench.sweep.local import run_all
            try:
                run_all(todo, jobs, progress, print_fn)
            finally:
                progress.stopped()
        rows = progress.write()
        print_fn(format_status(rows))
        return rows
    finally:
        lock.close()
