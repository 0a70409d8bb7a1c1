"""The observation, declared once as named parts; its vector, noise and size derive from it.

| part | size | content (units before scaling) |
| --- | --- | --- |
| command | 3 | commanded vx, vy [m/s], ωz [rad/s] in the base yaw frame |
| joint_pos | n | joint positions minus the home pose [rad, m for slides] |
| joint_vel | n | joint velocities [rad/s, m/s] |
| last_action | n | the previous action, in [−1, 1] |
| gravity | 3 | unit gravity direction in the base frame |
| base_lin_vel | 3 | base linear velocity in the base frame [m/s] |
| base_ang_vel | 3 | base angular velocity in the base frame [rad/s] |
| heights | 231 | clip(base z − ground − 0.5 m, −1, 1) on the 21 × 11 scan [m] |

With n = 16 joints: 3 + 3·16 + 9 + 231 = 291; with n = 12: 279 (the paper's sizes).

With an asymmetric critic (`PPOConfig.privileged_critic`) the value network's parts follow,
named `critic_…`: the parts above that carry noise, without it, then the robot's world,
`critic_friction` (ground friction coefficient) and `critic_added_mass` (kg added to the base,
× 0.2). The policy reads only the vector's first `policy_size` entries.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from morphbench.env.config import NoiseConfig, TaskConfig
from morphbench.terrain.scan import ScanGrid


@dataclasses.dataclass(frozen=True)
class ObservationPart:
    name: str
    size: int
    scale: float
    """Multiplies the (noisy) value."""
    noise: float
    """Uniform noise amplitude in the part's units, before scaling (0: noise-free)."""
    offset_noise: float = 0.0
    """Amplitude of one uniform offset shared by all the part's elements, drawn every step (0: none)."""


def observation_parts(num_joints: int, config: TaskConfig,
                      privileged_critic: bool = False) -> tuple[ObservationPart, ...]:
    scales = dict(config.observation_scales)
    noise: NoiseConfig = config.noise
    sizes_and_noise = (
        ("command", 3, 0.0),
        ("joint_pos", num_joints, noise.joint_pos_rad),
        ("joint_vel", num_joints, noise.joint_vel_radps),
        ("last_action", num_joints, 0.0),
        ("gravity", 3, noise.gravity),
        ("base_lin_vel", 3, noise.lin_vel_mps),
        ("base_ang_vel", 3, noise.ang_vel_radps),
        ("heights", ScanGrid().size, noise.height_m),
    )
    offsets = {"heights": noise.height_offset_m}
    policy_parts = tuple(
        ObservationPart(name, size, scales[name], amplitude if noise.enabled else 0.0,
                        offsets.get(name, 0.0) if noise.enabled else 0.0)
        for name, size, amplitude in sizes_and_noise
    )
    if not privileged_critic:
        return policy_parts
    clean = tuple(ObservationPart(CRITIC + part.name, part.size, part.scale, 0.0) for part in policy_parts
                  if part.name not in ("command", "last_action"))
    world = (ObservationPart(CRITIC + "friction", 1, 1.0, 0.0), ObservationPart(CRITIC + "added_mass", 1, 0.2, 0.0))
    return policy_parts + clean + world


CRITIC = "critic_"
"""The prefix of the parts only the value network reads."""


def observation_size(parts: tuple[ObservationPart, ...]) -> int:
    return sum(part.size for part in parts)


def policy_size(parts: tuple[ObservationPart, ...]) -> int:
    """The policy's inputs: the parts before the critic's."""
    return sum(part.size for part in parts if not part.name.startswith(CRITIC))


def part_slices(parts: tuple[ObservationPart, ...]) -> dict[str, slice]:
    """Where each part sits in the vector (for analysis and tests, never for the task logic)."""
    slices, start = {}, 0
    for part in parts:
        slices[part.name] = slice(start, start + part.size)
        start += part.size
    return slices


def assemble(parts: tuple[ObservationPart, ...], values: dict[str, jax.Array], rng: jax.Array) -> jax.Array:
    """Concatenate the parts in declared order, each with its noise and scale."""
    keys = jax.random.split(rng, len(parts))
    pieces = []
    for part, key in zip(parts, keys):
        value = jnp.reshape(values[part.name], (part.size,))
        if part.noise > 0:
            value = value + part.noise * jax.random.uniform(key, (part.size,), minval=-1.0, maxval=1.0)
        if part.offset_noise > 0:
            # fold_in: the per-element draw above stays what it was without an offset.
            offset_key = jax.random.fold_in(key, 1)
            value = value + part.offset_noise * jax.random.uniform(offset_key, (), minval=-1.0, maxval=1.0)
        pieces.append(part.scale * value)
    return jnp.concatenate(pieces)
