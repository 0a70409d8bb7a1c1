"""The prepared GPU check: run as is on a GPU machine, one table back.

Usage: python benchmarks/gpu.py [--robots 2048,4096,8192] [--iterations 20] [--backends mjx,warp]
                                [--strokes 0,0.15] [--steps 50] [--out gpu.md]

1. Env steps/s of the curriculum task (the paper's training map, height scan, every reward term,
   randomisation, auto-reset) for each GPU engine (MJX's own, and MuJoCo Warp through MJX, which
   needs `pip install -e ".[warp]"`) and robot count: jitted, vmapped `env.step`
   with random actions, after one compiled warm-up step.
2. The paper preset (`--preset paper`: 2,048 robots, [512, 256, 128] networks, adaptive KL) for
   each stroke for `--iterations` iterations, with its env steps/s including PPO (from the run's
   metrics.csv, first iteration excluded: it compiles).

Everything prints as one Markdown table (and goes to --out). Offline: it needs only the installed
package, which `benchmarks/gpu_wheels.sh` carries as wheels to a machine with no package index
(`download` where there is one, `run` there). On a CPU it runs too, with small counts, to check
the script itself:

    python benchmarks/gpu.py --robots 16 --iterations 2 --steps 5 --strokes 0 \
        --set ppo.num_envs=16 --set ppo.unroll_length=4

(the MJX engine compiles for minutes on a CPU and steps far slower than the C engine there).
"""

from __future__ import annotations

import argparse
import csv
import platform
import tempfile
import time
from pathlib import Path

import jax


def task_steps_per_s(backend: str, robots: int, steps: int, stroke_m: float) -> float:
    import morphbench
    from env_throughput import env_steps_per_s  # the same timing as the CPU benchmark (benchmarks/)

    env = morphbench.make_env(stroke_m, "curriculum", backend, seed=0, robots=robots)
    return env_steps_per_s(env, robots, steps)


def training_steps_per_s(backend: str, stroke_m: float, iterations: int, settings: list[str]) -> tuple[float, float, int]:
    """(env steps/s including PPO after the first iteration, wall seconds of the whole run, robots)."""
    from morphbench.train.config import parse_setting, resolve_config
    from morphbench.train.runner import train

    config = resolve_config("paper", {"iterations": iterations, **dict(parse_setting(s) for s in settings)})
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        train(stroke_m, config, Path(folder) / "run", backend=backend, print_fn=lambda _: None)
        wall = time.perf_counter() - start
        with (Path(folder) / "run" / "metrics.csv").open() as handle:
            rows = list(csv.DictReader(handle))
    later = rows[1:] or rows
    seconds = float(later[-1]["wall_s"]) - (float(rows[0]["wall_s"]) if len(rows) > 1 else 0.0)
    steps = int(later[-1]["env_steps"]) - (int(rows[0]["env_steps"]) if len(rows) > 1 else 0)
    return steps / seconds, wall, config.ppo.num_envs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", default="2048,4096,8192")
    parser.add_argument("--backends", default="mjx,warp", help="GPU engines to compare (mjx, warp)")
    parser.add_argument("--strokes", default="0,0.15")
    parser.add_argument("--steps", type=int, default=50, help="env steps timed per robot count")
    parser.add_argument("--iterations", type=int, default=20, help="PPO iterations of the paper preset per stroke")
    parser.add_argument("--set", action="append", default=[], help="a change to the paper preset (CPU checks)")
    parser.add_argument("--out", default=None, help="also write the table to this Markdown file")
    args = parser.parse_args()
    devices = ", ".join(f"{d.platform}:{d.device_kind}" for d in jax.devices())
    strokes = [float(s) for s in args.strokes.split(",")]
    lines = [f"Devices: {devices}; host {platform.processor() or platform.machine()}; jax {jax.__version__}", "",
             "| what | engine | stroke | robots | env steps/s |", "| --- | --- | --- | --- | --- |"]
    for backend in args.backends.split(","):
        for robots in (int(r) for r in args.robots.split(",")):
            for stroke in strokes:
                rate = task_steps_per_s(backend, robots, args.steps, stroke)
                lines.append(f"| task env.step, curriculum | {backend} | {stroke:g} | {robots:,} | {rate:,.0f} |")
                print(lines[-1], flush=True)
        for stroke in strokes:
            rate, wall, robots = training_steps_per_s(backend, stroke, args.iterations, args.set)
            lines.append(f"| paper preset, {args.iterations} iterations incl. PPO ({wall:.0f} s with compile) "
                         f"| {backend} | {stroke:g} | {robots:,} | {rate:,.0f} |")
            print(lines[-1], flush=True)
    table = "\n".join(lines) + "\n"
    print(table)
    if args.out:
        Path(args.out).write_text(table)


if __name__ == "__main__":
    main()
