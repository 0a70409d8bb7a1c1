"""Spheres the size of Spot's foot set down on flat ground: a plane against a flat patch of a
height field (0.1 m training grid, 2.5 cm stairs grid), in MuJoCo C and MJX.

    python docs/experiments/scripts/heightfield_rest.py [--spheres 40] [--seconds 2]

Each sphere (r 0.036 m, free joint) starts touching the ground at rest; on a plane it stays
where it is. Printed per ground: the share of spheres that rolled more than 1 mm, the median and
largest roll, and the largest tilt of a contact normal from vertical at the end. The height field
has a raised corner far from the spheres, so its elevation range is not zero, as on the map.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from morphbench.terrain.maps import HeightField, attach_to_spec

FOOT_RADIUS_M = 0.036
GROUND_M = 0.2
TIMESTEP_S = 0.005


def scene(resolution_m: float | None, spheres: int, seed: int = 0) -> mujoco.MjModel:
    """None: a plane at GROUND_M; else an 8 m height field, flat at GROUND_M but for one raised corner."""
    spec = mujoco.MjSpec()
    spec.option.timestep = TIMESTEP_S
    if resolution_m is None:
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 0.1], pos=[0, 0, GROUND_M])
    else:
        cells = round(8 / resolution_m) + 1
        heights = np.full((cells, cells), GROUND_M, np.float32)
        heights[:3, :3] = GROUND_M + 0.35
        attach_to_spec(spec, HeightField(heights, resolution_m, (-4.0, -4.0)))
    rng = np.random.default_rng(seed)
    # On a 0.5 m grid, jittered: no two spheres touch.
    cells = [(x, y) for x in np.arange(-2.5, 2.5, 0.5) for y in np.arange(-2.5, 2.5, 0.5)]
    for i in rng.permutation(len(cells))[:spheres]:
        x, y = np.asarray(cells[i]) + rng.uniform(-0.2, 0.2, 2)
        body = spec.worldbody.add_body(pos=[x, y, GROUND_M + FOOT_RADIUS_M])
        body.add_freejoint()
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[FOOT_RADIUS_M, 0, 0], mass=2.0,
                      friction=[0.3, 0.005, 0.0001])
    return spec.compile()


def summary(model: mujoco.MjModel, qpos: np.ndarray, tilts_deg: np.ndarray) -> str:
    start = model.body_pos[1:, :2]
    roll = np.linalg.norm(qpos.reshape(-1, 7)[:, :2] - start, axis=1) * 1000
    return (f"rolled > 1 mm: {np.mean(roll > 1):4.0%}  median {np.median(roll):5.1f} mm  largest {roll.max():5.0f} mm  "
            f"normal tilt up to {tilts_deg.max() if tilts_deg.size else 0:4.1f}°")


def run_c(model: mujoco.MjModel, steps: int) -> str:
    data = mujoco.MjData(model)
    for _ in range(steps):
        mujoco.mj_step(model, data)
    tilts = np.degrees(np.arccos(np.clip([abs(c.frame[2]) for c in data.contact[:data.ncon]], 0, 1)))
    return summary(model, data.qpos, np.asarray(tilts))


def run_mjx(model: mujoco.MjModel, steps: int) -> str:
    import jax
    from mujoco import mjx

    device_model = mjx.put_model(model)
    step = jax.jit(lambda d: jax.lax.fori_loop(0, steps, lambda _, x: mjx.step(device_model, x), d))
    data = step(mjx.make_data(device_model))
    frames = np.asarray(data._impl.contact.frame if hasattr(data, "_impl") else data.contact.frame)
    distance = np.asarray(data._impl.contact.dist if hasattr(data, "_impl") else data.contact.dist)
    active = distance < 0
    tilts = np.degrees(np.arccos(np.clip(np.abs(frames[active][:, 0, 2]), 0, 1)))
    return summary(model, np.asarray(data.qpos), tilts)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--spheres", type=int, default=40)
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--no-mjx", action="store_true")
    args = parser.parse_args()
    steps = round(args.seconds / TIMESTEP_S)
    for resolution in (None, 0.1, 0.025):
        model = scene(resolution, args.spheres)
        ground = "plane" if resolution is None else f"height field, {resolution * 100:g} cm grid"
        print(f"{ground:28s} MuJoCo C  {run_c(model, steps)}", flush=True)
        if not args.no_mjx:
            print(f"{ground:28s} MJX       {run_mjx(model, steps)}", flush=True)


if __name__ == "__main__":
    main()
