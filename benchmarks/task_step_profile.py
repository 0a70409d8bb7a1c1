"""Where the task's own step time goes, next to the physics it drives.

Usage: python benchmarks/task_step_profile.py [--strokes 0.15] [--envs 256,1024] [--repeats 30] [--rounds 3]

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

Two more rows keep MuJoCo C's host callback but replace its body by one that does no physics:
one returns at once (the callback's round trip), one spins for as long as the physics callback
took in the whole step. What the second costs beyond its spin is what a callback of that length
costs by itself, whatever it computes: on the 2-core VM of docs/benchmarks.md, about 1 ms more
than a short one, and the same with XLA's thread pool limited to one thread.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import types

import jax
import jax.numpy as jnp
import numpy as np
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


def _step_timer(env, num_envs: int, repeats: int):
    """Compiles the step training takes (the auto-reset only where done) and returns a function
    that times `repeats` further steps: ms per step."""
    batched = wrap_for_training(env)
    reset, step = jax.jit(batched.reset), jax.jit(batched.step)
    actions = 0.3 * jax.random.uniform(jax.random.PRNGKey(1), (num_envs, env.action_size), minval=-1, maxval=1)
    state = step(reset(jax.random.split(jax.random.PRNGKey(0), num_envs)), actions)
    jax.block_until_ready(state.obs)

    def ms_per_step() -> float:
        nonlocal state
        start = time.perf_counter()
        for _ in range(repeats):
            state = step(state, actions)
        jax.block_until_ready(state.obs)
        return 1e3 * (time.perf_counter() - start) / repeats

    return ms_per_step


def whole_step(stroke: float, task: dict, num_envs: int, repeats: int):
    """A timer of the whole task's step that returns (ms per step, of it ms inside the physics callback)."""
    env = morphbench.make_env(stroke, terrain="flat", backend="mujoco", **task)
    physics, inside = env.physics, [0.0]
    step_batch = physics.step_batch

    def timed(*arrays):
        start = time.perf_counter()
        result = step_batch(*arrays)
        inside[0] += time.perf_counter() - start
        return result

    physics.step_batch = timed
    timer = _step_timer(env, num_envs, repeats)

    def both() -> tuple[float, float]:
        inside[0] = 0.0
        ms = timer()
        return ms, 1e3 * inside[0] / repeats

    return both


def logic_only(stroke: float, task: dict, change: dict, num_envs: int, repeats: int):
    change = dict(change)
    no_scan = change.pop("no_scan", False)
    env = morphbench.make_env(stroke, terrain="flat", backend="mujoco", **{**task, **change})
    env.physics = _StayPut(env.layout.nsensordata)
    original = locomotion.height_scan
    if no_scan:
        locomotion.height_scan = lambda field, base_pos, yaw, offsets: jnp.full(offsets.shape[0], base_pos[2])
    try:
        return _step_timer(env, num_envs, repeats)  # the patch matters while it traces, here
    finally:
        locomotion.height_scan = original


def host_callback(stroke: float, task: dict, num_envs: int, repeats: int):
    """The timer of a step whose physics callback does no physics: MuJoCo C's own callback, its
    body replaced by one that spins for `spin.seconds` (read at each call) and returns the state
    it was given; and `spin`, to set."""
    env = morphbench.make_env(stroke, terrain="flat", backend="mujoco", **task)
    nsensordata, spin = env.layout.nsensordata, types.SimpleNamespace(seconds=0.0)

    def no_physics(qpos, qvel, ctrl, variant):
        start = time.perf_counter()
        while time.perf_counter() - start < spin.seconds:
            pass
        sensors = np.zeros(np.shape(qpos)[:-1] + (nsensordata,), np.float32)
        return np.asarray(qpos, np.float32), np.asarray(qvel, np.float32), sensors

    env.physics.step_batch = no_physics
    return _step_timer(env, num_envs, repeats), spin


def profile(stroke: float, task: dict, num_envs: int, repeats: int, rounds: int) -> list[tuple[str, float]]:
    """Every row's ms per step: each timer runs once per round, all in turn; medians."""
    whole = whole_step(stroke, task, num_envs, repeats)
    logic = {name: logic_only(stroke, task, change, num_envs, repeats) for name, change in LOGIC_VARIANTS.items()}
    at_once, _ = host_callback(stroke, task, num_envs, repeats)
    spinning, spin = host_callback(stroke, task, num_envs, repeats)
    times = {name: [] for name in ("whole", "physics", *logic, "at once", "spinning")}
    for _ in range(rounds):
        ms, physics = whole()
        times["whole"].append(ms)
        times["physics"].append(physics)
        for name, timer in logic.items():
            times[name].append(timer())
        times["at once"].append(at_once())
        spin.seconds = physics / 1e3  # as long as the physics took just now
        times["spinning"].append(spinning())
    median = {name: float(np.median(values)) for name, values in times.items()}
    return [("whole step", median["whole"]), ("in the physics callback", median["physics"]),
            ("outside it (task logic, policy-free)", median["whole"] - median["physics"]),
            *((name, median[name]) for name in logic),
            ("physics replaced by a host callback that returns at once", median["at once"]),
            (f"... by one that spins as long as the physics callback ({median['physics']:.2f} ms)", median["spinning"])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", default="0.15")
    parser.add_argument("--envs", default="256,1024")
    parser.add_argument("--repeats", default="30")
    parser.add_argument("--rounds", default="3")
    args = parser.parse_args()
    strokes = parse_list(args.strokes, "strokes", float)
    counts = [validate.count(n, "number of robots", 1, 65_536) for n in parse_list(args.envs, "envs", int)]
    repeats = validate.count(args.repeats, "repeats", 1, 10_000)
    rounds = validate.count(args.rounds, "rounds", 1, 100)
    print(f"{platform.machine()}, {os.cpu_count()} cores; jax {jax.__version__}; flat ground (a plane), "
          f"mujoco backend; {repeats} steps timed after the compile, every row in turn, medians of {rounds}")
    print("| task | stroke | robots | what | ms per step | share of the whole step |")
    print("| --- | --- | --- | --- | --- | --- |")
    for task_name, task in TASKS.items():
        for stroke in strokes:
            for num_envs in counts:
                rows = profile(stroke, task, num_envs, repeats, rounds)
                whole = rows[0][1]
                for name, ms in rows:
                    print(f"| {task_name} | {stroke:g} | {num_envs} | {name} | {ms:.2f} | {ms / whole:.0%} |",
                          flush=True)


if __name__ == "__main__":
    run(main)
