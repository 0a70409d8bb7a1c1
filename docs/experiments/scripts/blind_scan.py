"""Does a policy use its height scan on a terrain? The protocol's rollout as the policy sees it, and
blinded: every scan point replaced by the point under the base, which is what a flat-trained policy
saw on flat ground.

Usage: python docs/experiments/scripts/blind_scan.py RUN_DIR OUT_DIR [--runs 20] [--terrains smooth_slope] [--levels 2,6]
Writes OUT_DIR/seen and OUT_DIR/blind (copies of the run, each evaluated by the protocol into its
eval/), prints both. With --levels 2,6 each copy runs the difficulty ladder's tilings of those
training levels instead (`ladder.evaluate_ladder`, eval/ladder.csv), as `morphbench evaluate
--levels` would, the blind copy blinded.
"""

from __future__ import annotations

import argparse
import functools
import shutil
import sys
from pathlib import Path

import jax.numpy as jnp

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import run  # noqa: E402
from morphbench import rundir  # noqa: E402
from morphbench.evaluate.settings import parse_levels  # noqa: E402
from morphbench.terrain.scan import ScanGrid

SCAN = ScanGrid()
CENTRE = (SCAN.points_forward // 2) * SCAN.points_sideways + SCAN.points_sideways // 2
"""Index of the point under the base: the scan is forward-major (`ScanGrid.offsets_m`)."""


def blinded(policy, scan: slice):
    """The policy with every scan input (at `scan` in the observation) read from the point under the base."""
    def act(obs):
        centre = obs[..., scan.start + CENTRE:scan.start + CENTRE + 1]
        return policy(obs.at[..., scan].set(jnp.broadcast_to(centre, obs[..., scan].shape)))
    return act


def scan_slice(record: rundir.RunRecord) -> slice:
    """Where the height scan sits in this run's observation."""
    import morphbench.evaluate.protocol as protocol

    env = protocol.evaluation_env(record.body, "eval:flat", 0, protocol.run_task(record))[0]
    return env.observation_slices["heights"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("out_dir", type=Path, help="where the two evaluated copies go")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--terrains", default="smooth_slope")
    parser.add_argument("--levels", default=None, help="ladder levels, e.g. 2,4 (the paper's tiling if not given)")
    args = parser.parse_args()
    levels = parse_levels(args.levels) if args.levels else None
    scan = scan_slice(rundir.read_run(args.run_dir))  # a clear error before anything is copied
    import morphbench.evaluate.ladder as ladder
    import morphbench.evaluate.protocol as protocol

    for mode in ("seen", "blind"):
        out = args.out_dir / mode
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(args.run_dir, out, ignore=shutil.ignore_patterns("tensorboard", "eval"))
        print(mode, flush=True)
        adapt = functools.partial(blinded, scan=scan) if mode == "blind" else None
        if levels:
            ladder.evaluate_ladder(out, tuple(args.terrains.split(",")), levels, runs=args.runs, adapt_policy=adapt)
        else:
            protocol.evaluate(out, tuple(args.terrains.split(",")), runs=args.runs, adapt_policy=adapt)


if __name__ == "__main__":
    run(main)
