"""What touches the ground before a fall: the protocol's runs on one terrain, replayed contact by contact.

    python docs/experiments/scripts/stairs_falls.py RUN_DIR [--terrain stairs_up] [--level 2]

Runs the evaluation's rollout (`protocol.rollout`, the run's body and task, 5 runs × 20 s), then
for every run that fell puts its states of the last 1.5 s into MuJoCo C (`mj_forward`) and prints
which robot geoms other than the feet touched the terrain, from when, and on what: a tread (contact normal within 30° of
vertical) or a riser / block side. Also where the fall was: the base's Chebyshev distance from
the nearest tile centre (the platform's edge is at 1 m, the tile's at 4 m), its roll and pitch.
"""

from __future__ import annotations

import argparse
import collections

import mujoco
import numpy as np

from morphbench import rundir
from morphbench.env.scene import task_spec
from morphbench.evaluate.protocol import rollout, run_task
from morphbench.train.policy import load_policy


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("run")
    parser.add_argument("--terrain", default="stairs_up")
    parser.add_argument("--level", type=int, default=2)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    run = rundir.read_run(args.run)
    level = None if args.level == 0 else args.level
    data = rollout(load_policy(run, "latest"), run.body, args.terrain, args.runs, 20.0, 0, run_task(run), level)
    env, dt = data["env"], data["dt"]
    model = task_spec(run.body, env.terrain).compile()
    state = mujoco.MjData(model)
    tile = env.terrain.geometry.size_m
    centres = env.terrain.spawn_origins_m.reshape(-1, 3)[:, :2]
    floor = {i for i in range(model.ngeom) if model.geom_bodyid[i] == 0}
    name = lambda g: mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
    print(f"{args.run}: {args.terrain} level {args.level or 'paper'}, tile {tile:g} m")
    for r in range(args.runs):
        falls = np.flatnonzero(data["fell"][:, r])
        if not len(falls):
            print(f"  run {r}: stood 20 s")
            continue
        end = int(falls[0])
        qpos = data["qpos"][:, r]
        xy = qpos[end, :2]
        nearest = centres[np.argmin(np.abs(centres - xy).max(axis=1))]
        where = np.abs(xy - nearest).max()
        touches = collections.OrderedDict()
        for t in range(max(0, end - round(1.5 / dt)), end + 1):
            state.qpos[:] = qpos[t]
            mujoco.mj_forward(model, state)
            for c in state.contact[:state.ncon]:
                g1, g2 = int(c.geom1), int(c.geom2)
                if (g1 in floor) == (g2 in floor):
                    continue
                robot = g2 if g1 in floor else g1
                normal_z = abs(c.frame[2])
                label = name(robot)
                kind = "tread" if normal_z > np.cos(np.radians(30)) else "riser"
                if "foot" not in label:
                    touches.setdefault((label, kind), round((t - end) * dt, 2))
        w, x, y, z = qpos[end, 3:7]
        roll = np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
        pitch = np.degrees(np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)))
        command = data["command"][end, r]
        print(f"  run {r}: fell at {(end + 1) * dt:5.2f} s, {where:.2f} m from its tile's centre, "
              f"roll {roll:+.0f}°, pitch {pitch:+.0f}°, asked ({command[0]:+.2f}, {command[1]:+.2f}, {command[2]:+.2f})")
        for (label, kind), when in touches.items():
            print(f"      {label} on a {kind} from {when:+.2f} s")


if __name__ == "__main__":
    main()
