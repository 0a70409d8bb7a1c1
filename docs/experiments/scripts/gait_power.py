"""Where a gait's mechanical power comes from: per joint type, how fast the joints move, how hard
they push, how much work they do and undo, and how much the policy's targets jitter.

Usage: python docs/experiments/scripts/gait_power.py RUN_DIR [RUN_DIR ...] [--terrain flat] [--runs 10]

On the evaluation protocol's rollout (deterministic policy, its commands and spawn), over the runs
that stood: the CoT and each joint type's share of it (as `cot_by_joint.py`); the negative work
as a share of the positive (a joint that brakes what it just drove shows a high share); the RMS
joint speed and actuator force; and the RMS change of the joint target per control step in rad,
the action's jitter after the action range has scaled it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, run  # noqa: E402
from morphbench import robot_names as names
from morphbench.evaluate.cot import STANDARD_GRAVITY

JOINT_TYPES = (*names.REVOLUTE_JOINT_SUFFIXES, names.SLIDE_JOINT_SUFFIX)


def gait_power(run_dir: str, record, terrain: str, runs: int, duration_s: float = 20.0, seed: int = 0) -> dict:
    from morphbench.evaluate import protocol
    from morphbench.train.policy import load_policy

    policy = load_policy(run_dir, "latest")
    actions = []

    def recording_policy(obs):
        action = policy(obs)
        actions.append(np.clip(np.asarray(action), -1.0, 1.0))
        return action

    data = protocol.rollout(recording_policy, record.body, terrain, runs, duration_s, seed, protocol.run_task(record))
    layout = data["env"].layout
    stood = ~data["fell"].any(axis=0)
    force = data["force"][:, stood]
    qvel = data["qvel"][..., layout.joint_qvel_adr][:, stood]
    power = force * qvel
    target = np.stack(actions)[:, stood] * np.asarray(layout.action_scale)  # rad (m for slides) about home
    jitter = np.diff(target, axis=0)
    speed = np.hypot(data["qvel"][..., 0], data["qvel"][..., 1])[:, stood]
    denominator = layout.total_mass_kg * STANDARD_GRAVITY * speed.mean(0)  # per run
    joints = names.actuated_joint_names(record.body.has_slide)
    row = {"stood": int(stood.sum()), "runs": runs, "speed_mps": float(speed.mean())}
    for suffix in JOINT_TYPES:
        columns = [i for i, n in enumerate(joints) if n.endswith(f"_{suffix}")]
        if not columns:
            continue
        p = power[..., columns]
        row[suffix] = {
            "cot": float(np.mean(np.maximum(p, 0).sum(-1).mean(0) / denominator)),
            "negative_over_positive": float(np.minimum(p, 0).sum() / -np.maximum(p, 0).sum()),
            "rms_speed": float(np.sqrt(np.mean(qvel[..., columns] ** 2))),
            "rms_force": float(np.sqrt(np.mean(force[..., columns] ** 2))),
            "rms_target_step": float(np.sqrt(np.mean(jitter[..., columns] ** 2))),
        }
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--terrain", default="flat")
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    records, checked = checked_runs(args.run_dirs, args.terrain, args.runs)
    print(f"Gait power on {args.terrain} ({checked.runs} protocol runs of 20 s, seed 0; runs that fell left out)")
    print("| run | stood | speed | joint | CoT share | negative / positive work | RMS joint speed | RMS force | RMS target step |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        row = gait_power(run_dir, record, args.terrain, checked.runs)
        total = sum(row[s]["cot"] for s in JOINT_TYPES if s in row)
        for suffix in JOINT_TYPES:
            if suffix in row:
                j = row[suffix]
                print(f"| {run_dir} | {row['stood']} of {row['runs']} | {row['speed_mps']:.2f} m/s | {suffix} | "
                      f"{j['cot']:.3f} of {total:.3f} | {j['negative_over_positive']:.2f} | {j['rms_speed']:.2f} | "
                      f"{j['rms_force']:.1f} | {j['rms_target_step']:.4f} |", flush=True)


if __name__ == "__main__":
    run(main)
