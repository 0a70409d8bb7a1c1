"""Reward terms: pure functions of one step's quantities, each returning its raw value.

Weights live in `RewardScales`; `total_reward` multiplies weight × control dt, sums and returns
every weighted term for logging as `reward/<name>`. A term never reads or changes another's state.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

from morphbench.env.config import RewardScales


class RewardInputs(NamedTuple):
    command: jax.Array  # [3] vx, vy [m/s], ωz [rad/s]
    base_lin_vel: jax.Array  # [3] base frame [m/s]
    base_ang_vel: jax.Array  # [3] base frame [rad/s]
    gravity: jax.Array  # [3] unit gravity direction in the base frame
    base_height_m: jax.Array  # [] base z above the mean ground under the scan
    normalised_force: jax.Array  # [nu] actuator force / its limit
    action: jax.Array  # [nu]
    last_action: jax.Array  # [nu]
    leg_contacts: jax.Array  # [8] thigh and shank contact counts ([12] with the rods of a slide)
    first_contact: jax.Array  # [4] bool: the foot touched down this step after a flight of feet_air_time_min_s
    air_time_s: jax.Array  # [4] how long each foot had been in the air before this step
    swing_peak_m: jax.Array  # [4] each foot's highest clearance above the ground in its flight so far
    landed: jax.Array  # [4] bool: the foot touched down this step, after a flight of any length
    foot_clearance_m: jax.Array  # [4] the foot sphere's lowest point above the ground under it
    foot_speed_mps: jax.Array  # [4] each foot's horizontal speed over the last control step
    tracking_sigma: float
    desired_base_height_m: float
    air_time_target_s: float
    swing_height_target_m: float


def tracking_lin_vel(x: RewardInputs) -> jax.Array:
    error = jnp.sum(jnp.square(x.command[:2] - x.base_lin_vel[:2]))
    return jnp.exp(-error / x.tracking_sigma**2)


def tracking_ang_vel(x: RewardInputs) -> jax.Array:
    error = jnp.square(x.command[2] - x.base_ang_vel[2])
    return jnp.exp(-error / x.tracking_sigma**2)


def base_height(x: RewardInputs) -> jax.Array:
    return jnp.square(x.base_height_m - x.desired_base_height_m)


def orientation(x: RewardInputs) -> jax.Array:
    """Roll and pitch: the horizontal part of gravity in the base frame (yaw is free)."""
    return jnp.sum(jnp.square(x.gravity[:2]))


def lin_vel_z(x: RewardInputs) -> jax.Array:
    return jnp.square(x.base_lin_vel[2])


def ang_vel_xy(x: RewardInputs) -> jax.Array:
    return jnp.sum(jnp.square(x.base_ang_vel[:2]))


def torques(x: RewardInputs) -> jax.Array:
    return jnp.sum(jnp.square(x.normalised_force))


def action_rate(x: RewardInputs) -> jax.Array:
    return jnp.sum(jnp.square(x.action - x.last_action))


def collision(x: RewardInputs) -> jax.Array:
    return jnp.sum((x.leg_contacts > 0).astype(jnp.float32))


def feet_air_time(x: RewardInputs) -> jax.Array:
    """Rudin et al.: reward each touch-down by its air time beyond the target, when asked to move."""
    reward = jnp.sum((x.air_time_s - x.air_time_target_s) * x.first_contact)
    return reward * (jnp.linalg.norm(x.command[:2]) > 0.1)


def feet_swing_height(x: RewardInputs) -> jax.Array:
    """MuJoCo Playground: charge each touch-down by how far its flight's peak missed the target
    (a shuffle of 3 cm costs 0.49), when asked to move. Every flight counts: with the air-time
    term's 0.06 s minimum the policies learned to fly for 0.04 s and were never charged."""
    miss = jnp.square(x.swing_peak_m / x.swing_height_target_m - 1.0)
    return jnp.sum(miss * x.landed) * (jnp.linalg.norm(x.command[:2]) > 0.1)


def feet_clearance(x: RewardInputs) -> jax.Array:
    """MuJoCo Playground: a foot that moves sideways pays for every cm it is off the swing height,
    so swinging low, dragging and slipping cost and a planted foot does not."""
    return jnp.sum(jnp.abs(x.foot_clearance_m - x.swing_height_target_m) * jnp.sqrt(x.foot_speed_mps))


REWARD_TERMS: dict[str, Callable[[RewardInputs], jax.Array]] = {
    "tracking_lin_vel": tracking_lin_vel,
    "tracking_ang_vel": tracking_ang_vel,
    "base_height": base_height,
    "orientation": orientation,
    "lin_vel_z": lin_vel_z,
    "ang_vel_xy": ang_vel_xy,
    "torques": torques,
    "action_rate": action_rate,
    "collision": collision,
    "feet_air_time": feet_air_time,
    "feet_swing_height": feet_swing_height,
    "feet_clearance": feet_clearance,
}
assert set(REWARD_TERMS) == {f.name for f in dataclasses.fields(RewardScales)}


def total_reward(
    inputs: RewardInputs, scales: RewardScales, dt_s: float, clip_at_zero: bool
) -> tuple[jax.Array, dict[str, jax.Array]]:
    weighted = {
        name: term(inputs) * getattr(scales, name) * dt_s
        for name, term in REWARD_TERMS.items()
        if getattr(scales, name) != 0.0
    }
    total = sum(weighted.values(), jnp.zeros(()))
    if clip_at_zero:
        total = jnp.maximum(total, 0.0)
    return total, weighted
