"""Can a perfect tracker climb the terrain curriculum under the task's commands?

The curriculum promotes a robot whose displacement over an episode exceeds half a tile (4 m).
Displacement is a straight line; a fixed yaw-rate command walks a circle. legged_gym's rule (the
task's until 2026-12-18) demotes a robot that covered less than half of its commanded path's
length; the task's rule (`morphbench.env.curriculum.next_level`) compares with half of a perfect
tracker's displacement. This script draws the task's own commands (`LocomotionEnv._sample_command`,
`_sample_heading`, `_steer`) for many robots, moves each exactly as commanded for one 20 s episode
(resampling every 10 s), and prints the share promoted and demoted under both rules, for each
heading share given.

    python docs/experiments/scripts/curriculum_commands.py            # heading shares 0 and 1
    python docs/experiments/scripts/curriculum_commands.py 0 0.5 1
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

import morphbench
from morphbench.env import kinematics
from morphbench.env.curriculum import commanded_step, next_level

ROBOTS = 20_000


def outcome(heading_share: float, seed: int = 0) -> dict[str, float]:
    env = morphbench.make_env(0.0, "curriculum", "mujoco", **{"commands.heading_share": heading_share})
    config = env.config
    dt, steps = config.control_dt_s, config.steps(config.episode_length_s)
    resample = config.steps(config.commands.resample_s)

    def draw(key):
        command_key, heading_key = jax.random.split(key)
        target, follow = env._sample_heading(heading_key)
        return env._sample_command(command_key), target, follow

    def episode(key):
        yaw_key, key = jax.random.split(key)
        yaw = jax.random.uniform(yaw_key, (), minval=-jnp.pi, maxval=jnp.pi)

        def step(carry, t):
            xy, yaw, path, command, target, follow, key = carry
            key, draw_key = jax.random.split(key)
            fresh = draw(draw_key)
            new = t % resample == 0
            command, target, follow = (jnp.where(new, a, b) for a, b in zip(fresh, (command, target, follow)))
            command = env._steer(command, target, follow, kinematics.yaw_quat(yaw))
            xy_next, yaw_next = commanded_step(xy, yaw, command, dt)  # the task's own perfect tracker
            return (xy_next, yaw_next, path + jnp.linalg.norm(command[:2]) * dt, command, target, follow, key), None

        start = (jnp.zeros(2), yaw, 0.0, jnp.zeros(3), 0.0, False, key)
        xy, _, commanded, *_ = jax.lax.scan(step, start, jnp.arange(steps))[0]
        return jnp.linalg.norm(xy), commanded

    walked, commanded = jax.jit(jax.vmap(episode))(jax.random.split(jax.random.PRNGKey(seed), ROBOTS))
    promote_m = config.curriculum.promote_fraction_of_tile * env.terrain.geometry.size_m
    fraction = config.curriculum.demote_fraction_of_command
    level = 5  # a middle level, so that neither end of the map clips a move
    levels = next_level(jnp.full(ROBOTS, level), walked, walked, jnp.zeros(ROBOTS, bool), promote_m, fraction,
                        env.terrain.shape[0], jax.random.PRNGKey(0))
    by_arc = (walked < fraction * commanded) & ~(walked > promote_m)
    return {"promoted": float((levels > level).mean()), "demoted": float((levels < level).mean()),
            "demoted_by_arc": float(by_arc.mean()),
            "displacement_m": float(walked.mean()), "commanded_m": float(commanded.mean())}


def main(shares: list[float]) -> None:
    print(f"a perfect tracker, {ROBOTS:,} robots, one 20 s episode each, the task's commands")
    print("| heading share | promoted | demoted (the task's rule: a perfect tracker's displacement) | demoted by "
          "legged_gym's rule (the commanded path's length) | mean displacement | mean commanded path |")
    print("| --- | --- | --- | --- | --- | --- |")
    for share in shares:
        o = outcome(share)
        print(f"| {share:g} | {o['promoted']:.0%} | {o['demoted']:.0%} | {o['demoted_by_arc']:.0%} | "
              f"{o['displacement_m']:.2f} m | {o['commanded_m']:.2f} m |")


if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or [0.0, 1.0])
