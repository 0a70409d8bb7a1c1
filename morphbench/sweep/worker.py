"""One run of a sweep, start to finish: train (resuming), evaluate, climb the ladder, then write DONE.

    RUN_DIR/run.json    what this run is (body, seed, recipe, protocol), written by the sweep
    RUN_DIR/DONE        written last, atomically: the run is complete and will not be redone
    RUN_DIR/FAILED      the error of the last attempt (removed when the run is tried again)
    RUN_DIR/log.txt     everything the run printed

A run that is done but has lost an evaluation file (`missing_outputs`) is taken up again: only
what is missing is redone, and training only if it is not complete.

Runs in its own process (`python -m morphbench.sweep.worker RUN_DIR`, or a Ray task), so a crash,
a GPU out-of-memory or a hung compile costs one run, not the sweep.
"""

from __future__ import annotations

import datetime
import functools
import json
import os
import socket
import sys
import time
import traceback
from pathlib import Path
from typing import Callable

from morphbench import rundir
from morphbench.errors import EXIT_BAD_INPUT, MorphbenchError
from morphbench.files import open_no_follow, write_text_atomically

RUN_FILE, DONE, FAILED, LOG = "run.json", "DONE", "FAILED", "log.txt"


def now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def read_marker(path: Path) -> dict | None:
    """DONE's or FAILED's record; None if absent. A damaged one reads as {"error": ...} without a
    state, so a half-written or garbled DONE never counts as done."""
    try:
        with open_no_follow(path, "r") as handle:
            record = json.loads(handle.read())
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return {"error": f"unreadable {path.name}"}
    return record if isinstance(record, dict) else {"error": f"unreadable {path.name}"}


def done_record(run_dir: Path) -> dict | None:
    """DONE's record if the run is done: a whole record that says so, never a damaged one."""
    marker = read_marker(run_dir / DONE)
    return marker if marker is not None and marker.get("state") == "done" else None


def is_done(run_dir: Path) -> bool:
    return done_record(run_dir) is not None


def read_run(run_dir: Path) -> dict:
    """run.json, or one sentence naming it when it is missing or damaged."""
    path = run_dir / RUN_FILE
    try:
        with open_no_follow(path, "r") as handle:
            record = json.loads(handle.read())
    except FileNotFoundError:
        raise MorphbenchError(f"{str(path)!r} is missing; rerun the sweep to write it.") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise MorphbenchError(f"{str(path)!r} is damaged ({type(error).__name__}); delete the run's folder to "
                              f"start it anew.") from None
    if not isinstance(record, dict) or not isinstance(record.get("evaluation"), dict):
        raise MorphbenchError(f"{str(path)!r} is damaged (no evaluation protocol); delete the run's folder to "
                              f"start it anew.")
    return record


def ladder_of(run_dir: Path, run: dict) -> tuple[int, ...]:
    """The ladder levels this run's protocol asks for, given the terrain it trained on."""
    from morphbench.evaluate.settings import ladder_levels

    terrain = "curriculum"
    if rundir.config_path(run_dir).exists():
        terrain = rundir.read_run(run_dir).record["train"].get("terrain", "flat")
    # A run.json from before the key: its sweep ran the ladder the default way.
    return ladder_levels(run["evaluation"].get("levels", "auto"), terrain)


def missing_outputs(run_dir: Path, run: dict) -> tuple[list[str], list[str]]:
    """A run's evaluation files that are absent: (the protocol's, the ladder's), paths from RUN_DIR."""
    evaluation = run_dir / rundir.EVAL
    protocol = [f"{rundir.EVAL}/{name}" for name in (rundir.COT, rundir.TRACKING, rundir.PROTOCOL)
                if not (evaluation / name).is_file()]
    ladder = ([f"{rundir.EVAL}/{name}" for name in (rundir.LADDER, rundir.LADDER_PROTOCOL)
               if not (evaluation / name).is_file()] if ladder_of(run_dir, run) else [])
    return protocol, ladder


def _trained(run_dir: Path, iterations: int) -> bool:
    """Every iteration is in metrics.csv and the last checkpoint is there: nothing to train."""
    try:
        with open_no_follow(run_dir / rundir.METRICS, "r") as handle:
            rows = sum(1 for line in handle if line.strip()) - 1
    except (FileNotFoundError, OSError, UnicodeDecodeError):
        return False
    return rows == iterations and rundir.checkpoint_path(run_dir, "latest").is_file()


