"""How high a foot can rise within the action range: the kinematic bound on the steps a policy can climb.

Usage: python docs/experiments/scripts/foot_reach.py [--strokes 0,0.15] [--scales 0.25,0.35,0.5,0.75,1.0]

For each body and action range ±s rad about the home pose, the front-left foot's highest rise
above its home height over a 41 × 41 grid of hip-flexion and knee targets in [−s, s] (clipped to
the joint limits), the base held at its home pose; a slide is set to the shorter end of its range
(the slides' range is the whole stroke at the presets' `slide_action_scale_fraction` of 0.5). The
body's pitch on a staircase adds to this; the bound is on a level base.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from morphbench.model import compile_model
from morphbench.morphology import Morphology


def highest_rise_m(stroke_m: float, scale_rad: float, grid: int = 41) -> tuple[float, float, float]:
    """(rise [m], hip-flexion offset [rad], knee offset [rad]) of the highest foot position."""
    model = compile_model(Morphology(stroke_m))
    data = mujoco.MjData(model)
    home = model.key("home").qpos.copy()
    site = model.site("fl_foot_site").id
    data.qpos[:] = home
    mujoco.mj_kinematics(model, data)
    home_z = data.site_xpos[site, 2]
    joints = {suffix: model.joint(f"fl_{suffix}") for suffix in ("hy", "kn")}
    qpos = home.copy()
    if stroke_m > 0:
        slide = model.joint("fl_ext")
        low, high = model.jnt_range[slide.id]
        qpos[slide.qposadr[0]] = low if abs(low) < abs(high) else high
    best = (-np.inf, 0.0, 0.0)
    for hip in np.linspace(-scale_rad, scale_rad, grid):
        for knee in np.linspace(-scale_rad, scale_rad, grid):
            for joint, offset in ((joints["hy"], hip), (joints["kn"], knee)):
                qpos[joint.qposadr[0]] = np.clip(home[joint.qposadr[0]] + offset, *model.jnt_range[joint.id])
            data.qpos[:] = qpos
            mujoco.mj_kinematics(model, data)
            rise = data.site_xpos[site, 2] - home_z
            if rise > best[0]:
                best = (float(rise), float(hip), float(knee))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strokes", default="0,0.15")
    parser.add_argument("--scales", default="0.25,0.35,0.5,0.75,1.0")
    args = parser.parse_args()
    print("| stroke | action range | highest foot rise | at hip flexion, knee offsets |")
    print("| --- | --- | --- | --- |")
    for stroke in (float(s) for s in args.strokes.split(",")):
        for scale in (float(s) for s in args.scales.split(",")):
            rise, hip, knee = highest_rise_m(stroke, scale)
            print(f"| {stroke:g} m | ±{scale:g} rad | {100 * rise:.1f} cm | {hip:+.2f}, {knee:+.2f} rad |", flush=True)


if __name__ == "__main__":
    main()
