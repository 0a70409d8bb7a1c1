"""Does a policy need its training noise? The protocol's Flat rollout (noise off, as every
evaluation), then the same with the run's observation noise back on, then with only the height
scan's offset noise on, then with every noise but that offset.

    python docs/experiments/scripts/noise_dependence.py RUN_DIR [RUN_DIR ...] [--runs 8]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, rollout_summary, run  # noqa: E402
from morphbench import rundir
from morphbench.evaluate import protocol
from morphbench.train.policy import load_policy

OTHER_NOISE = ("joint_pos_rad", "joint_vel_radps", "lin_vel_mps", "ang_vel_radps", "gravity")
CASES = (
    ("the protocol (noise off)", {}),
    ("training noise on", {"noise.enabled": True}),
    ("scan-offset noise alone", {"noise.enabled": True, "noise.height_m": 0.0,
                                 **{f"noise.{name}": 0.0 for name in OTHER_NOISE}}),
    ("every noise but the scan offset", {"noise.enabled": True, "noise.height_offset_m": 0.0}),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--runs", type=int, default=8)
    args = parser.parse_args()
    records, checked = checked_runs(args.run_dirs, runs=args.runs)
    runs = checked.runs
    print("| run | observation | fell | mean planar speed | base height, first 5 s |")
    print("| --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        policy, body = load_policy(run_dir, "latest"), record.body
        protocol_task = dict(protocol.run_task(record))
        for label, change in CASES:
            task = tuple(sorted({**protocol_task, **change}.items()))
            row = rollout_summary(protocol.rollout(policy, body, "flat", runs, 20.0, 0, task))
            print(f"| {run_dir} | {label} | {row['fell']} of {runs} | {row['speed_mps']:.2f} m/s | "
                  f"{row['base_height_m']:.3f} m |", flush=True)

if __name__ == "__main__":
    run(main)
