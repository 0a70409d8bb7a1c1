"""What the robot model's IMU sensors would cost the task's physics, measured side by side.

Usage: python docs/experiments/scripts/scene_sensors.py [--envs 256,1024] [--strokes 0,0.15] [--terrains flat,curriculum]
                                          [--iterations 20] [--repeats 7]

The task's scene carries only the sensors the task reads; the robot model also has five base
sensors (orientation, gyro, accelerometer, two velocities) that MuJoCo would evaluate at every
substep. For each stroke, terrain and env count: the task's own states (env_throughput's recorded
steps), replayed with `mujoco.rollout` on the task's scene and on the same scene with the five
sensors put back, in turn, `--repeats` times; medians, and their ratio. The physics of the two is
the same to the last bit (tests/test_env.py), so the ratio is what the sensors cost.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

import jax
import mujoco
import numpy as np

import morphbench

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from env_throughput import _replayed_physics_steps_per_s, env_steps_per_s  # noqa: E402
from harness import run  # noqa: E402
from morphbench.env.scene import build_task_model
from morphbench.errors import MorphbenchError
from morphbench.morphology import Morphology


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", default="256,1024")
    parser.add_argument("--strokes", default="0,0.15")
    parser.add_argument("--terrains", default="flat,curriculum")
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    if min(args.repeats, args.iterations) < 1:
        raise MorphbenchError("--repeats and --iterations must be at least 1.")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__}, mujoco {mujoco.__version__}")
    print("| stroke | terrain | envs | physics steps/s, the task's scene | with the five IMU sensors | ratio |")
    print("| --- | --- | --- | --- | --- | --- |")
    for stroke in [float(s) for s in args.strokes.split(",")]:
        for terrain in args.terrains.split(","):
            env = morphbench.make_env(stroke, terrain=terrain, backend="mujoco",
                                      **{"randomization.enabled": False})  # one model: the nominal world
            imu = build_task_model(Morphology(stroke), env.terrain, dropped_sensors=())
            for num_envs in [int(n) for n in args.envs.split(",")]:
                visited = []
                env_steps_per_s(env, num_envs, args.iterations, visited)
                task, with_imu = [], []
                for _ in range(args.repeats):
                    task.append(_replayed_physics_steps_per_s(env, visited, os.cpu_count(), model=env.physics.model))
                    with_imu.append(_replayed_physics_steps_per_s(env, visited, os.cpu_count(), model=imu))
                a, b = float(np.median(task)), float(np.median(with_imu))
                print(f"| {stroke:g} | {terrain} | {num_envs} | {a:,.0f} | {b:,.0f} | {a / b:.2f} |", flush=True)


if __name__ == "__main__":
    run(main)
