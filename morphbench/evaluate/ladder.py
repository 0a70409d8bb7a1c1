"""The difficulty ladder: the paper's protocol on each training family at chosen levels.

Table II answers at one difficulty, the hardest; a body's advantage may start, or end, below it.
The ladder runs the same protocol (the 5 × 5 tiling on the evaluation grid, the centre spawn, the
commands of the seed, no noise or pushes, the deterministic policy) on each training family at
each of `levels`, and writes RUN_DIR/eval/ladder.csv: one row per (family, level, run), with the
commanded speed beside the measured one, so that "crossed" (few falls, most of the commanded
speed) can be judged without the time series.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.evaluate.parts import FinishedParts, evaluation_key
from morphbench.evaluate.protocol import rollout, run_task, tables
from morphbench.evaluate.settings import LADDER_LEVELS, Protocol
from morphbench.files import existing_output_folder, remove_stale_temporaries, write_atomically
from morphbench.terrain import generators
from morphbench.train.policy import load_policy

def difficulty(kind: str, level: int) -> float:
    """The number a reader knows a level by: slope [rad], step height [m] or obstacle height [m]
    (labelled in `morphbench.analysis.ladder.DIFFICULTY_LABELS`)."""
    params = generators.level_params(kind, level)
    for name in ("slope_rad", "step_height_m", "max_height_m"):
        if hasattr(params, name):
            return float(getattr(params, name))
    raise MorphbenchError(f"{kind!r} has no difficulty ladder.")


def evaluate_ladder(run: rundir.RunLike, kinds: tuple[str, ...] = generators.TRAINING_KINDS,
                    levels: tuple[int, ...] = LADDER_LEVELS, runs: int = Protocol.runs,
                    duration_s: float = Protocol.duration_s, seed: int = Protocol.seed,
                    which: str = Protocol.checkpoint, action: str = Protocol.action,
                    print_fn: Callable[[str], None] = functools.partial(print, flush=True),
                    adapt_policy: Callable[[Callable], Callable] | None = None) -> Path:
    """Run the ladder; writes RUN_DIR/eval/ladder.csv and eval/ladder.json (what was run).
    adapt_policy wraps the loaded policy, as in `protocol.evaluate` (docs/experiments/scripts/blind_scan.py)."""
    unknown = [kind for kind in kinds if kind not in generators.TRAINING_KINDS]
    if unknown or not kinds:
        raise MorphbenchError(f"The ladder climbs the training families ({', '.join(generators.TRAINING_KINDS)}), "
                              f"not {', '.join(unknown) or 'nothing'}.")
    run = rundir.read_run(run)
    existing_output_folder(run.directory / rundir.EVAL, "evaluation")  # before the rollouts, not after
    checked = Protocol(",".join(kinds), runs, duration_s, seed, which, action).checked()
    policy = load_policy(run, which, action)
    if adapt_policy is not None:
        policy = adapt_policy(policy)
    morphology, task = run.body, run_task(run)
    out = run.directory / rundir.EVAL
    parts = FinishedParts(out, "ladder", None if adapt_policy is not None else evaluation_key(run, which, task, {
        "runs": checked.runs, "duration_s": checked.duration_s, "seed": checked.seed, "action": action}))
    frames = []
    for number, (kind, level) in enumerate([(k, lv) for k in kinds for lv in levels], 1):
        finished = parts.get(f"{kind}-L{level}")
        if finished:
            frame = finished["rows"]
        else:
            frame = _ladder_rows(policy, morphology, task, kind, level, checked)
            parts.put(f"{kind}-L{level}", {"rows": frame})
        frames.append(frame)
        ratio = frame["mean_speed_mps"].sum() / frame["commanded_speed_mps"].sum()
        print_fn(f"[{number}/{len(kinds) * len(levels)}] {kind:<17} level {level:>2} ({difficulty(kind, level):.3f})  "
                 f"speed {ratio:4.0%} of commanded  fell {int(frame['fell'].sum())}/{checked.runs}"
                 + ("  (kept from an interrupted evaluation)" if finished else ""))
    out.mkdir(exist_ok=True)
    # ladder.json is the ladder's commit, as protocol.json is the protocol's (`protocol.evaluate`).
    (out / rundir.LADDER_PROTOCOL).unlink(missing_ok=True)
    remove_stale_temporaries(out, [rundir.LADDER, rundir.LADDER_PROTOCOL])
    ladder = pd.concat(frames, ignore_index=True)
    write_atomically(out / rundir.LADDER, lambda tmp: ladder.to_csv(tmp, index=False))
    write_atomically(out / rundir.LADDER_PROTOCOL, lambda tmp: tmp.write_text(json.dumps(
        {"terrains": list(kinds), "levels": list(levels), "runs": checked.runs, "duration_s": checked.duration_s,
         "seed": checked.seed, "checkpoint": which, "action": action}, indent=2)))
    parts.clear()
    print_fn(f"wrote {out / rundir.LADDER}")
    return out / rundir.LADDER


def _ladder_rows(policy: Callable, morphology, task: tuple, kind: str, level: int, checked: Protocol) -> pd.DataFrame:
    """One family at one level: the protocol's rows, with the level, its difficulty and the commanded speed."""
    data = rollout(policy, morphology, kind, checked.runs, checked.duration_s, checked.seed, task, level)
    rows, _ = tables(data, kind, checked.seed, morphology.stroke_m)
    frame = pd.DataFrame(rows)
    frame["level"], frame["difficulty"] = level, difficulty(kind, level)
    commanded = np.linalg.norm(data["command"][..., :2], axis=-1)  # [T, runs]
    frame["commanded_speed_mps"] = [float(commanded[:int(round(d / data["dt"])), r].mean())
                                    for r, d in enumerate(frame["duration_s"])]
    return frame[rundir.LADDER_COLUMNS]

