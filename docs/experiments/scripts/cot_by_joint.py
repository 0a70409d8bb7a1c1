"""Where a policy's Cost of Transport goes: the CoT split by joint type (hip ab/adduction, hip
flexion, knee, slide), on the evaluation protocol's rollout.

Usage: python docs/experiments/scripts/cot_by_joint.py RUN_DIR [RUN_DIR ...] [--terrain flat] [--runs 5]

Each joint type's share is its positive mechanical power, Σ max(τ·q̇, 0) over its four joints,
divided by M g v̄ exactly as the CoT (`evaluate/cot.py`), over the runs that stood (a run that fell
is left out); the shares add up to the CoT that `morphbench evaluate` reports for those runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, run  # noqa: E402
from morphbench import robot_names as names
from morphbench import rundir
from morphbench.evaluate.cot import STANDARD_GRAVITY

JOINT_TYPES = (*names.REVOLUTE_JOINT_SUFFIXES, names.SLIDE_JOINT_SUFFIX)


def cot_by_joint(run_dir: str, record: rundir.RunRecord, terrain: str, runs: int, duration_s: float = 20.0, seed: int = 0) -> dict:
    from morphbench.evaluate import protocol
    from morphbench.train.policy import load_policy

    body = record.body
    data = protocol.rollout(load_policy(run_dir, "latest"), body, terrain, runs, duration_s, seed,
                            protocol.run_task(record))
    layout = data["env"].layout
    stood = ~data["fell"].any(axis=0)
    power = np.maximum(data["force"] * data["qvel"][..., layout.joint_qvel_adr], 0.0)[:, stood]  # [T, runs, joints]
    speed = np.hypot(data["qvel"][..., 0], data["qvel"][..., 1])[:, stood]
    joints = names.actuated_joint_names(body.has_slide)
    # Per run, as the CoT is (mean power over mean speed), then the mean over runs.
    per_run = {suffix: power[..., [i for i, n in enumerate(joints) if n.endswith(f"_{suffix}")]].sum(-1).mean(0)
               / (layout.total_mass_kg * STANDARD_GRAVITY * speed.mean(0)) for suffix in JOINT_TYPES}
    return {"stood": int(stood.sum()), "runs": runs, "speed_mps": float(speed.mean()) if stood.any() else np.nan,
            **{suffix: float(np.mean(value)) if stood.any() else np.nan for suffix, value in per_run.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--terrain", default="flat")
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    records, checked = checked_runs(args.run_dirs, args.terrain, args.runs)
    runs = checked.runs
    print(f"CoT by joint type on {args.terrain} ({runs} protocol runs of 20 s, seed 0; runs that fell left out)")
    print("| run | runs that stood | mean speed | CoT | hip ab/adduction (hx) | hip flexion (hy) | knee (kn) | slide (ext) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        row = cot_by_joint(run_dir, record, args.terrain, runs)
        total = sum(row[s] for s in JOINT_TYPES if s != names.SLIDE_JOINT_SUFFIX or not np.isnan(row[s]))
        cells = [f"{row[s]:.3f} ({row[s] / total:.0%})" if row[s] > 0 else "–" for s in JOINT_TYPES]
        print(f"| {run_dir} | {row['stood']} of {row['runs']} | {row['speed_mps']:.2f} m/s | {total:.3f} | "
              + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    run(main)
