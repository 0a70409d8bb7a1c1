"""Does a trained policy walk? Commanded 0.5 m/s forward on flat ground for 10 s.

Usage: python benchmarks/quick_walk.py RUN_DIR [--robots 32] [--which best|latest]

Runs the deterministic policy (the distribution's mode) on flat ground with no noise, pushes or
randomisation, every robot facing a random way, and reports the distance covered along each
robot's initial heading and how many fell (base contact). The issue's target: at least half the
commanded 5 m, without falling.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from morphbench.env import make_env
from morphbench.env.kinematics import yaw
from morphbench.train.policy import load_policy

COMMAND = (0.5, 0.0, 0.0)
DURATION_S = 10.0


def walk(run_dir: Path, robots: int, which: str) -> dict[str, float]:
    record = json.loads((run_dir / "config.json").read_text())
    env = make_env(record["stroke_m"], "flat", "mujoco", seed=0, auto_reset=False,
                   **{"noise.enabled": False, "randomization.enabled": False, "commands.resample_s": None})
    policy = load_policy(run_dir, which)
    reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
    state = reset(jax.random.split(jax.random.PRNGKey(123), robots))
    state = env.set_command(state, jnp.array(COMMAND))
    start = np.asarray(state.pipeline_state.qpos[:, :2])
    heading = np.asarray(jax.vmap(yaw)(state.pipeline_state.qpos[:, 3:7]))
    fell = np.zeros(robots, bool)
    for _ in range(env.config.steps(DURATION_S)):
        state = step(state, policy(state.obs))
        fell |= np.asarray(state.done) > 0
    moved = np.asarray(state.pipeline_state.qpos[:, :2]) - start
    forward = moved[:, 0] * np.cos(heading) + moved[:, 1] * np.sin(heading)
    return {
        "stroke_m": record["stroke_m"],
        "mean_forward_m": float(forward.mean()),
        "min_forward_m": float(forward.min()),
        "fell": int(fell.sum()),
        "robots": robots,
        "target_m": 0.5 * COMMAND[0] * DURATION_S,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--robots", type=int, default=32)
    parser.add_argument("--which", default="latest", choices=("best", "latest"))
    args = parser.parse_args()
    result = walk(args.run_dir, args.robots, args.which)
    print(json.dumps(result))
    ok = result["mean_forward_m"] >= result["target_m"] and result["fell"] == 0
    print(f"stroke {result['stroke_m']:g} m: {result['mean_forward_m']:.2f} m forward on average "
          f"(worst {result['min_forward_m']:.2f} m), {result['fell']}/{result['robots']} fell; "
          f"target ≥ {result['target_m']:.1f} m without falling: {'met' if ok else 'not met'}")


if __name__ == "__main__":
    main()
