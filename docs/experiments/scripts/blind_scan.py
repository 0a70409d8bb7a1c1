"""Does a policy use its height scan on a terrain? The protocol's rollout as the policy sees it, and
blinded: every scan point replaced by the point under the base, which is what a flat-trained policy
saw on flat ground.

Usage: python docs/experiments/scripts/blind_scan.py RUN_DIR [OUT_DIR] [--runs 20] [--terrains smooth_slope] [--levels 2,6]
Writes OUT_DIR/seen and OUT_DIR/blind (copies of the run, each with its eval/), prints both.
With --levels 2,4 it runs the ladder's tilings of those training levels instead (nothing written):
each terrain and level seen and blind, its falls and its speed against the commanded.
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
from morphbench import rundir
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


def ladder_levels(args) -> None:
    """Seen against blind on the ladder's tilings, printed (the protocol's runs, commands and seed)."""
    import numpy as np

    from morphbench.evaluate.protocol import Protocol, rollout, run_task, tables
    from morphbench.train.policy import load_policy

    record = rundir.read_run(args.run_dir)
    policy, task = load_policy(record, Protocol.checkpoint), run_task(record)
    acting = {"seen": policy, "blind": blinded(policy, scan_slice(record))}
    for kind in args.terrains.split(","):
        for level in (int(x) for x in args.levels.split(",")):
            for mode, act in acting.items():
                data = rollout(act, record.body, kind, args.runs, Protocol.duration_s, Protocol.seed, task, level)
                rows, _ = tables(data, kind, Protocol.seed, record.body.stroke_m)
                commanded = np.linalg.norm(data["command"][..., :2], axis=-1).mean()
                speed = np.mean([r["mean_speed_mps"] for r in rows])
                print(f"{kind:<12} level {level:>2}  {mode:<5}  fell {sum(r['fell'] for r in rows)}/{args.runs}  "
                      f"speed {speed / commanded:4.0%} of commanded", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("out_dir", type=Path, nargs="?", help="where the two evaluated copies go (not with --levels)")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--terrains", default="smooth_slope")
    parser.add_argument("--levels", default=None, help="ladder levels, e.g. 2,4 (the paper's tiling if not given)")
    args = parser.parse_args()
    if args.levels:
        return ladder_levels(args)
    if args.out_dir is None:
        parser.error("OUT_DIR is needed unless --levels is given")
    scan = scan_slice(rundir.read_run(args.run_dir))  # a clear error before anything is copied
    import morphbench.evaluate.protocol as protocol

    for mode in ("seen", "blind"):
        out = args.out_dir / mode
        if out.exists():
            shutil.rmtree(out)
        shutil.copytree(args.run_dir, out, ignore=shutil.ignore_patterns("tensorboard", "eval"))
        print(mode, flush=True)
        protocol.evaluate(out, tuple(args.terrains.split(",")), runs=args.runs,
                          adapt_policy=functools.partial(blinded, scan=scan) if mode == "blind" else None)


if __name__ == "__main__":
    run(main)
