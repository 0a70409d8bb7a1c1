"""The PPO recipe (the paper's Table I) and the presets that size it for a machine.

One recipe trains every morphology; `recipe_hash` hashes every learning setting, so a sweep can
prove its variants were trained the same way. Only the observation and action sizes may differ.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Any

from morphbench.env.config import TaskConfig, apply_overrides, check_task
from morphbench.errors import MorphbenchError


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """Brax PPO settings. Defaults are the paper's Table I; the rest follow rsl_rl/legged_gym."""

    num_envs: int = 2048
    """Robots simulated in parallel (Table I: 2048)."""
    unroll_length: int = 24
    """Steps per robot per iteration (batch 2048 × 24)."""
    num_minibatches: int = 4
    """Minibatch 2048 × 6 = a quarter of the batch."""
    num_updates_per_batch: int = 5
    """Learning epochs."""
    entropy_cost: float = 0.01
    discounting: float = 0.99
    gae_lambda: float = 0.95
    learning_rate_schedule: str = "adaptive_kl"
    """'adaptive_kl' (the paper: rsl_rl's schedule, ×1.5 or ÷1.5 per minibatch towards desired_kl)
    or 'constant' (learning_rate throughout)."""
    desired_kl: float = 0.01
    """Target of the adaptive learning rate."""
    learning_rate: float = 1e-3
    """Initial learning rate (rsl_rl); the whole run's with the constant schedule."""
    min_learning_rate: float = 1e-5
    max_learning_rate: float = 1e-2
    clipping_epsilon: float = 0.2
    """rsl_rl's clip (the paper is silent)."""
    value_loss_coefficient: float = 1.0
    max_grad_norm: float = 1.0
    policy_hidden_layers: tuple[int, ...] = (512, 256, 128)
    value_hidden_layers: tuple[int, ...] = (512, 256, 128)
    activation: str = "elu"
    normalize_observations: bool = True
    scan_weights_start_at_zero: bool = False
    """Both networks' first-layer weights from the height scan start at zero instead of random.
    Trained on a plane, every scan point reads the same, so only the sum of those weights ever
    learns; the rest stay random and answer any terrain with noise (docs/learning.md)."""
    action_std: str = "network"
    """Where the tanh-normal policy's spread comes from: 'network' (Brax's default: a second
    output of the policy network, so it differs from state to state; about 0.69 before the tanh at
    the start, whatever initial_action_std says) or 'parameter' (one learned spread per action,
    the same in every state, starting at initial_action_std, as rsl_rl's policy)."""
    initial_action_std: float = 0.7
    """The spread before the tanh at the start, with action_std='parameter'."""
    privileged_critic: bool = False
    """An asymmetric critic: the value network also reads the state without noise (joints,
    gravity, base velocities, the height scan) and the robot's world (ground friction, mass added
    to the base), appended to the observation in training; the policy reads the paper's
    observation alone, so it runs wherever the plain one does (docs/learning.md)."""

    @property
    def batch_size(self) -> int:
        """Brax's batch_size: trajectories per minibatch."""
        return self.num_envs // self.num_minibatches

    @property
    def env_steps_per_iteration(self) -> int:
        return self.num_envs * self.unroll_length


@dataclasses.dataclass(frozen=True)
class WarmupStage:
    """A first stage on easier ground: the run's first `iterations` train there, the rest on the
    run's own terrain. Walking is learned on a plane in minutes; on the curriculum map from the
    start it is learned slowly or not at all (docs/learning.md)."""

    iterations: int = 0
    """Iterations of the warm-up, counted in the run's `iterations` (0: no warm-up)."""
    terrain: str = "flat"
    task_overrides: tuple[tuple[str, Any], ...] = ()
    """TaskConfig changes during the warm-up, as (dotted name, value) pairs."""
    scan_spread_m: float = 0.1
    """At the switch, both networks' first-layer weights from the height scan are set to zero
    and the scan's observation spread to this [m of ground]: a plane taught those weights nothing,
    and its statistics would read a 10 cm step as many standard deviations."""
    num_envs: int = 0
    """Robots during the warm-up (0: the run's `ppo.num_envs`), so that the map can take more robots
    per iteration than the quick recipe the warm-up is."""


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """One training run: the recipe, its length, where it trains, and the task's overrides."""

    preset: str
    ppo: PPOConfig
    iterations: int
    """PPO iterations; env steps = iterations × num_envs × unroll_length."""
    terrain: str = "curriculum"
    task_overrides: tuple[tuple[str, Any], ...] = ()
    """TaskConfig changes, as (dotted name, value) pairs."""
    checkpoint_every: int = 10
    """Iterations between checkpoints: a killed run loses at most this much work."""
    warmup: WarmupStage = WarmupStage()

    def stage_ppo(self, warming_up: bool) -> PPOConfig:
        """The PPO settings of one stage: the warm-up may run fewer robots than the run's own stage."""
        if warming_up and self.warmup.num_envs:
            return dataclasses.replace(self.ppo, num_envs=self.warmup.num_envs)
        return self.ppo

    @property
    def num_timesteps(self) -> int:
        warmup = self.warmup.iterations
        return (warmup * self.stage_ppo(True).env_steps_per_iteration
                + (self.iterations - warmup) * self.ppo.env_steps_per_iteration)


