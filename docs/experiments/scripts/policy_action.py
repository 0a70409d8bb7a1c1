"""How a trained policy acts by its mode, by its mean, and sampled as in training.

Two tables per run. Speeds: 16 robots on flat ground, commanded straight ahead at 0.3, 0.5, 0.7
and 1.0 m/s for 9 s after a second's start, each with the deterministic policy acting by its mode
(Brax's tanh of the pre-squash mean), by its mean (the tanh-normal's expected action, the
protocol's default) and with sampled actions as in training: mean forward speed and the spread of
vx within a run. Then the evaluation protocol's rollout on one terrain (its commands, spawn and
seed) by mode and by mean: falls, speed over commanded speed, CoT of the runs that stood.

    python docs/experiments/scripts/policy_action.py RUN_DIR [RUN_DIR ...] [--runs 20] [--terrain flat]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, run  # noqa: E402
from morphbench import rundir
from morphbench.errors import MorphbenchError
from morphbench.rundir import POLICY_ACTIONS
from morphbench.terrain.generators import parse_terrains

SPEEDS_MPS = (0.3, 0.5, 0.7, 1.0)
ROBOTS, STEPS, SETTLE_STEPS = 16, 500, 50


def forward_speeds(policy, record: rundir.RunRecord, sampled: bool) -> list[tuple[float, float]]:
    """(mean vx, mean within-run std of vx) at each of SPEEDS_MPS."""
    import jax
    import jax.numpy as jnp

    from morphbench.evaluate import protocol

    env, reset, step, _ = protocol.evaluation_env(record.body, "flat", 0, protocol.run_task(record),
                                                  spawn_at_centre=False)
    out = []
    for speed in SPEEDS_MPS:
        key = jax.random.PRNGKey(1)
        state = env.set_command(reset(jax.random.split(jax.random.PRNGKey(0), ROBOTS)),
                                jnp.asarray([speed, 0.0, 0.0], jnp.float32))
        qpos, qvel = [], []
        for _ in range(STEPS):
            key, sub = jax.random.split(key)
            state = step(state, policy(state.obs, sub) if sampled else policy(state.obs))
            qpos.append(np.asarray(state.pipeline_state.qpos))
            qvel.append(np.asarray(state.pipeline_state.qvel))
        vx = protocol.yaw_frame_velocities(np.stack(qpos), np.stack(qvel))[0][SETTLE_STEPS:]
        out.append((float(vx.mean()), float(vx.std(axis=0).mean())))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--terrain", default="flat")
    args = parser.parse_args()
    if len(parse_terrains(args.terrain)) != 1:
        raise MorphbenchError("--terrain takes one terrain kind.")
    records, checked = checked_runs(args.run_dirs, args.terrain, args.runs)
    from morphbench.evaluate import protocol
    from morphbench.train.policy import load_policy, load_sampling_policy

    print("| run | action | " + " | ".join(f"{s} m/s: vx (std)" for s in SPEEDS_MPS) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in SPEEDS_MPS) + " |")
    for run_dir, record in records.items():
        policies = {action: (load_policy(run_dir, "latest", action), False) for action in POLICY_ACTIONS}
        policies["sampled"] = (load_sampling_policy(run_dir), True)
        for name, (policy, sampled) in policies.items():
            cells = " | ".join(f"{mean:.2f} ({std:.2f})" for mean, std in forward_speeds(policy, record, sampled))
            print(f"| {run_dir} | {name} | {cells} |", flush=True)
    print(f"\n| run | action | {checked.terrains}: fell | speed / commanded | CoT of the runs that stood |")
    print("| --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        body, task = record.body, protocol.run_task(record)
        for action in POLICY_ACTIONS:
            data = protocol.rollout(load_policy(run_dir, "latest", action), body, checked.terrains, checked.runs,
                                    protocol.Protocol.duration_s, 0, task)
            rows, frame = protocol.tables(data, checked.terrains, 0, body.stroke_m)
            commanded = float(np.hypot(frame["cmd_vx"], frame["cmd_vy"]).mean())
            stood = [r["cot"] for r in rows if not r["fell"] and np.isfinite(r["cot"])]
            cot = f"{np.mean(stood):.3f}" if stood else "–"
            print(f"| {run_dir} | {action} | {sum(r['fell'] for r in rows)} of {len(rows)} | "
                  f"{np.mean([r['mean_speed_mps'] for r in rows]) / commanded:.0%} | {cot} |", flush=True)


if __name__ == "__main__":
    run(main)
