"""The locomotion task's settings: frozen dataclasses whose defaults follow the paper.

Where the paper is silent (reward scales, σ, command ranges, noise, desired height) the values
follow Rudin et al. 2021 (legged_gym); docs/task.md gives every choice with its reason. Seconds
become control steps in one place, `TaskConfig.steps`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from morphbench.errors import MorphbenchError
from morphbench.terrain.generators import TRAINING_KINDS

BACKENDS = ("auto", "mjx", "mujoco", "warp")
"""Physics engines of the task: MJX, MuJoCo C, MuJoCo Warp (through MJX), or auto (MJX on a GPU,
else MuJoCo C)."""


@dataclasses.dataclass(frozen=True)
class CommandConfig:
    """Velocity commands, sampled uniformly at every episode start."""

    vx_mps: tuple[float, float] = (-1.0, 1.0)
    """Forward velocity range, base yaw frame [m/s]."""
    vy_mps: tuple[float, float] = (-0.5, 0.5)
    """Sideways velocity range [m/s]."""
    wz_radps: tuple[float, float] = (-1.0, 1.0)
    """Yaw-rate range [rad/s]."""
    resample_s: float | None = 10.0
    """Draw a new command every this many seconds within an episode; None keeps one per episode."""
    zero_probability: float = 0.1
    """Share of commands that are zero, so the robot learns to stand on command (MuJoCo Playground)."""
    dead_band_mps: float = 0.2
    """A planar command slower than this becomes zero (legged_gym): too slow to walk, so stand."""
    heading_share: float = 0.0
    """Share of commands whose yaw rate steers to a random heading instead of staying fixed
    (legged_gym's heading command): ωz = clip(heading_gain_per_s × heading error, wz range). A fixed
    yaw rate walks a circle, and the curriculum judges displacement."""
    heading_gain_per_s: float = 0.5
    """ωz per radian of heading error (legged_gym)."""


@dataclasses.dataclass(frozen=True)
class NoiseConfig:
    """Uniform measurement noise, ± these amplitudes in SI units (legged_gym's, noise level 1)."""

    enabled: bool = True
    joint_pos_rad: float = 0.01
    """Also used in metres for the slide joints."""
    joint_vel_radps: float = 1.5
    lin_vel_mps: float = 0.1
    ang_vel_radps: float = 0.2
    gravity: float = 0.05
    """On the unit gravity vector in the base frame."""
    height_m: float = 0.1
    height_offset_m: float = 0.0
    """One offset added to every point of the height scan, drawn every step: the scan's level is
    then no exact height sensor. On a plane, where every point reads the base height, a policy
    trained without it fell when its whole scan read 5 mm too high (docs/learning.md)."""


@dataclasses.dataclass(frozen=True)
class RandomizationConfig:
    """The paper's domain randomisation (section III-D)."""

    enabled: bool = True
    friction: tuple[float, float] = (0.3, 1.25)
    """Ground friction coefficient, drawn per episode."""
    base_mass_delta_kg: tuple[float, float] = (-5.0, 5.0)
    """Added to the base's mass, drawn per episode."""
    variants: int = 32
    """Size of the fixed pool of (friction, mass) pairs an episode draws from: MuJoCo C needs one
    MjModel per pair, so the pool is finite; MJX uses the same pool so both backends agree."""
    push_interval_s: float = 15.0
    push_max_mps: float = 1.0
    """Each push adds a horizontal base velocity of uniform size up to this, in a random direction."""


@dataclasses.dataclass(frozen=True)
class CurriculumConfig:
    """The terrain curriculum of Rudin et al. 2021."""

    initial_max_level: int = 5
    """New robots start on levels 1..initial_max_level."""
    promote_fraction_of_tile: float = 0.5
    """Promoted when it walked farther than this fraction of a tile's side (4 m of 8 m)."""
    demote_fraction_of_command: float = 0.5
    """Demoted when it fell, or walked less than this fraction of a perfect tracker's displacement
    under the same commands. legged_gym compares with the commanded speed × the episode, which
    under fixed yaw-rate commands (circles) demotes even a perfect tracker in 55% of episodes
    (docs/benchmarks.md, "Can a perfect tracker climb the curriculum?")."""
    kinds: tuple[str, ...] = TRAINING_KINDS
    """The map's terrain columns (the paper's five); one kind, e.g. ("smooth_slope",), makes a
    curriculum of that kind alone."""
    stairs_tread_m: float | None = None
    """Tread of the training stairs [m]: None, the paper's (0.05 → 0.3 m with the level, so that on
    the 0.1 m grid levels 1–5 are 14–39° ladders of 0.1 m treads); a number, that tread at every
    level, as legged_gym holds 0.31 m. The ladder's stairs follow the run's (docs/terrain.md)."""
    flat_level_zero: bool = False
    """A row of flat tiles below level 1 in every column: a robot demoted from level 1 walks on
    flat ground until it crosses 4 m there, as legged_gym's lowest level is nearly flat for every
    family. Without it the stairs' level 1 (5 cm steps) is the floor, and a policy that fails there
    practises no flat walking after the warm-up. On in the terrain preset: over three seeds per
    body none of 576 walking robots fell, where without it plain Spot lost its flat gait in 2 of
    3; plain Spot climbs the slopes a level or two less (docs/experiments/2026-12-25-flat-level-zero.md)."""


@dataclasses.dataclass(frozen=True)
class RewardScales:
    """Weight of each reward term (per second: the env multiplies by the control step).

    Set a weight to 0 to switch a term off; terms never depend on each other's weights. Every
    preset trains with these: the paper's terms, weighted so that, at the initial policy's
    spread, the penalties cost about a third of what tracking earns (docs/learning.md). With
    legged_gym's weights they cost five times more and the robot learned to stand.
    """

    tracking_lin_vel: float = 1.5
    tracking_ang_vel: float = 0.8
    """Tracking weighs 1.5 / 0.8 (MuJoCo Playground) rather than the paper's 1.0 / 0.5: with the
    lighter pair the quick preset walked with one seed and stood with another (docs/learning.md,
    X6 against X7)."""
    base_height: float = -10.0
    orientation: float = -1.0
    lin_vel_z: float = -0.5
    ang_vel_xy: float = -0.02
    torques: float = -0.01
    """On Σ (τ_i / τ_max_i)²: normalised by each actuator's limit so newton and newton-metre
    actuators count alike."""
    action_rate: float = -0.01
    collision: float = -0.25
    feet_air_time: float = 0.1
    feet_swing_height: float = 0.0
    """Off in every preset. Charges each touch-down by (peak / target − 1)², where peak is how high
    the foot's sphere rose above the ground under it during the flight (MuJoCo Playground's
    feet_height); the terrain policies shuffle with 3–5 cm lifts (docs/learning.md)."""
    feet_clearance: float = 0.0
    """Off in every preset. Charges Σ |clearance − target| × √(horizontal foot speed) at every step
    (MuJoCo Playground's feet_clearance)."""


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """Everything the locomotion task needs beyond the robot and the terrain."""

    control_dt_s: float = 0.02
    """Policy period: 50 Hz. The physics step comes from the model (5 ms): 4 substeps."""
    episode_length_s: float = 20.0
    action_scale_rad: float = 0.25
    """Revolute targets are home ± this × action."""
    slide_action_scale_fraction: float = 0.5
    """Slide targets are home ± this × stroke × action: ±1 spans the whole stroke from mid-stroke."""
    tracking_sigma: float = 0.5
    """σ of exp(−‖v − v*‖² / σ²) [m/s, rad/s]; σ² = 0.25 as in legged_gym."""
    desired_base_height_m: float = 0.47
    """Above the mean ground height under the scan; Spot stands at 0.47–0.48 m on its home pose."""
    feet_air_time_target_s: float = 0.1
    """Flights longer than this are rewarded, shorter ones charged (MuJoCo Playground's Spot;
    legged_gym's 0.5 s charged Spot's natural trot)."""
    feet_air_time_min_s: float = 0.06
    """A touch-down ends a flight only if the foot was off the ground this long (3 control steps):
    shorter gaps are contact flicker of a standing foot, not steps."""
    feet_swing_height_target_m: float = 0.1
    """The swing height that `rewards.feet_swing_height` and `rewards.feet_clearance` ask for: the
    foot sphere's lowest point above the ground under it [m]."""
    height_obs_offset_m: float = 0.5
    """The scan is observed as clip(base z − ground − offset, −1, 1) (legged_gym)."""
    blow_up_velocity: float = 100.0
    """A generalised velocity beyond this (m/s or rad/s), or a NaN, ends the episode at once."""
    clip_reward_at_zero: bool = True
    """legged_gym's only_positive_rewards: early in training, penalties outweigh tracking, and an
    unclipped return would teach the robot to fall early to stop them."""
    auto_reset: bool = True
    """Reset finished episodes inside step (on for training, off for evaluation)."""
    spawn_at_centre: bool = False
    """Start every episode at the centre tile's platform, facing a random way (evaluation)."""
    terrain_level: int = 12
    """Level of a single-kind training terrain (`terrain=KIND`); the curriculum ignores it."""
    terrain_seed: int = 0
    observation_scales: tuple[tuple[str, float], ...] = (
        ("command", 1.0),
        ("joint_pos", 1.0),
        ("joint_vel", 0.05),
        ("last_action", 1.0),
        ("gravity", 1.0),
        ("base_lin_vel", 2.0),
        ("base_ang_vel", 0.25),
        ("heights", 5.0),
    )
    """legged_gym's observation scales."""
    commands: CommandConfig = CommandConfig()
    noise: NoiseConfig = NoiseConfig()
    randomization: RandomizationConfig = RandomizationConfig()
    curriculum: CurriculumConfig = CurriculumConfig()
    rewards: RewardScales = RewardScales()

    def steps(self, seconds: float) -> int:
        """Seconds as whole control steps: the one place where this conversion happens."""
        return max(1, round(seconds / self.control_dt_s))

    def substeps(self, physics_dt_s: float) -> int:
        substeps = round(self.control_dt_s / physics_dt_s)
        if substeps < 1 or not math.isclose(substeps * physics_dt_s, self.control_dt_s, rel_tol=1e-6):
            raise MorphbenchError(
                f"The control step {self.control_dt_s:g} s is not a whole number of "
                f"{physics_dt_s:g} s physics steps."
            )
        return substeps


def apply_overrides(config: Any, overrides: dict[str, Any], _prefix: str = "") -> Any:
    """Return a copy of a frozen config with `name` or `section.name` fields replaced.

    Each value is checked against the field's type (`morphbench.validate.setting`): a count must
    be whole, a number finite, a flag true or false, and a section cannot become a number.
    """
    from morphbench import validate

    for key, value in overrides.items():
        head, _, rest = key.partition(".")
        fields = {f.name for f in dataclasses.fields(config)}
        if head not in fields:
            raise MorphbenchError(
                f"Unknown setting {_prefix + key!r} for {type(config).__name__}; "
                f"known: {', '.join(sorted(fields))}."
            )
        current = getattr(config, head)
        if rest:
            if not dataclasses.is_dataclass(current):
                raise MorphbenchError(f"Unknown setting {_prefix + key!r}: {_prefix + head!r} has no fields.")
            value = apply_overrides(current, {rest: value}, f"{_prefix}{head}.")
        else:
            value = validate.setting(current, validate.field_types(type(config))[head], value, _prefix + key)
        config = dataclasses.replace(config, **{head: value})
    return config


def _range(low_high: tuple[float, float], what: str, minimum: float | None = None) -> None:
    low, high = low_high
    if low > high or (minimum is not None and low < minimum):
        bound = f" and at least {minimum:g}" if minimum is not None else ""
        raise MorphbenchError(f"The range {what} must run from low to high{bound}, got {list(low_high)}.")


def check_task(config: TaskConfig) -> TaskConfig:
    """Ranges the types cannot say: positive durations and scales, ordered ranges, probabilities."""
    from morphbench import validate

    for name in ("control_dt_s", "episode_length_s", "action_scale_rad", "slide_action_scale_fraction",
                 "tracking_sigma", "blow_up_velocity", "feet_swing_height_target_m"):
        validate.positive(getattr(config, name), f"setting task.{name}")
    for name in ("feet_air_time_target_s", "feet_air_time_min_s", "desired_base_height_m"):
        validate.number(getattr(config, name), f"setting task.{name}", 0.0)
    validate.number(config.terrain_level, "setting task.terrain_level", 1, 12)
    validate.seed(config.terrain_seed, "setting task.terrain_seed")
    if config.curriculum.stairs_tread_m is not None:
        validate.positive(config.curriculum.stairs_tread_m, "setting task.curriculum.stairs_tread_m")
    names = [name for name, _ in config.observation_scales]
    parts = [name for name, _ in TaskConfig.observation_scales]
    if sorted(names) != sorted(parts):
        raise MorphbenchError(f"setting task.observation_scales must give one scale for each of {', '.join(parts)}.")
    for name, scale in config.observation_scales:
        validate.number(scale, f"observation scale of {name}")
    c = config.commands
    _range(c.vx_mps, "task.commands.vx_mps")
    _range(c.vy_mps, "task.commands.vy_mps")
    _range(c.wz_radps, "task.commands.wz_radps")
    if c.resample_s is not None:
        validate.positive(c.resample_s, "setting task.commands.resample_s")
    validate.number(c.zero_probability, "setting task.commands.zero_probability", 0.0, 1.0)
    validate.number(c.dead_band_mps, "setting task.commands.dead_band_mps", 0.0)
    validate.number(c.heading_share, "setting task.commands.heading_share", 0.0, 1.0)
    validate.positive(c.heading_gain_per_s, "setting task.commands.heading_gain_per_s")
    for f in dataclasses.fields(NoiseConfig):
        if f.name != "enabled":
            validate.number(getattr(config.noise, f.name), f"setting task.noise.{f.name}", 0.0)
    r = config.randomization
    _range(r.friction, "task.randomization.friction", minimum=0.0)
    _range(r.base_mass_delta_kg, "task.randomization.base_mass_delta_kg")
    validate.count(r.variants, "setting task.randomization.variants", 1, 100_000)
    validate.positive(r.push_interval_s, "setting task.randomization.push_interval_s")
    validate.number(r.push_max_mps, "setting task.randomization.push_max_mps", 0.0)
    validate.number(config.curriculum.initial_max_level, "setting task.curriculum.initial_max_level", 1, 12)
    for name in ("promote_fraction_of_tile", "demote_fraction_of_command"):
        validate.number(getattr(config.curriculum, name), f"setting task.curriculum.{name}", 0.0)
    kinds = config.curriculum.kinds
    if not kinds or len(set(kinds)) != len(kinds) or not set(kinds) <= set(TRAINING_KINDS):
        raise MorphbenchError(f"setting task.curriculum.kinds must name each terrain at most once, from "
                              f"{', '.join(TRAINING_KINDS)}; got {list(kinds)}.")
    return config