LEARNING_RATE_SCHEDULES = ("adaptive_kl", "constant")
ACTION_STD_SOURCES = ("network", "parameter")
ACTIVATION_NAMES = ("elu", "swish", "relu", "tanh")

CPU_PPO = PPOConfig(num_envs=256, unroll_length=24, policy_hidden_layers=(128, 128),
                    value_hidden_layers=(128, 128), entropy_cost=0.001, discounting=0.97,
                    learning_rate_schedule="constant", learning_rate=3e-4, action_std="parameter")
"""The CPU presets' PPO (`quick`, `terrain`); why each setting differs from Table I is beside `quick`."""
FLAT_TASK = (("noise.height_m", 0.0),)
"""The task on flat ground: there the 231 scan points all read the base height, and their
independent noise made 79% of the observation pure noise, with which the quick budget did not walk."""

PRESETS: dict[str, TrainConfig] = {
    # Table I on the curriculum, for a GPU: 1500 iterations as in legged_gym (≈ 74 M env steps).
    "paper": TrainConfig(preset="paper", ppo=PPOConfig(), iterations=1500),
    # Sized for a 2-core CPU (docs/learning.md): flat ground, smaller networks, and 256 robots, so
    # that the 4.9 M env steps it affords buy 800 PPO iterations rather than 100 at the paper's
    # 2048. A constant learning rate and a small entropy cost let the spread narrow; the paper's 0.01 holds it at 0.7. One
    # learned spread per action (not one per state) learns faster and walks more precisely. A
    # discount of 0.97 (MuJoCo Playground's; a 0.7 s horizon instead of 2 s) leaves the robots
    # standing for fewer iterations on every seed tried. A [128, 128] value network instead of
    # [256, 256] walks sooner on every seed tried and makes PPO's update, half of each iteration,
    # about 40% cheaper (one of six final walking benchmarks missed a target).
    "quick": TrainConfig(
        preset="quick",
        ppo=CPU_PPO,
        iterations=800,  # ≈ 4.9 M env steps (docs/benchmarks.md: its time on each host)
        terrain="flat",
        task_overrides=FLAT_TASK,
        checkpoint_every=10,
    ),
    # The paper's curriculum map on a 2-core CPU (docs/learning.md, "The terrain preset"): the quick
    # recipe's 800 flat iterations first, then the map with every paper term, the scan's noise and
    # the randomisation; half the commands steer to a heading, so robots walk straight far enough
    # to be promoted. ≈ 24.6 M env steps in all, under the CPU budget of 40 M (its time on each
    # host: docs/benchmarks.md).
    "terrain": TrainConfig(
        preset="terrain",
        ppo=CPU_PPO,
        iterations=4000,
        terrain="curriculum",
        # A flat row below level 1 (flat_level_zero): without it plain Spot lost its flat gait on the map in 2 of 3 seeds.
        task_overrides=(("commands.heading_share", 0.5), ("curriculum.flat_level_zero", True)),
        checkpoint_every=10,
        warmup=WarmupStage(iterations=800, terrain="flat", task_overrides=FLAT_TASK),
    ),
    # Every artefact in seconds of training on a CPU: for tests and CI, learns nothing useful.
    "smoke": TrainConfig(
        preset="smoke",
        ppo=PPOConfig(num_envs=32, unroll_length=8, num_minibatches=2, num_updates_per_batch=2,
                      policy_hidden_layers=(32, 32), value_hidden_layers=(32, 32)),
        iterations=6,
        terrain="flat",
        checkpoint_every=2,
    ),
}


