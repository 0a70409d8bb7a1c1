"""How fast standing feet creep under a steady sideways push, with the model's contact options and
with stiffer ones.

    python docs/experiments/scripts/contact_creep.py [--stroke 0] [--push 0.1]

Plain Spot (or a stroke) stands on the flat task scene at its home pose, its joints held by the PD
drives at the home targets. After 1 s a horizontal force of --push × its weight acts on the base;
from 2 s to 3 s the feet's mean horizontal speed is measured. With Coulomb friction (μ = 1 on the
nominal ground) a push of a tenth of the weight moves no foot; MuJoCo's soft friction lets a foot
creep at a speed that grows with the tangential force. Each line is one set of options (cone,
impratio, solver iterations, one impedance for every contact), 5 ms physics step.
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from morphbench import robot_names as names
from morphbench.env.build import make_terrain
from morphbench.env.config import TaskConfig
from morphbench.env.scene import build_task_model
from morphbench.morphology import Morphology

OPTIONS = {
    "the model's (pyramidal, impratio 1, 4 iterations)": {},
    "pyramidal, 50 iterations": {"iterations": 50},
    "elliptic, impratio 1": {"cone": mujoco.mjtCone.mjCONE_ELLIPTIC},
    "elliptic, impratio 10": {"cone": mujoco.mjtCone.mjCONE_ELLIPTIC, "impratio": 10.0},
    "elliptic, impratio 100": {"cone": mujoco.mjtCone.mjCONE_ELLIPTIC, "impratio": 100.0},
    "pyramidal, solimp 0.99-0.999": {"solimp": [0.99, 0.999, 0.001, 0.5, 2.0]},
}


def creep_mps(model: mujoco.MjModel, push: float) -> float:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME_KEYFRAME).id)
    base = model.body(names.BASE_BODY).id
    weight = model.body_subtreemass[base] * 9.81
    feet = [model.geom(f"{leg}_foot").id for leg in ("fl", "fr", "hl", "hr")]
    steps = int(round(3.0 / model.opt.timestep))
    start = None
    for step in range(steps):
        t = step * model.opt.timestep
        data.xfrc_applied[base, 1] = push * weight if t >= 1.0 else 0.0
        if t >= 2.0 and start is None:
            start = data.geom_xpos[feet, :2].copy()
        mujoco.mj_step(model, data)
    return float(np.linalg.norm(data.geom_xpos[feet, :2] - start, axis=1).mean() / 1.0)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--stroke", type=float, default=0.0)
    parser.add_argument("--push", type=float, default=0.1, help="sideways force on the base, in body weights")
    args = parser.parse_args()
    terrain, _ = make_terrain("flat", TaskConfig())
    print(f"stroke {args.stroke:g} m, push {args.push:g} × weight: the feet's creep from 2 s to 3 s")
    for label, options in OPTIONS.items():
        model = build_task_model(Morphology(args.stroke), terrain)
        for name, value in options.items():
            if name == "solimp":
                model.opt.o_solimp[:] = value
                model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_OVERRIDE
            else:
                setattr(model.opt, name, value)
        print(f"  {label:<50} {1000 * creep_mps(model, args.push):7.1f} mm/s", flush=True)


if __name__ == "__main__":
    main()
