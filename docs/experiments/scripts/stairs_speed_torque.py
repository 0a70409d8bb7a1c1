"""Are the stairs' falls the commands' speed or the hips' torque? The protocol's rollout on the
ladder's tilings, as trained, with the command ranges scaled, and with the hips' torque limits
scaled (the same policy, not retrained).

    python docs/experiments/scripts/stairs_speed_torque.py RUN_DIR [--runs 10] \
        [--cases stairs_up:1,stairs_down:1,flat:0] [--command-scale 0.5] [--hip-scale 2] [--forward 0.3,0.5]

For each case (KIND:LEVEL, level 0 = the paper's evaluation difficulty) prints the runs fallen and,
over the steps before each run's fall, the share of steps at which each kind of joint (hip
abduction hx, hip flexion hy, knee kn, slide ext) presses its torque limit (within 1%).
`--command-scale s` multiplies the training ranges of vx, vy and ωz, from which the protocol draws
its commands. `--hip-scale s` multiplies the hx and hy force limits of the robot model (45 N·m,
xacro/spot.urdf.xacro) for this process only. `--forward LOW,HIGH` commands straight ahead only,
vx drawn from LOW..HIGH m/s, no sideways or turning part ([skating feet](../2026-12-25-skating-feet.md)).
It also prints how far each run got from its start (the platform's edge is at 1 m).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "benchmarks"))  # harness.py is there
from harness import parse_cases, run as run_main  # noqa: E402
from morphbench import rundir  # noqa: E402
from morphbench.errors import MorphbenchError  # noqa: E402
from morphbench.terrain import generators  # noqa: E402

HIP_SUFFIXES = ("_hx", "_hy")
SATURATED = 0.99
"""A joint presses its limit when |force| is at least this share of it."""


def scale_hip_limits(scale: float) -> None:
    """Every robot model this process builds gets its hips' force limits times `scale`."""
    import morphbench.env.scene as scene

    build_spec = scene.build_spec

    def scaled(*args, **kwargs):
        spec = build_spec(*args, **kwargs)
        for actuator in spec.actuators:
            if actuator.name.endswith(HIP_SUFFIXES):
                actuator.forcerange = np.asarray(actuator.forcerange) * scale
        return spec

    scene.build_spec = scaled


def scaled_commands(task: tuple, scale: float) -> tuple:
    from morphbench.env.config import CommandConfig

    defaults = CommandConfig()
    ranges = {f"commands.{name}": getattr(defaults, name) for name in ("vx_mps", "vy_mps", "wz_radps")}
    ranges.update({k: v for k, v in task if k in ranges})
    changed = {k: tuple(scale * x for x in v) for k, v in ranges.items()}
    return tuple(sorted({**dict(task), **changed}.items()))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--cases", default="stairs_up:1,stairs_down:1")
    parser.add_argument("--command-scale", type=float, default=1.0)
    parser.add_argument("--hip-scale", type=float, default=1.0)
    parser.add_argument("--forward", help="LOW,HIGH: straight-ahead commands only [m/s]")
    args = parser.parse_args()
    cases = parse_cases(args.cases, generators.TRAINING_KINDS, generators.ALL_KINDS)
    if not (args.command_scale > 0 and args.hip_scale > 0):
        raise MorphbenchError("--command-scale and --hip-scale must be positive.")
    run = rundir.read_run(args.run)
    from morphbench.evaluate.protocol import rollout, run_task
    from morphbench.train.policy import load_policy

    if args.hip_scale != 1.0:
        scale_hip_limits(args.hip_scale)
    task = run_task(run) if args.command_scale == 1.0 else scaled_commands(run_task(run), args.command_scale)
    if args.forward:
        from foot_slip import straight_task  # beside this script

        low, high = (float(x) for x in args.forward.split(","))
        task = straight_task(task, (low, high))
    policy = load_policy(run, "latest")
    print(f"{args.run}: commands ×{args.command_scale:g}, hip limits ×{args.hip_scale:g}, {args.runs} runs × 20 s")
    for kind, level in cases:
        data = rollout(policy, run.body, kind, args.runs, 20.0, 0, task, level or None)
        limit = data["env"].layout.effort_limit
        upright = ~np.maximum.accumulate(data["fell"], axis=0)  # [T, runs]: before the fall
        pressed = (np.abs(data["force"]) >= SATURATED * limit)[upright]  # [steps, actuators]
        joints = ("hx", "hy", "kn", "ext") if limit.size == 16 else ("hx", "hy", "kn")
        shares = ", ".join(f"{name} {100 * pressed[:, i::len(joints)].mean():.1f}%" for i, name in enumerate(joints))
        speed = np.hypot(*data["command"][0, :, :2].T)
        xy = data["qpos"][..., :2]
        reach = np.linalg.norm(xy - xy[0], axis=-1).max(axis=0)
        print(f"  {kind} level {level or 'paper'}: fell {int(data['fell'].any(axis=0).sum())} of {args.runs} "
              f"(first commands {speed.min():.2f}-{speed.max():.2f} m/s); at the torque limit: {shares}; "
              f"hip limit {limit[0]:.0f} N·m; farthest from the start [m]: {' '.join(f'{d:.1f}' for d in reach)}",
              flush=True)


if __name__ == "__main__":
    run_main(main)
