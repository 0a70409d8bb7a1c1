"""Where the task's own step time goes, next to the physics it drives.

Usage: python benchmarks/task_step_profile.py [--strokes 0.15] [--envs 256,1024] [--repeats 30]

For each task (the paper's defaults, and the quick preset's: no noise on the height scan), stroke
and robot count, on flat ground (a plane), random actions in ±0.3:

- the whole jitted batched step that training takes (`wrap_for_training(env).step`) with the
  `mujoco` backend, and the part of it spent in the physics callback (`mujoco.rollout` and its
  copies), timed inside the callback;
- the task's JAX logic alone, the physics replaced by "stay put", and the same with one piece
  taken out at a time: the observation noise (`noise.enabled=false`), the auto-reset that builds a
  fresh episode where one ended (`auto_reset=false`; until 2026-12-18 it built one for every robot
  at every step), and the height scans (the step's, and a fresh episode's; replaced by the base
  height, which is what a plane gives).

The pieces overlap (the fresh episode's observation has noise and a scan), so their costs do not
add up to the whole.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import jax
import jax.numpy as jnp
from harness import run

import morphbench
import morphbench.env.locomotion as locomotion
from morphbench import validate
from morphbench.env import wrap_for_training
from morphbench.sweep.spec import parse_list
from morphbench.train.config import PRESETS

TASKS = {"paper task": {}, "quick task": dict(PRESETS["quick"].task_overrides)}
LOGIC_VARIANTS = {
    "task logic (physics stays put)": {},
    "... without observation noise": {"noise.enabled": False},
    "... without the auto-reset": {"auto_reset": False},
    "... without the height scans": {"no_scan": True},
}


class _StayPut:
    """A physics backend that returns the state it is given: the step's cost is the task's alone."""

    name, substeps = "stay put", 4

    def __init__(self, nsensordata: int):
        self._nsensordata = nsensordata

    def step(self, qpos, qvel, ctrl, variant):
        return qpos, qvel, jnp.zeros(self._nsensordata)


def _ms_per_step(env, num_envs: int, repeats: int, after_compile=lambda: None) -> float:
    batched = wrap_for_training(env)  # the step training takes: the auto-reset only where done
    reset, step = jax.jit(batched.reset), jax.jit(batched.step)
    state = reset(jax.random.split(jax.random.PRNGKey(0), num_envs))
    actions = 0.3 * jax.random.uniform(jax.random.PRNGKey(1), (num_envs, env.action_size), minval=-1, maxval=1)
    jax.block_until_ready(step(state, actions).obs)
    after_compile()
    start = time.perf_counter()
    for _ in range(repeats):
        state = step(state, actions)
    jax.block_until_ready(state.obs)
    return 1e3 * (time.perf_counter() - start) / repeats


def whole_step(stroke: float, task: dict, num_envs: int, repeats: int) -> tuple[float, float]:
    """ms per step of the whole task, and of it the ms spent inside the physics callback."""
    env = morphbench.make_env(stroke, terrain="flat", backend="mujoco", **task)
    physics, inside = env.physics, [0.0]
    step_batch = physics.step_batch

    def timed(*arrays):
        start = time.perf_counter()
        result = step_batch(*arrays)
        inside[0] += time.perf_counter() - start
        return result

    physics.step_batch = timed
    ms = _ms_per_step(env, num_envs, repeats, after_compile=lambda: inside.__setitem__(0, 0.0))
    return ms, 1e3 * inside[0] / repeats


def logic_only(stroke: float, task: dict, change: dict, num_envs: int, repeats: int) -> float:
    change = dict(change)
    no_scan = change.pop("no_scan", False)
    env = morphbench.make_env(stroke, terrain="flat", backend="mujoco", **{**task, **change})
    env.physics = _StayPut(env.layout.nsensordata)
    original = locomotion.height_scan
    if no_scan:
        locomotion.height_scan = lambda field, base_pos, yaw, offsets: jnp.full(offsets.shape[0], base_pos[2])
    try:
        return _ms_per_step(env, num_envs, repeats)
    finally:
        locomotion.height_scan = original


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", default="0.15")
    parser.add_argument("--envs", default="256,1024")
    parser.add_argument("--repeats", default="30")
    args = parser.parse_args()
    strokes = parse_list(args.strokes, "strokes", float)
    counts = [validate.count(n, "number of robots", 1, 65_536) for n in parse_list(args.envs, "envs", int)]
    repeats = validate.count(args.repeats, "repeats", 1, 10_000)
    print(f"{platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__}; flat ground (a plane), "
          f"mujoco backend, {repeats} steps timed after the compile")
    print("| task | stroke | robots | what | ms per step | share of the whole step |")
    print("| --- | --- | --- | --- | --- | --- |")
    for task_name, task in TASKS.items():
        for stroke in strokes:
            for num_envs in counts:
                whole, physics = whole_step(stroke, task, num_envs, repeats)
                rows = [("whole step", whole), ("in the physics callback", physics),
                        ("outside it (task logic, policy-free)", whole - physics)]
                rows += [(name, logic_only(stroke, task, change, num_envs, repeats))
                         for name, change in LOGIC_VARIANTS.items()]
                for name, ms in rows:
                    print(f"| {task_name} | {stroke:g} | {num_envs} | {name} | {ms:.2f} | {ms / whole:.0%} |",
                          flush=True)


if __name__ == "__main__":
    run(main)
