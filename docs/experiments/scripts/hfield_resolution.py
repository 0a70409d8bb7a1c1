"""What a finer height field costs MuJoCo C on the stairs: contacts and physics steps per second.

Usage: python docs/experiments/scripts/hfield_resolution.py [--resolutions 0.1,0.05,0.025] [--kind stairs_up] [--bodies 150]

For each grid spacing: the evaluation tiling of `--kind` built at that spacing (vertical risers need
a fine grid: at 0.1 m each riser is a 0.1 m ramp), and `--bodies` free spheres of Spot's foot
radius dropped at random over the centre tile; after they settle, 400 steps of 5 ms are timed.
A sphere gets one contact per height-field prism it overlaps, so the contact count grows with
the inverse square of the spacing, and the solver's work with it.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import run  # noqa: E402
from morphbench.morphology import PLAIN_SPOT
from morphbench.terrain.generators import TileGeometry
from morphbench.terrain.maps import attach_to_spec, evaluation_map


def measure(kind: str, resolution_m: float, bodies: int, steps: int = 400) -> dict:
    terrain = evaluation_map(kind, geometry=TileGeometry(resolution_m=resolution_m))
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.005
    attach_to_spec(spec, terrain.heightfield)
    rng = np.random.default_rng(0)
    for _ in range(bodies):
        body = spec.worldbody.add_body(pos=[rng.uniform(-3.5, 3.5), rng.uniform(-3.5, 3.5), 0.4])
        body.add_freejoint()
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[PLAIN_SPOT.foot_radius_m, 0, 0], mass=1.0,
                      contype=1, conaffinity=0)
    model = spec.compile()
    data = mujoco.MjData(model)
    for _ in range(100):  # let them land
        mujoco.mj_step(model, data)
    contacts = 0
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
        contacts += data.ncon
    seconds = time.perf_counter() - start
    return {"resolution_m": resolution_m, "vertices": terrain.heightfield.heights_m.size,
            "megabytes": terrain.heightfield.nbytes / 1e6, "steps_per_s": steps / seconds,
            "contacts_per_body": contacts / steps / bodies}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--resolutions", default="0.1,0.05,0.025")
    parser.add_argument("--kind", default="stairs_up")
    parser.add_argument("--bodies", type=int, default=150)
    args = parser.parse_args()
    rows = [measure(args.kind, float(r), args.bodies) for r in args.resolutions.split(",")]
    base = rows[0]
    print(f"eval:{args.kind}, {args.bodies} free spheres of radius {PLAIN_SPOT.foot_radius_m} m, 5 ms steps, MuJoCo C")
    print("| grid spacing | vertices | heights | contacts per sphere | steps/s | relative |")
    print("| --- | --- | --- | --- | --- | --- |")
    for row in rows:
        print(f"| {row['resolution_m']:g} m | {row['vertices']:,} | {row['megabytes']:.0f} MB | "
              f"{row['contacts_per_body']:.1f} | {row['steps_per_s']:.0f} | {row['steps_per_s'] / base['steps_per_s']:.2f} |")


if __name__ == "__main__":
    run(main)
