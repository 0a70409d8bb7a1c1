"""How a policy's feet move on flat ground: how high each foot lifts, and how fast a foot in
stance slides.

    python docs/experiments/scripts/foot_slip.py RUN_DIR [--runs 4] [--speed 0.3,0.5]

The protocol's rollout on flat ground (`protocol.rollout`, the run's body and task, 20 s) with
straight-ahead commands only (vx drawn from --speed, no sideways or turning part). Over the second
half of each run it prints, per foot, the highest lift of its sphere above the ground (its 90th
percentile and maximum, mean over runs) and, replayed in MuJoCo C (`mj_forward` on each logged
state), the mid-stance slip: the horizontal speed of the foot sphere's material point at the
contact (centre velocity + ω × lever arm), at control steps where that foot touches the ground at
this step and at the ones before and after (so landings and lift-offs are left out), beside the
contact's tangential-to-normal force ratio (`mj_contactForce`). A foot that grips slides at
about zero; with Coulomb friction it can only slide at the cone's edge, |Ft|/Fn = μ.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import run as run_main  # noqa: E402
from morphbench import rundir  # noqa: E402
from morphbench.errors import MorphbenchError  # noqa: E402

FEET = ("fl", "fr", "hl", "hr")


def straight_task(task: tuple, speed: tuple[float, float]) -> tuple:
    """The run's task with straight-ahead commands at `speed` [m/s] only."""
    changed = {"commands.vx_mps": speed, "commands.vy_mps": (0.0, 0.0), "commands.wz_radps": (0.0, 0.0),
               "commands.heading_share": 0.0}
    return tuple(sorted({**dict(task), **changed}.items()))


def stance_slip(model, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per step and robot and foot [T, runs, 4]: the contact point's horizontal speed [m/s] (NaN where
    the foot does not touch) and |Ft|/Fn."""
    import mujoco

    data = mujoco.MjData(model)
    feet = [model.geom(f"{foot}_foot").id for foot in FEET]
    slip = np.full(qpos.shape[:2] + (4,), np.nan)
    ratio = np.full_like(slip, np.nan)
    velocity, force = np.zeros(6), np.zeros(6)
    for t in range(qpos.shape[0]):
        for r in range(qpos.shape[1]):
            data.qpos[:], data.qvel[:] = qpos[t, r], qvel[t, r]
            mujoco.mj_forward(model, data)
            for i in range(data.ncon):
                contact = data.contact[i]
                for k, geom in enumerate(feet):
                    if geom in (contact.geom1, contact.geom2) and np.isnan(slip[t, r, k]):
                        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_GEOM, geom, velocity, 0)
                        point = velocity[3:] + np.cross(velocity[:3], contact.pos - data.geom_xpos[geom])
                        slip[t, r, k] = np.hypot(point[0], point[1])
                        mujoco.mj_contactForce(model, data, i, force)
                        ratio[t, r, k] = np.hypot(force[1], force[2]) / max(force[0], 1e-9)
    return slip, ratio


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run")
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--speed", default="0.3,0.5", help="range of the forward command [m/s]")
    args = parser.parse_args()
    low, high = (float(x) for x in args.speed.split(","))
    if not (0 < low <= high) or args.runs < 1:
        raise MorphbenchError("--speed takes LOW,HIGH with 0 < LOW <= HIGH, and --runs at least 1.")
    run = rundir.read_run(args.run)
    from morphbench.env.scene import task_spec
    from morphbench.evaluate.protocol import rollout, run_task
    from morphbench.train.policy import load_policy

    data = rollout(load_policy(run, "latest"), run.body, "flat", args.runs, 20.0, 0,
                   straight_task(run_task(run), (low, high)), None)
    half = data["qpos"].shape[0] // 2
    radius = run.body.foot_radius_m
    lift = data["foot_pos"][half:, :, :, 2] - radius  # the sphere's lowest point above the plane
    speed = np.hypot(data["qvel"][half:, :, 0], data["qvel"][half:, :, 1])
    print(f"{args.run}: forward {low:g}-{high:g} m/s, {args.runs} runs; body speed {speed.mean():.2f} m/s; "
          f"fell {int(data['fell'].any(axis=0).sum())} of {args.runs}")
    model = task_spec(run.body, data["env"].terrain).compile()
    slip, ratio = stance_slip(model, data["qpos"][half:], data["qvel"][half:])
    touching = ~np.isnan(slip)
    mid = np.zeros_like(touching)
    mid[1:-1] = touching[1:-1] & touching[:-2] & touching[2:]
    for k, foot in enumerate(FEET):
        s, q = slip[..., k][mid[..., k]], ratio[..., k][mid[..., k]]
        slips = (f"mid-stance slip median {np.median(s):.3f} m/s (p90 {np.percentile(s, 90):.3f}), |Ft|/Fn median "
                 f"{np.median(q):.2f}" if s.size else "never in mid-stance")
        print(f"  {foot}: lift p90 {100 * np.percentile(lift[..., k], 90, axis=0).mean():.1f} cm, max "
              f"{100 * lift[..., k].max(axis=0).mean():.1f} cm; in contact {touching[..., k].mean():.0%} of steps; {slips}")
    s = slip[mid]
    print(f"  all feet: mid-stance slip median {np.median(s):.3f} m/s, share under 2 cm/s {np.mean(s < 0.02):.0%}")


if __name__ == "__main__":
    run_main(main)
