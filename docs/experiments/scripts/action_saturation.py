"""How often a trained policy asks for the edge of its action range, per terrain and joint type.

Actions are in [−1, 1] (Brax's tanh-normal) and the env maps them to home ± action_scale_rad, so
a policy that often asks for ±1 wants joint targets the range does not give. Runs the evaluation
protocol's rollout (deterministic policy, the protocol's commands and spawn) and counts the
share of action samples with |a| > 0.95, for every revolute joint type and the slides.

    python docs/experiments/scripts/action_saturation.py RUN_DIR [RUN_DIR ...] [--terrains flat,smooth_slope]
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

SATURATED = 0.95
RUNS, DURATION_S, SEED = 5, 10.0, 0


def saturation(run_dir: str, record: rundir.RunRecord, kind: str) -> dict[str, float]:
    from morphbench.evaluate import protocol
    from morphbench.train.policy import load_policy

    policy, body = load_policy(run_dir, "best"), record.body
    actions = []

    def recording(obs):
        action = policy(obs)
        actions.append(np.asarray(action))
        return action

    protocol.rollout(recording, body, kind, RUNS, DURATION_S, SEED, protocol.run_task(record))
    saturated = np.abs(np.stack(actions)) > SATURATED  # [T, runs, joints]
    joints = names.actuated_joint_names(body.stroke_m > 0)
    shares = {"all": float(saturated.mean())}
    for suffix in names.REVOLUTE_JOINT_SUFFIXES + ((names.SLIDE_JOINT_SUFFIX,) if body.stroke_m > 0 else ()):
        columns = [i for i, name in enumerate(joints) if name.endswith(f"_{suffix}")]
        shares[suffix] = float(saturated[..., columns].mean())
    return shares


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--terrains", default="flat,smooth_slope")
    args = parser.parse_args()
    records, _ = checked_runs(args.runs, args.terrains)
    print(f"share of action samples with |a| > {SATURATED} ({RUNS} protocol runs of {DURATION_S:g} s, seed {SEED})")
    print("| run | terrain | all | hx | hy | kn | ext |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        for kind in args.terrains.split(","):
            s = saturation(run_dir, record, kind)
            cells = [f"{s[k]:.0%}" if k in s else "–" for k in ("all", "hx", "hy", "kn", "ext")]
            print(f"| {run_dir} | {kind} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    run(main)