def execute(run_dir: str | Path, print_fn: Callable[[str], None] = functools.partial(print, flush=True)) -> dict:
    """Run one sweep run; never raises for the run's own errors: returns the DONE or FAILED record."""
    run_dir = Path(run_dir)
    done = done_record(run_dir)
    if done is not None and not any(missing_outputs(run_dir, read_run(run_dir))):
        return done
    lock = rundir.hold(run_dir)
    started = time.perf_counter()
    try:
        log = open_no_follow(run_dir / LOG, "a")
    except BaseException:
        lock.close()
        raise

    def say(line: str) -> None:
        log.write(line + "\n")
        log.flush()
        print_fn(line)

    say(f"--- attempt started {now()} on {socket.gethostname()}, "
        f"CUDA_VISIBLE_DEVICES={os.environ.get('CUDA_VISIBLE_DEVICES', '(unset)')}")
    try:
        (run_dir / FAILED).unlink(missing_ok=True)
        (run_dir / DONE).unlink(missing_ok=True)  # a damaged one: this attempt writes it anew
        run = read_run(run_dir)
        # A repair (the run was done and lost evaluation files) redoes only what is missing; a run that
        # was not done (no DONE, or a damaged one) trains on and is evaluated anew, as before.
        repairing = done is not None
        from morphbench.evaluate.ladder import evaluate_ladder
        from morphbench.evaluate.protocol import evaluate
        from morphbench.morphology import Morphology
        from morphbench.terrain.generators import parse_terrains
        from morphbench.train.config import recipe_hash, resolve_config
        from morphbench.train.runner import train

        config = resolve_config(run["preset"], dict(run["settings"]))
        if recipe_hash(config) != run["recipe_hash"]:
            raise MorphbenchError(
                f"The recipe of preset {run['preset']!r} is now {recipe_hash(config)}, but this sweep started "
                f"with {run['recipe_hash']} (morphbench changed?); start a new sweep directory.")
        if repairing and _trained(run_dir, config.iterations):
            # Otherwise training resumes, which reads (and so checks) the checkpoint, even when every
            # iteration is logged.
            say(f"trained: all {config.iterations} iterations are done")
        else:
            train(Morphology.from_record(run), config, run_dir, seed=run["seed"], backend=run["backend"],
                  resume=True, print_fn=say, hold_lock=False)  # this worker holds it
        protocol = run["evaluation"]
        # A run.json from before the key: its sweep's other runs acted by the mode.
        action = protocol.get("action", "mode")
        missing, missing_ladder = missing_outputs(run_dir, run)
        if missing or not repairing:
            if missing and repairing:
                say(f"repairing: {', '.join(missing)} missing, evaluating again")
            evaluate(run_dir, parse_terrains(protocol["terrains"]), protocol["runs"], protocol["duration_s"],
                     protocol["seed"], protocol["checkpoint"], print_fn=say, action=action)
        levels = ladder_of(run_dir, run)
        if levels and (missing_ladder or not repairing):
            say(f"the difficulty ladder: levels {', '.join(map(str, levels))} of every training family")
            evaluate_ladder(run_dir, levels=levels, runs=protocol["runs"], duration_s=protocol["duration_s"],
                            seed=protocol["seed"], which=protocol["checkpoint"], action=action, print_fn=say)
        record = {"state": "done", "finished": now(), "wall_s": round(time.perf_counter() - started, 1)}
        write_text_atomically(run_dir / DONE, json.dumps(record, indent=2))
        return record
    except KeyboardInterrupt:
        say("interrupted: rerun the sweep to resume from the last checkpoint")
        raise
    except Exception as error:  # noqa: BLE001 - a run's failure is data, recorded for the report
        if isinstance(error, MorphbenchError):
            message = str(error)
        elif isinstance(error, BrokenPipeError):  # our stdout was the sweep's pipe: the sweep is gone
            message = "the sweep process running this run died; rerun the sweep to resume from the checkpoint"
        else:
            message = f"{type(error).__name__}: {error}"
        record = {"state": "failed", "finished": now(), "wall_s": round(time.perf_counter() - started, 1),
                  "error": message, "traceback": traceback.format_exc()}
        write_text_atomically(run_dir / FAILED, json.dumps(record, indent=2))
        say(f"failed: {message}")
        return record
    finally:
        log.close()
        lock.close()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        sys.stderr.write("usage: python -m morphbench.sweep.worker RUN_DIR\n")
        return EXIT_BAD_INPUT
    try:
        record = execute(argv[0])
    except MorphbenchError as error:  # the run is locked by another process: nothing to record
        print(f"not run: {error}", flush=True)
        return 1
    except KeyboardInterrupt:
        return 130
    return 0 if record["state"] == "done" else 1


if __name__ == "__main__":
    sys.exit(main())
