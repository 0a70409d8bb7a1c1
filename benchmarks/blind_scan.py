"""Does a policy use its height scan on a terrain? The protocol's rollout as the policy sees it, and
blinded: every scan point replaced by the point under the base, which is what a flat-trained policy
saw on flat ground.

Usage: python benchmarks/blind_scan.py RUN_DIR OUT_DIR [--runs 20] [--terrains smooth_slope]
Writes OUT_DIR/seen and OUT_DIR/blind (copies of the run, each with its eval/), prints both.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import jax.numpy as jnp
from harness import run

import morphbench.evaluate.protocol as protocol
from morphbench.terrain.scan import ScanGrid
from morphbench.train.policy import read_run_config

SCAN = ScanGrid()
CENTRE = (SCAN.points_forward // 2) * SCAN.points_sideways + SCAN.points_sideways // 2
"""Index of the point under the base: the scan is forward-major (`ScanGrid.offsets_m`)."""


def blinded(policy):
    def act(obs):
        scan = obs[..., -SCAN.size:]
        flat = jnp.broadcast_to(scan[..., CENTRE:CENTRE + 1], scan.shape)
        return policy(jnp.concatenate([obs[..., :-SCAN.size], flat], -1))
    return act


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("out_dir", type=Path)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--terrains", default="smooth_slope")
    args = parser.parse_args()
    read_run_config(args.run_dir)  # a clear error before anything is copied
    for mode in ("seen", "blind"):
        out = args.out_dir / mode
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(args.run_dir, out, ignore=shutil.ignore_patterns("tensorboard", "eval"))
        print(mode, flush=True)
        protocol.evaluate(out, tuple(args.terrains.split(",")), runs=args.runs,
                          adapt_policy=blinded if mode == "blind" else None)


if __name__ == "__main__":
    run(main)
