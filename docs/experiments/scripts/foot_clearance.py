"""How high a policy lifts its feet on flat ground: the peak of each flight above the standing foot.

    python docs/experiments/scripts/foot_clearance.py RUN_DIR [RUN_DIR ...]

Eight robots, the deterministic policy (latest checkpoint), commanded 0.8 m/s forward for 8 s on
the evaluation's flat ground; the first 2 s are left out. A flight is a run of control steps in
which the foot's contact sensor reads nothing; its height is the foot's highest z in the flight
minus the median z of feet in contact.
"""

import sys

import jax
import jax.numpy as jnp
import numpy as np

from morphbench import rundir
from morphbench.evaluate.protocol import evaluation_env, run_task
from morphbench.train.policy import load_policy

ROBOTS, STEPS, SKIPPED, SPEED_MPS = 8, 400, 100, 0.8


def flights(run_dir: str) -> tuple[np.ndarray, np.ndarray]:
    """(peak height of every flight [m], length of every flight [control steps])."""
    run = rundir.read_run(run_dir)
    env, reset, step, _ = evaluation_env(run.body, "flat", 0, run_task(run))
    policy = load_policy(run, "latest")
    state = reset(jax.random.split(jax.random.PRNGKey(0), ROBOTS))
    state = env.set_command(state, jnp.tile(jnp.array([SPEED_MPS, 0.0, 0.0]), (ROBOTS, 1)))
    heights, contacts = [], []
    for _ in range(STEPS):
        state = step(state, policy(state.obs))
        sensors = np.asarray(state.pipeline_state.sensordata)
        heights.append(sensors[:, env.layout.foot_pos_adr[:, 2]])
        contacts.append(sensors[:, env.layout.foot_contact_adr] > 0)
    z, touching = np.array(heights)[SKIPPED:], np.array(contacts)[SKIPPED:]
    standing = np.median(z[touching])
    peaks, lengths = [], []
    for robot in range(ROBOTS):
        for foot in range(4):
            start = None
            for t, in_air in enumerate(~touching[:, robot, foot]):
                if in_air and start is None:
                    start = t
                elif not in_air and start is not None:
                    peaks.append(z[start:t, robot, foot].max() - standing)
                    lengths.append(t - start)
                    start = None
    return np.array(peaks), np.array(lengths)


if __name__ == "__main__":
    for run_dir in sys.argv[1:]:
        peaks, lengths = flights(run_dir)
        dt = 0.02
        print(f"{run_dir}: {len(peaks)} flights; peak height median {np.median(peaks):.3f} m "
              f"(25th {np.percentile(peaks, 25):.3f}, 75th {np.percentile(peaks, 75):.3f}, max {peaks.max():.3f}); "
              f"flight median {np.median(lengths) * dt:.2f} s; "
              f"{len(peaks) / (ROBOTS * 4 * (STEPS - SKIPPED) * dt):.1f} touch-downs per foot per s")
