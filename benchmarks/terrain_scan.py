"""Cost of the height scan for many robots, next to the cost of the physics it rides on.

Usage: python benchmarks/terrain_scan.py [--robots 1024] [--threads 2]

Times (a) the jitted, vmapped 21 × 11 height scan of N robots on the curriculum map and (b) one
physics step of N Spot robots (stroke 0.15 m) standing on the same map with `mujoco.rollout`,
both on this machine's CPU, in one run, and prints the ratio.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import rollout

from morphbench.model import build_spec
from morphbench.morphology import Morphology
from morphbench.terrain.maps import attach_to_spec, training_map
from morphbench.terrain.scan import HeightFieldArrays, ScanGrid, height_scan


def _median_seconds(function, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=1024)
    parser.add_argument("--threads", type=int, default=os.cpu_count())
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()

    terrain = training_map(seed=0)
    rng = np.random.default_rng(0)
    tiles = terrain.spawn_origins_m.reshape(-1, 3)[rng.integers(0, terrain.spawn_origins_m[..., 0].size, args.robots)]

    # (a) the scan
    arrays = HeightFieldArrays.from_heightfield(terrain.heightfield)
    offsets = jnp.asarray(ScanGrid().offsets_m(), jnp.float32)
    positions = jnp.asarray(tiles + [0.0, 0.0, 0.5], jnp.float32)
    yaws = jnp.asarray(rng.uniform(-np.pi, np.pi, args.robots), jnp.float32)
    scan = jax.jit(jax.vmap(height_scan, in_axes=(None, 0, 0, None)))
    scan(arrays, positions, yaws, offsets).block_until_ready()
    scan_s = _median_seconds(lambda: scan(arrays, positions, yaws, offsets).block_until_ready(), args.repeats)

    # (b) one physics step of the same robots on the same terrain
    spec = build_spec(Morphology(0.15))
    attach_to_spec(spec, terrain.heightfield)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    state_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    states = np.empty((args.robots, state_size))
    for i, origin in enumerate(tiles):
        data.qpos[:3] = origin + [0.0, 0.0, model.key_qpos[0][2]]
        mujoco.mj_getState(model, data, states[i], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    controls = np.tile(model.key_ctrl[0], (args.robots, 1, 1))
    datas = [mujoco.MjData(model) for _ in range(args.threads)]
    with rollout.Rollout(nthread=args.threads) as runner:
        runner.rollout(model, datas, states, controls, nstep=1)
        physics_s = _median_seconds(lambda: runner.rollout(model, datas, states, controls, nstep=1), args.repeats)

    print(f"machine        {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"jax {jax.__version__} on {jax.devices()[0].platform}, mujoco {mujoco.__version__}")
    print(f"robots         {args.robots}; curriculum map {terrain.heightfield.heights_m.shape} vertices")
    print(f"height scan    {scan_s * 1e3:.3f} ms for all robots ({scan_s / args.robots * 1e6:.2f} µs each)")
    print(f"physics step   {physics_s * 1e3:.3f} ms for all robots ({args.threads} threads, mujoco.rollout)")
    print(f"ratio          scan / physics step = {scan_s / physics_s:.3f}")


if __name__ == "__main__":
    main()
