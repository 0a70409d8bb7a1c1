"""How much a policy trusts its height scan as a height sensor: the protocol's Flat rollout with
every scan reading shifted by the same delta, as if the ground under the whole scan were delta
lower (positive) or higher (negative) than it is. The body's own joints still tell it the truth.

    python benchmarks/scan_offset.py RUN_DIR [RUN_DIR ...] [--runs 8] [--deltas -0.02,-0.005,0,0.005,0.02,0.05]

For each run directory and delta: runs fallen, mean time to the fall (or the 20 s end), the base's
height over the first 5 s and the mean planar speed.
"""

from __future__ import annotations

import argparse

import numpy as np

from harness import run
from morphbench import rundir
from morphbench.evaluate import protocol
from morphbench.terrain.scan import ScanGrid
from morphbench.train.policy import load_policy, read_run_config

SCAN_SIZE = ScanGrid().size
"""The scan is the observation's last part (`observation.observation_parts`)."""


def shifted(policy, delta_m: float, scale: float):
    """The policy with every scan input moved by delta_m (in the observation's scaled units)."""
    return lambda obs: policy(obs.at[..., -SCAN_SIZE:].add(delta_m * scale))


def probe(run_dir: str, deltas_m: list[float], runs: int, duration_s: float = 20.0) -> list[dict]:
    record = read_run_config(run_dir)
    policy, body, task = load_policy(run_dir, "latest"), rundir.morphology(record), protocol.run_task(record)
    scale = dict(protocol.evaluation_env(body, "eval:flat", 0, task)[0].config.observation_scales)["heights"]
    rows = []
    for delta in deltas_m:
        data = protocol.rollout(shifted(policy, delta, scale), body, "flat", runs, duration_s, 0, task)
        fell = data["fell"].any(axis=0)
        ends = [(np.flatnonzero(data["fell"][:, r])[0] + 1) * data["dt"] if fell[r] else duration_s
                for r in range(runs)]
        first_5_s = int(5.0 / data["dt"])
        rows.append({"delta_m": delta, "fell": int(fell.sum()), "runs": runs, "mean_end_s": float(np.mean(ends)),
                     "base_height_m": float(data["base_height"][:first_5_s].mean()),
                     "speed_mps": float(np.hypot(data["qvel"][..., 0], data["qvel"][..., 1]).mean())})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--runs", type=int, default=8)
    parser.add_argument("--deltas", default="-0.02,-0.005,0,0.005,0.02,0.05", help="offsets [m]")
    args = parser.parse_args()
    deltas = [float(x) for x in args.deltas.split(",")]
    for run_dir in args.run_dirs:
        read_run_config(run_dir)  # a clear error before any rollout
    print("| run | scan offset | fell | mean time to the fall or end | base height, first 5 s | mean planar speed |")
    print("| --- | --- | --- | --- | --- | --- |")
    for run_dir in args.run_dirs:
        for row in probe(run_dir, deltas, args.runs):
            print(f"| {run_dir} | {row['delta_m'] * 1000:+.0f} mm | {row['fell']} of {row['runs']} | "
                  f"{row['mean_end_s']:.1f} s | {row['base_height_m']:.3f} m | {row['speed_mps']:.2f} m/s |", flush=True)


if __name__ == "__main__":
    run(main)
