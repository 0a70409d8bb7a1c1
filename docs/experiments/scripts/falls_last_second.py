"""The last second before each fall, 0.1 s apart: the base's height, roll and pitch, each foot's
height above the ground under it, and the largest actuator force against its limit.

    python docs/experiments/scripts/falls_last_second.py RUN_DIR [--terrain stairs_up] [--level 1] [--runs 10]

The protocol's rollout (`protocol.rollout`, the ladder's tiling of that level; level 0 is the
paper's evaluation difficulty). Also prints the base's mean height above the ground (the task's
`base_height_m`, against the mean ground under the scan) over every step before the falls.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import run as run_main  # noqa: E402
from morphbench import rundir  # noqa: E402
from morphbench.errors import MorphbenchError  # noqa: E402
from morphbench.terrain import generators  # noqa: E402

SAMPLE_S = 0.1
WINDOW_S = 1.0


def roll_pitch_deg(quat: np.ndarray) -> tuple[float, float]:
    w, x, y, z = quat
    roll = np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
    pitch = np.degrees(np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)))
    return float(roll), float(pitch)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run")
    parser.add_argument("--terrain", default="stairs_up")
    parser.add_argument("--level", type=int, default=1)
    parser.add_argument("--runs", type=int, default=10)
    args = parser.parse_args()
    generators.check_kind(args.terrain)
    if args.level != 0:
        generators.check_level(args.level)
    if args.runs < 1:
        raise MorphbenchError("--runs must be at least 1.")
    run = rundir.read_run(args.run)
    import jax.numpy as jnp

    from morphbench.evaluate.protocol import rollout, run_task
    from morphbench.terrain.scan import HeightFieldArrays, terrain_height
    from morphbench.train.policy import load_policy

    data = rollout(load_policy(run, "latest"), run.body, args.terrain, args.runs, 20.0, 0, run_task(run),
                   args.level or None)
    env, dt = data["env"], data["dt"]
    field = HeightFieldArrays.from_heightfield(env.terrain.heightfield)
    limit, radius = env.layout.effort_limit, run.body.foot_radius_m
    upright = ~np.maximum.accumulate(data["fell"], axis=0)
    print(f"{args.run}: {args.terrain} level {args.level or 'paper'}, {args.runs} runs; base height above the "
          f"ground before any fall: mean {data['base_height'][upright].mean():.3f} m")
    every, window = round(SAMPLE_S / dt), round(WINDOW_S / dt)
    for r in range(args.runs):
        falls = np.flatnonzero(data["fell"][:, r])
        if not len(falls):
            print(f"run {r}: no fall")
            continue
        end = int(falls[0])
        print(f"run {r}: fell at {end * dt:.2f} s under the command "
              f"({', '.join(f'{c:.2f}' for c in data['command'][end, r])})")
        for t in range(max(0, end - window), end + 1, every):
            roll, pitch = roll_pitch_deg(data["qpos"][t, r, 3:7])
            feet = data["foot_pos"][t, r]
            ground = np.asarray(terrain_height(field, jnp.asarray(feet[:, :2])))
            clearance_cm = ", ".join(f"{c:.1f}" for c in (feet[:, 2] - ground - radius) * 100)
            force = np.abs(data["force"][t, r]) / limit
            print(f"  {(t - end) * dt:+.2f} s  base {data['base_height'][t, r]:.2f} m  roll {roll:6.1f}  "
                  f"pitch {pitch:6.1f}  feet above ground [cm] [{clearance_cm}]  "
                  f"largest force / limit {force.max():.2f} (actuator {int(force.argmax())})")


if __name__ == "__main__":
    run_main(main)