def resolve_config(preset: str, settings: dict[str, Any] | None = None) -> TrainConfig:
    """A preset with `--set key=value` changes: `iterations=20`, `ppo.num_envs=256`, `task.noise.enabled=false`
    (the run's own stage), `warmup.task.noise.enabled=false` (its warm-up)."""
    if preset not in PRESETS:
        raise MorphbenchError(f"Unknown preset {preset!r}; choose one of {', '.join(PRESETS)}.")
    config = PRESETS[preset]
    task = dict(config.task_overrides)
    warmup_task = dict(config.warmup.task_overrides)
    plain = {}
    for key, value in (settings or {}).items():
        if key in ("preset", "task_overrides", "warmup.task_overrides"):
            raise MorphbenchError(f"{key!r} is not a setting: choose the preset with --preset, and change the task "
                                  f"with task.NAME=VALUE (the warm-up's with warmup.task.NAME=VALUE).")
        if key.startswith("task."):
            task[key.removeprefix("task.")] = value
        elif key.startswith("warmup.task."):
            warmup_task[key.removeprefix("warmup.task.")] = value
        else:
            plain[key] = value
    config = apply_overrides(config, plain)
    warmup = dataclasses.replace(config.warmup, task_overrides=tuple(sorted(warmup_task.items())))
    config = dataclasses.replace(config, task_overrides=tuple(sorted(task.items())), warmup=warmup)
    return check_train_config(config)


MAX_LAYER_WIDTH = 65_536


def check_networks(ppo: PPOConfig) -> None:
    """At least one layer each, every width a count in 1..MAX_LAYER_WIDTH, and a known source of
    the action spread: a setting (or a crafted run record) cannot ask for a terabyte-wide network
    or build one it was not trained as."""
    from morphbench import validate

    for name in ("policy_hidden_layers", "value_hidden_layers"):
        layers = getattr(ppo, name)
        if not layers:
            raise MorphbenchError(f"setting ppo.{name} needs at least one layer.")
        for width in layers:
            validate.count(width, f"width of a layer in ppo.{name}", 1, MAX_LAYER_WIDTH)
    if ppo.action_std not in ACTION_STD_SOURCES:
        raise MorphbenchError(f"ppo.action_std must be one of {', '.join(ACTION_STD_SOURCES)}.")
    validate.number(ppo.initial_action_std, "setting ppo.initial_action_std", 0.01, 10.0)


POLICY_INTERFACE = ("control_dt_s", "action_scale_rad", "slide_action_scale_fraction", "observation_scales",
                    "height_obs_offset_m")
"""Task settings that one policy must see alike in both stages: its period, the meaning of its
actions, the scaling of what it observes."""


def check_train_config(config: TrainConfig) -> TrainConfig:
    """Ranges of the recipe, checked before a run creates anything (types are checked on --set)."""
    from morphbench import validate
    from morphbench.terrain.generators import check_kind

    ppo = config.ppo
    for name in ("num_envs", "unroll_length", "num_minibatches", "num_updates_per_batch"):
        validate.count(getattr(ppo, name), f"setting ppo.{name}", 1, 1_000_000)
    if ppo.num_envs % ppo.num_minibatches:
        raise MorphbenchError("ppo.num_envs must be a multiple of ppo.num_minibatches.")
    if ppo.learning_rate_schedule not in LEARNING_RATE_SCHEDULES:
        raise MorphbenchError(f"ppo.learning_rate_schedule must be one of {', '.join(LEARNING_RATE_SCHEDULES)}.")
    if ppo.activation not in ACTIVATION_NAMES:
        raise MorphbenchError(f"ppo.activation must be one of {', '.join(ACTIVATION_NAMES)}.")
    for name in ("learning_rate", "min_learning_rate", "max_learning_rate", "desired_kl", "clipping_epsilon",
                 "max_grad_norm"):
        validate.positive(getattr(ppo, name), f"setting ppo.{name}")
    if ppo.min_learning_rate > ppo.max_learning_rate:
        raise MorphbenchError("ppo.min_learning_rate must not exceed ppo.max_learning_rate.")
    validate.number(ppo.discounting, "setting ppo.discounting", 0.0, 1.0, low_open=True)
    validate.number(ppo.gae_lambda, "setting ppo.gae_lambda", 0.0, 1.0)
    validate.number(ppo.entropy_cost, "setting ppo.entropy_cost", 0.0)
    validate.number(ppo.value_loss_coefficient, "setting ppo.value_loss_coefficient", 0.0)
    check_networks(ppo)
    validate.count(config.iterations, "setting iterations", 1)
    validate.count(config.checkpoint_every, "setting checkpoint_every", 1)
    for terrain in (config.terrain, config.warmup.terrain):
        if terrain != "curriculum":
            check_kind(terrain)
    check_task(task_config(config))
    warmup = config.warmup
    validate.count(warmup.iterations, "setting warmup.iterations", 0, config.iterations - 1)
    if warmup.iterations:
        warmup_task, run_task = check_task(warmup_task_config(config)), task_config(config)
        validate.number(warmup.scan_spread_m, "setting warmup.scan_spread_m", 0.0, 10.0, low_open=True)
        validate.count(warmup.num_envs, "setting warmup.num_envs", 0, 1_000_000)
        if warmup.num_envs % ppo.num_minibatches:
            raise MorphbenchError("warmup.num_envs must be a multiple of ppo.num_minibatches.")
        for name in POLICY_INTERFACE:
            stage, run = getattr(warmup_task, name), getattr(run_task, name)
            if stage != run:
                raise MorphbenchError(
                    f"The warm-up and the run must share task.{name} (it sets what the policy reads or "
                    f"what its actions mean), got {stage} and {run}: set both task.{name} and "
                    f"warmup.task.{name}.")
    return config


