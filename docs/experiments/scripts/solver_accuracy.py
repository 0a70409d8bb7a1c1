"""Are the task's solver settings accurate enough? A walking gait replayed against a reference.

Usage: python docs/experiments/scripts/solver_accuracy.py RUN_DIR [RUN_DIR ...] [--robots 8] [--seconds 5]

For each trained run: its policy walks forward (0.5 m/s) on flat ground in the evaluation env
(MuJoCo C, the task's settings: 5 ms steps, 4 solver and 8 line-search iterations, pyramidal
cone, implicitfast), and the joint targets it sends are recorded. Those targets are then replayed
open loop with `mujoco.rollout` from the same start under several solver settings, and each
trajectory is compared with the reference (1 ms steps, 100 solver and 50 line-search
iterations, the same cone and integrator): base height and joint angles, RMS over the first
second and over the whole replay, and where the base ends up. An open-loop replay of a gait
diverges as contacts fire at other instants, so the 1-s column is the accuracy of a step and
the whole-replay column says whether the settings keep the same gait.
"""

from __future__ import annotations

import argparse
import copy
import platform
import sys
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import checked_runs, run  # noqa: E402
from morphbench import rundir, validate
from morphbench.evaluate.settings import MAX_WALK_ROBOTS

SETTINGS = {  # name: (timestep_s, solver iterations, line-search iterations)
    "task (5 ms, 4/8 it.)": (0.005, 4, 8),
    "5 ms, 50/50 it.": (0.005, 50, 50),
    "2 ms, 4/8 it.": (0.002, 4, 8),
    "reference (1 ms, 100/50 it.)": (0.001, 100, 50),
}


def record_gait(run_dir: str, record: rundir.RunRecord, robots: int, seconds: float):
    """The policy walking forward: start states, targets per control step, the model, control dt."""
    import jax
    import jax.numpy as jnp

    from morphbench.evaluate.protocol import evaluation_env, run_task
    from morphbench.train.policy import load_policy

    env, reset, step, _ = evaluation_env(record.body, "flat", 0, run_task(record),
                                         spawn_at_centre=False)
    policy = load_policy(run_dir, "latest")
    state = env.set_command(reset(jax.random.split(jax.random.PRNGKey(3), robots)), jnp.array([0.5, 0.0, 0.0]))
    layout = env.layout
    start = (np.asarray(state.pipeline_state.qpos, np.float64), np.asarray(state.pipeline_state.qvel, np.float64))
    targets = []
    for _ in range(env.config.steps(seconds)):
        action = np.clip(np.asarray(policy(state.obs)), -1, 1)
        targets.append(np.clip(layout.default_joint_pos + layout.action_scale * action, layout.ctrl_low, layout.ctrl_high))
        state = step(state, jnp.asarray(action))
    return start, np.stack(targets, 1), env.physics._model, env.config.control_dt_s, layout


def replay(model: mujoco.MjModel, start, targets: np.ndarray, control_dt_s: float, timestep_s: float,
           iterations: int, ls_iterations: int) -> np.ndarray:
    """qpos at every control step [robots, steps, nq], the targets held for each control period."""
    variant = copy.copy(model)
    variant.opt.timestep, variant.opt.iterations, variant.opt.ls_iterations = timestep_s, iterations, ls_iterations
    substeps = round(control_dt_s / timestep_s)
    qpos, qvel = start
    state = np.zeros((len(qpos), mujoco.mj_stateSize(variant, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    state[:, 1:1 + variant.nq], state[:, 1 + variant.nq:1 + variant.nq + variant.nv] = qpos, qvel
    controls = np.repeat(targets, substeps, axis=1)
    states, _ = rollout.rollout(variant, mujoco.MjData(variant), state, controls, nstep=controls.shape[1])
    return states[:, substeps - 1::substeps, 1:1 + variant.nq]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dirs", nargs="+")
    parser.add_argument("--robots", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    validate.count(args.robots, "number of robots", 1, MAX_WALK_ROBOTS)
    validate.number(args.seconds, "replay length", 0.1, 60.0)
    records, _ = checked_runs(args.run_dirs)
    print(f"{platform.processor() or platform.machine()}, mujoco {mujoco.__version__}; {args.robots} robots, "
          f"forward 0.5 m/s, {args.seconds:g} s replayed open loop\n")
    print("| run | settings | base height RMS, 1 s [mm] | joints RMS, 1 s [mrad] | base height RMS, "
          f"{args.seconds:g} s [mm] | joints RMS, {args.seconds:g} s [mrad] | end of base apart [m] | base height [m] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for run_dir, record in records.items():
        start, targets, model, control_dt_s, layout = record_gait(run_dir, record, args.robots, args.seconds)
        runs = {name: replay(model, start, targets, control_dt_s, *values) for name, values in SETTINGS.items()}
        reference = runs["reference (1 ms, 100/50 it.)"]
        first = round(1.0 / control_dt_s)
        joints = np.asarray(layout.joint_qpos_adr)
        for name, qpos in runs.items():
            height = np.sqrt(np.mean((qpos[..., 2] - reference[..., 2]) ** 2, axis=0))  # per step, over robots
            angle = np.sqrt(np.mean((qpos[..., joints] - reference[..., joints]) ** 2, axis=(0, 2)))
            apart = np.linalg.norm(qpos[:, -1, :2] - reference[:, -1, :2], axis=-1).mean()
            print(f"| {run_dir} | {name} | {1e3 * np.sqrt(np.mean(height[:first] ** 2)):.1f} | "
                  f"{1e3 * np.sqrt(np.mean(angle[:first] ** 2)):.1f} | {1e3 * np.sqrt(np.mean(height ** 2)):.1f} | "
                  f"{1e3 * np.sqrt(np.mean(angle ** 2)):.1f} | {apart:.3f} | {qpos[..., 2].mean():.3f} |", flush=True)


if __name__ == "__main__":
    run(main)
