"""How much a policy trusts its height scan as a height sensor: the protocol's Flat rollout with
every scan reading shifted by the same delta, as if the ground under the whole scan were delta
lower (positive) or higher (negative) than it is. The body's own joints still tell it the truth.

    python docs/experiments/scripts/scan_offset.py RUN_DIR [RUN_DIR ...] [--runs 8] [--deltas -0.02,-0.005,0,0.005,0.02,0.05]

For each run directory and delta: runs fallen, mean time to the fall (or the 20 s end), the base's
height over the first 5 s and the mean planar speed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, rollout_summary, run  # noqa: E402
from morphbench import rundir
from morphbench.evaluate import protocol
from morphbench.sweep.spec import parse_list
from morphbench.train.policy import load_policy


def probe(record: rundir.RunRecord, run_dir: str, deltas_m: tuple[float, ...], runs: int, duration_s: float = 20.0) -> list[dict]:
    policy, body, task = load_policy(run_dir, "latest"), record.body, protocol.run_task(record)
    env = protocol.evaluation_env(body, "eval:flat", 0, task)[0]  # cached: the rollouts reuse it
    scan, scale = env.observation_slices["heights"], dict(env.config.observation_scales)["heights"]
    rows = []
    for delta in deltas_m:
        # Every scan input moved by delta (in the observation's scaled units).
        shifted = lambda obs, _d=delta: policy(obs.at[..., scan].add(_d * scale))  # noqa: E731
        data = protocol.rollout(shifted, body, "flat", runs, duration_s, 0, task)
        rows.append({"delta_m": delta, **rollout_summary(data)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--deltas", default="-0.02,-0.005,0,0.005,0.02,0.05", help="offsets [m]")
    args = parser.parse_args()
    deltas = parse_list(args.deltas, "deltas", float)
    records, checked = checked_runs(args.run_dirs, runs=args.runs)
    runs = checked.runs
    print("| run | scan offset | fell | mean time to the fall or end | base height, first 5 s | mean planar speed |")
    print("| --- | --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        for row in probe(record, run_dir, deltas, runs):
            print(f"| {run_dir} | {row['delta_m'] * 1000:+.0f} mm | {row['fell']} of {row['runs']} | "
                  f"{row['mean_end_s']:.1f} s | {row['base_height_m']:.3f} m | {row['speed_mps']:.2f} m/s |", flush=True)


if __name__ == "__main__":
    run(main)
