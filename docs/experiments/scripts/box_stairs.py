"""Do the stairs' falls come from the height field's edges? The ladder's stairs runs, once on the
height field and once on the same stairs built of boxes (vertical risers, exact edges).

    python docs/experiments/scripts/box_stairs.py RUN_DIR [--runs 10] [--cases stairs_up:1,stairs_down:1]

The protocol's rollout (`protocol.rollout`: the run's body and task, the ladder's tiling of that
level, the protocol's commands) twice per case. In the box version the physics loses the height
field (moved 100 m down) and gains the centre tile's stairs as boxes: each ring of the pyramid is
four boxes whose tops are that ring's height, each riser vertical at the middle of the height
field's one-cell ramp, and beyond the tile a floor at the tile border's height. The policy's
height scan, the rewards and the base height still read the height field, which differs from the
boxes by at most half a grid cell across each riser. The robots' contacts with the terrain (the
fall sensor among them) count every box. Only the centre tile is built, so a fall counts here
only while the base is on it (within 4 m of its centre); runs that leave it are counted apart.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import parse_cases, run as run_main  # noqa: E402
from morphbench import robot_names as names  # noqa: E402
from morphbench import rundir  # noqa: E402
from morphbench.errors import MorphbenchError  # noqa: E402
from morphbench.terrain import generators  # noqa: E402

STAIRS = ("stairs_up", "stairs_down")
FLOOR_HALF_SIDE_M = 30.0
"""Half side of the floor around the tile: farther than a run of 20 s at 1 m/s can walk."""
BOX_BOTTOM_BELOW_M = 0.5
"""Every box reaches this far below the lowest step, so no foot can get under one."""


def stair_rings(params: generators.Stairs, geometry: generators.TileGeometry) -> list[tuple[float, float, float]]:
    """(inner, outer) Chebyshev radii [m] and the height of each ring of a stairs tile, the platform
    first; the generator's heights, with each riser at the middle of its ramp cell."""
    step_m = generators.stair_step_m(params, geometry)
    res, half_platform = geometry.resolution_m, geometry.platform_m / 2
    steps = int(np.floor((geometry.size_m / 2 - half_platform) / step_m + 1e-9))
    sign = -1.0 if params.up else 1.0
    rings, inner = [], 0.0
    for j in range(steps + 1):
        outer = half_platform + j * step_m + res / 2 if j < steps else FLOOR_HALF_SIDE_M
        rings.append((inner, outer, sign * params.step_height_m * (steps - j)))
        inner = outer
    return rings


def add_box_stairs(spec: mujoco.MjSpec, centre_xy: np.ndarray, rings, friction: float) -> None:
    bottom = min(h for _, _, h in rings) - BOX_BOTTOM_BELOW_M
    contact = dict(contype=0, conaffinity=1, condim=3, friction=[friction, 0.005, 0.0001])
    cx, cy = centre_xy
    for index, (inner, outer, top) in enumerate(rings):
        half_height, z = (top - bottom) / 2, (top + bottom) / 2
        if inner == 0.0:
            spec.worldbody.add_geom(name=f"stairs_{index}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                    size=[outer, outer, half_height], pos=[cx, cy, z], **contact)
            continue
        band, middle = (outer - inner) / 2, (outer + inner) / 2
        for side, (dx, dy, sx, sy) in enumerate([(0, middle, outer, band), (0, -middle, outer, band),
                                                  (middle, 0, band, inner), (-middle, 0, band, inner)]):
            spec.worldbody.add_geom(name=f"stairs_{index}_{side}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                    size=[sx, sy, half_height], pos=[cx + dx, cy + dy, z], **contact)


def use_box_stairs(kind: str, level: int) -> None:
    """Every task scene this process builds gets the centre tile's stairs as boxes."""
    geometry = generators.evaluation_geometry(kind)
    rings = stair_rings(generators.level_params(kind, level), geometry)

    def boxed(morphology, terrain, *args, **kwargs):
        spec = task_spec(morphology, terrain, *args, **kwargs)
        field = next(g for g in spec.geoms if g.name == names.TERRAIN_GEOM)
        field.pos = [field.pos[0], field.pos[1], field.pos[2] - 100.0]  # out of reach, still the terrain geom
        origins = terrain.spawn_origins_m
        centre = origins[origins.shape[0] // 2, origins.shape[1] // 2, :2]
        add_box_stairs(spec, centre, rings, friction=float(field.friction[0]))
        for sensor in spec.sensors:
            if sensor.type == mujoco.mjtSensor.mjSENS_CONTACT:
                sensor.reftype, sensor.refname = mujoco.mjtObj.mjOBJ_BODY, "world"  # every static geom
        return spec

    import morphbench.env.scene as scene

    task_spec = scene.task_spec
    scene.task_spec = boxed


def outcome(data: dict) -> tuple[int, int, int, list[float]]:
    """Runs fallen on the centre tile, fallen anywhere, left the tile upright, and the fall times [s]."""
    origins = data["env"].terrain.spawn_origins_m
    centre = origins[origins.shape[0] // 2, origins.shape[1] // 2, :2]
    half_tile = data["env"].terrain.geometry.size_m / 2
    away = np.abs(data["qpos"][:, :, :2] - centre).max(axis=-1) >= half_tile  # [T, runs]
    fell = data["fell"]
    first_fall = np.where(fell.any(0), fell.argmax(0), fell.shape[0])
    first_away = np.where(away.any(0), away.argmax(0), away.shape[0])
    on_tile = int(((first_fall < first_away) & fell.any(0)).sum())
    left = int((first_away < first_fall).sum())
    times = sorted(round(float(t) * data["dt"], 1) for t in first_fall[fell.any(0)])
    return on_tile, int(fell.any(0).sum()), left, times


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--cases", default="stairs_up:1,stairs_down:1")
    parser.add_argument("--boxes", action="store_true", help="the box stairs only (one process per terrain)")
    args = parser.parse_args()
    cases = parse_cases(args.cases, STAIRS)
    if args.boxes and len(cases) != 1:
        raise MorphbenchError("--boxes takes one case: the boxes replace every scene this process builds.")
    run = rundir.read_run(args.run)
    from morphbench.evaluate.protocol import rollout, run_task
    from morphbench.train.policy import load_policy

    policy = load_policy(run, "latest")
    if args.boxes:
        use_box_stairs(*cases[0])
    ground = "boxes" if args.boxes else "height field"
    for kind, level in cases:
        data = rollout(policy, run.body, kind, args.runs, 20.0, 0, run_task(run), level)
        on_tile, anywhere, left, times = outcome(data)
        print(f"{args.run}: {kind} level {level} on {ground}: fell on the centre tile {on_tile} of {args.runs} "
              f"(anywhere {anywhere}, at {', '.join(f'{t:g}' for t in times)} s); left the tile upright {left}",
              flush=True)


if __name__ == "__main__":
    run_main(main)