def parse_setting(text: str) -> tuple[str, Any]:
    """`key=value` from the CLI; the value is read as JSON when it can be (numbers, true, lists)."""
    key, sep, raw = text.partition("=")
    if not sep or not key:
        raise MorphbenchError(f"A setting must look like key=value, got {text!r}.")
    try:
        value = json.loads(raw)
    except json.JSONDecodeError:
        value = raw
    if isinstance(value, list):
        value = tuple(value)
    return key.strip(), value


def parse_settings(texts: list[str] | tuple[str, ...] | None) -> tuple[tuple[str, Any], ...]:
    """Every `--set key=value`, in the order given; a key set twice is refused, not resolved by order."""
    settings = [parse_setting(text) for text in texts or ()]
    keys = [key for key, _ in settings]
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise MorphbenchError(f"--set gives {', '.join(twice)} more than once; give each setting once.")
    return tuple(settings)


def task_config(config: TrainConfig) -> TaskConfig:
    return apply_overrides(TaskConfig(), dict(config.task_overrides))


def warmup_task_config(config: TrainConfig) -> TaskConfig:
    return apply_overrides(TaskConfig(), dict(config.warmup.task_overrides))


LATER_SETTINGS: dict[tuple[str, ...], Any] = {
    ("ppo", "privileged_critic"): False,
    ("task", "rewards", "feet_swing_height"): 0.0,
    ("task", "rewards", "feet_clearance"): 0.0,
    ("task", "feet_swing_height_target_m"): 0.1,
    ("task", "curriculum", "stairs_tread_m"): None,
    ("task", "curriculum", "flat_level_zero"): False,
    ("warmup", "num_envs"): 0,
}
"""Settings added after runs were shipped, with the value those runs trained with: a recipe
leaves them out while they hold it, so every earlier run keeps its recipe hash."""


def _drop_if(settings: dict[str, Any], path: tuple[str, ...], old_value: Any) -> None:
    *sections, name = path
    for key in sections:
        if key not in settings:
            return
        settings = settings[key]
    if settings[name] == old_value:
        del settings[name]


def recipe(config: TrainConfig) -> dict[str, Any]:
    """Every learning setting that must be identical across morphologies: PPO, run length,
    terrain and the whole resolved task (rewards, noise, randomisation, curriculum), not the body."""
    settings = {
        "ppo": dataclasses.asdict(config.ppo),
        "iterations": config.iterations,
        "terrain": config.terrain,
        "task": dataclasses.asdict(task_config(config)),
    }
    if config.warmup.iterations:  # absent otherwise, so runs without one keep their hash
        settings["warmup"] = {**dataclasses.asdict(config.warmup), "task": dataclasses.asdict(
            warmup_task_config(config))}
    for path, old_value in LATER_SETTINGS.items():
        _drop_if(settings, path, old_value)
        if path[0] == "task":
            _drop_if(settings, ("warmup", *path), old_value)
    return settings


def recipe_hash(config: TrainConfig) -> str:
    text = json.dumps(recipe(config), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
