"""Brax's PPO, driven one iteration at a time so that runs can checkpoint and resume exactly.

`brax.training.agents.ppo.train` owns its loop: it restores only network weights (not the
optimiser state, not the step count) and reports at evaluation points only. morphbench keeps
Brax's pieces — networks, loss (GAE, clipping, entropy), running observation statistics and the
adaptive-KL learning rate — and writes the outer loop: `Learner.iteration` is Brax's
`training_step` (one unroll of every env, then epochs × minibatches of SGD).
"""

from __future__ import annotations

import functools
import math
from typing import Any, NamedTuple

import morphbench._quiet_mjx  # noqa: F401, I001  (first: silences mjx's Warp notice before brax or mjx load it)
import flax.linen as nn
import jax
import jax.numpy as jnp
import optax
from brax.training import gradients
from brax.training import networks as brax_networks
from brax.training.acme import running_statistics, specs
from brax.training.agents.ppo import losses as ppo_losses
from brax.training.agents.ppo import networks as ppo_networks
from brax.training.agents.ppo import optimizer as ppo_optimizer
from brax.training.types import Transition

from morphbench.env.observation import CRITIC
from morphbench.train.config import ACTIVATION_NAMES, PPOConfig

ACTIVATIONS = {name: getattr(nn, name) for name in ACTIVATION_NAMES}  # flax.linen names them alike


class TrainingState(NamedTuple):
    """Everything a resumed run needs: optimiser state (with its adaptive learning rate),
    network weights, observation statistics, step count and the random key."""

    optimizer_state: Any
    params: ppo_losses.PPONetworkParams
    normalizer_params: running_statistics.RunningStatisticsState
    env_steps: jax.Array
    iteration: jax.Array
    key: jax.Array


class RobotTiles(NamedTuple):
    """Each robot's tile on the map at an iteration: a resumed run starts its robots' fresh
    episodes there, so the curriculum keeps the levels it had reached."""

    iteration: jax.Array
    terrain_row: jax.Array
    terrain_col: jax.Array


def make_network(observation_size: int, action_size: int, config: PPOConfig,
                 policy_observation_size: int | None = None) -> ppo_networks.PPONetworks:
    """The value network reads the whole observation; the policy its first policy_observation_size
    entries (all of them by default), normalised by their part of the same running statistics. The
    policy takes the whole observation or its own part alone, as evaluation gives it."""
    normalize = running_statistics.normalize if config.normalize_observations else (lambda x, y: x)
    policy_size = observation_size if policy_observation_size is None else policy_observation_size
    policy_normalize = normalize
    if policy_size != observation_size:
        def policy_normalize(obs, stats):
            own = stats.replace(mean=stats.mean[:policy_size], std=stats.std[:policy_size])
            return normalize(obs[..., :policy_size], own)

    def brax_networks_for(size, preprocess):
        return ppo_networks.make_ppo_networks(
            size,
            action_size,
            preprocess_observations_fn=preprocess,
            policy_hidden_layer_sizes=config.policy_hidden_layers,
            value_hidden_layer_sizes=config.value_hidden_layers,
            activation=ACTIVATIONS[config.activation],
        )

    networks = brax_networks_for(observation_size, normalize)
    if config.action_std == "network":
        if policy_size == observation_size:
            return networks
        return networks.replace(policy_network=brax_networks_for(policy_size, policy_normalize).policy_network)
    return networks.replace(policy_network=_mean_and_learned_spread(
        policy_size, action_size, config, policy_normalize, networks.parametric_action_distribution))


def spread_constants(distribution) -> tuple[float, float]:
    """(min_std, var_scale) of Brax's tanh-normal, whose scale is (softplus(raw) + min_std) × var_scale:
    Brax keeps both private, so this is the one place that reads them."""
    return float(distribution._min_std), float(distribution._var_scale)


def _mean_and_learned_spread(observation_size: int, action_size: int, config: PPOConfig, normalize, distribution):
    """The policy for `action_std="parameter"`: Brax's MLP gives the tanh-normal's mean, and one
    learned spread per action, the same in every state, gives its scale (rsl_rl's design, inside
    Brax's tanh-normal). The spread sits beside the MLP's layers, so exports and the scan-weight
    start read both kinds of policy alike."""
    mean = brax_networks.MLP(layer_sizes=list(config.policy_hidden_layers) + [action_size],
                             activation=ACTIVATIONS[config.activation],
                             kernel_init=jax.nn.initializers.lecun_uniform())
    # Start raw where Brax's tanh-normal makes the scale the setting.
    min_std, var_scale = spread_constants(distribution)
    start = math.log(math.expm1(config.initial_action_std / var_scale - min_std))

    def init(key):
        layers = mean.init(key, jnp.zeros((1, observation_size)))["params"]
        # float32 by name: a weakly typed spread would make the second iteration compile again.
        return {"params": {**layers, "spread": jnp.full((action_size,), start, jnp.float32)}}

    def apply(normalizer_params, params, obs):
        layers = {name: value for name, value in params["params"].items() if name != "spread"}
        loc = mean.apply({"params": layers}, normalize(obs, normalizer_params))
        return jnp.concatenate([loc, jnp.broadcast_to(params["params"]["spread"], loc.shape)], axis=-1)

    return brax_networks.FeedForwardNetwork(init=init, apply=apply)


def make_optimizer(config: PPOConfig) -> optax.GradientTransformation:
    # inject_hyperparams keeps the learning rate in the optimiser state, where the adaptive-KL
    # schedule changes it, so a checkpoint carries it too.
    return optax.chain(
        optax.clip_by_global_norm(config.max_grad_norm),
        optax.inject_hyperparams(optax.adam)(learning_rate=config.learning_rate),
    )


def _without_inputs(network_params, inputs: slice):
    """The network's parameters with the first layer's weights from `inputs` set to zero."""
    layers = network_params["params"]
    first = layers["hidden_0"]
    first = {**first, "kernel": first["kernel"].at[inputs].set(0.0)}
    return {**network_params, "params": {**layers, "hidden_0": first}}


def initial_training_state(network, optimizer, observation_size: int, seed: int,
                           zero_inputs: slice | None = None, critic_zero_inputs: slice | None = None) -> TrainingState:
    """zero_inputs: observation entries whose first-layer weights start at zero in both networks;
    critic_zero_inputs: more of them in the value network alone (its own scan, `privileged_critic`)."""
    key = jax.random.PRNGKey(seed)
    key, policy_key, value_key = jax.random.split(key, 3)
    params = ppo_losses.PPONetworkParams(
        policy=network.policy_network.init(policy_key),
        value=network.value_network.init(value_key),
    )
    if zero_inputs is not None:
        params = ppo_losses.PPONetworkParams(policy=_without_inputs(params.policy, zero_inputs),
                                             value=_without_inputs(params.value, zero_inputs))
    if critic_zero_inputs is not None:
        params = ppo_losses.PPONetworkParams(policy=params.policy,
                                             value=_without_inputs(params.value, critic_zero_inputs))
    normalizer = running_statistics.init_state(specs.Array((observation_size,), jnp.float32))
    return TrainingState(optimizer.init(params), params, normalizer,
                         jnp.zeros((), jnp.int32), jnp.zeros((), jnp.int32), key)


def open_scan(state: TrainingState, scan: slice, spread: float, critic_scan: slice | None = None) -> TrainingState:
    """The state for training on terrain after flat ground (`WarmupStage`): both networks'
    first-layer weights from the scan set to zero, so the policy starts as the flat one, blind;
    the scan's observation spread set to `spread` (in observation units) and its summed variance
    to match, so the running statistics go on from there. The scan's mean (the plane's reading)
    stays, so a plane still reads zero. critic_scan: the value network's own noise-free scan
    (`PPOConfig.privileged_critic`), opened the same way."""
    value_scans = (scan,) if critic_scan is None else (scan, critic_scan)
    value = state.params.value
    for inputs in value_scans:
        value = _without_inputs(value, inputs)
    params = ppo_losses.PPONetworkParams(policy=_without_inputs(state.params.policy, scan), value=value)
    stats = state.normalizer_params
    count = jnp.float32(stats.count.hi) * jnp.float32(2.0**32) + jnp.float32(stats.count.lo)
    for inputs in value_scans:
        stats = stats.replace(std=stats.std.at[inputs].set(spread),
                              summed_variance=stats.summed_variance.at[inputs].set(spread**2 * count))
    return state._replace(params=params, normalizer_params=stats)


def policy_params(state: TrainingState):
    """What Brax's inference function takes: (normaliser, policy, value)."""
    return (state.normalizer_params, state.params.policy, state.params.value)


class Learner:
    """PPO on a batched env (`wrap_for_training(env)`)."""

    def __init__(self, env, config: PPOConfig):
        self.env, self.config = env, config
        self.network = make_network(env.observation_size, env.action_size, config, env.policy_observation_size)
        self.make_policy = ppo_networks.make_inference_fn(self.network)
        self.optimizer = make_optimizer(config)
        loss = functools.partial(
            ppo_losses.compute_ppo_loss,
            ppo_network=self.network,
            entropy_cost=config.entropy_cost,
            discounting=config.discounting,
            gae_lambda=config.gae_lambda,
            clipping_epsilon=config.clipping_epsilon,
            normalize_advantage=True,
            vf_coefficient=config.value_loss_coefficient,
        )
        self._loss_and_grad = gradients.loss_and_pgrad(loss, pmap_axis_name=None, has_aux=True)
        self.iteration = jax.jit(self._iteration)
        self._reset = jax.jit(env.reset)
        self._reset_on_tiles = jax.jit(env.reset_on_tiles)

    def reset_envs(self, key: jax.Array, tiles: RobotTiles | None = None):
        """Fresh episodes for every env, and their returns so far (zero). `tiles`: each robot's
        curriculum tile, as a resumed run saved them; without, `reset` draws them."""
        keys = jax.random.split(key, self.config.num_envs)
        env_state = (self._reset(keys) if tiles is None
                     else self._reset_on_tiles(keys, tiles.terrain_row, tiles.terrain_col))
        return env_state, jnp.zeros(self.config.num_envs)

    def robot_tiles(self, env_state, iteration: int) -> RobotTiles:
        """Where each robot stands on the map (its curriculum level is the row), to save beside a
        checkpoint."""
        return RobotTiles(jnp.asarray(iteration, jnp.int32), env_state[0].info["terrain_row"],
                          env_state[0].info["terrain_col"])

    def init(self, seed: int) -> TrainingState:
        if not self.config.scan_weights_start_at_zero:
            return initial_training_state(self.network, self.optimizer, self.env.observation_size, seed)
        slices = self.env.observation_slices
        return initial_training_state(self.network, self.optimizer, self.env.observation_size, seed,
                                      slices["heights"], slices.get(CRITIC + "heights"))

    def policy_params(self, state: TrainingState):
        return policy_params(state)

    def unroll(self, env_state, policy, key):
        """unroll_length steps of every env; also the returns of episodes that ended."""

        def step(carry, step_key):
            state, episode_return = carry
            action, extras = policy(state.obs, step_key)
            next_state = self.env.step(state, action)
            episode_return = episode_return + next_state.reward
            transition = Transition(
                observation=state.obs,
                action=action,
                reward=next_state.reward,
                discount=1.0 - next_state.done,
                next_observation=(),  # PPO reads only the last step's; `collect` puts it back
                extras={"policy_extras": extras, "state_extras": {"truncation": next_state.info["truncation"]}},
            )
            ended = next_state.done
            logged = {"metrics": next_state.metrics, "ended": ended, "ended_return": episode_return * ended,
                      "ended_length": (state.info["steps"] + 1) * ended}
            return (next_state, episode_return * (1.0 - ended)), (transition, logged)

        keys = jax.random.split(key, self.config.unroll_length)
        (env_state, returns), (data, logged) = jax.lax.scan(step, (env_state[0], env_state[1]), keys)
        return (env_state, returns), data, logged

    def update(self, state: TrainingState, data: Transition, sgd_key: jax.Array):
        """PPO's SGD on one batch ([env, time] trajectories): epochs × minibatches of envs; then
        the observation statistics. Returns the new state (env steps and key not yet advanced) and
        each minibatch's losses."""
        config = self.config

        def minibatch(carry, batch):
            optimizer_state, params, key = carry
            key, loss_key = jax.random.split(key)
            (_, metrics), grads = self._loss_and_grad(params, state.normalizer_params, batch, loss_key)
            if config.learning_rate_schedule == "adaptive_kl":
                optimizer_state, lr = ppo_optimizer.adaptive_kl_learning_rate(
                    optimizer_state, metrics["kl_mean"], config.desired_kl,
                    min_learning_rate=config.min_learning_rate, max_learning_rate=config.max_learning_rate,
                )
            else:
                lr = jnp.asarray(config.learning_rate)
            updates, optimizer_state = self.optimizer.update(grads, optimizer_state)
            params = optax.apply_updates(params, updates)
            return (optimizer_state, params, key), {**metrics, "learning_rate": lr}

        def epoch(carry, _):
            optimizer_state, params, key = carry
            key, permute_key = jax.random.split(key)
            shuffled = jax.tree.map(
                lambda x: jnp.reshape(jax.random.permutation(permute_key, x),
                                      (config.num_minibatches, -1) + x.shape[1:]),
                data,
            )
            return jax.lax.scan(minibatch, (optimizer_state, params, key), shuffled)

        (optimizer_state, params, _), losses = jax.lax.scan(
            epoch, (state.optimizer_state, state.params, sgd_key), None, length=config.num_updates_per_batch
        )
        # As Brax does with adaptive KL: update the statistics after SGD, so the KL was measured
        # against the distribution that collected the data.
        normalizer = running_statistics.update(state.normalizer_params, data.observation)
        return state._replace(optimizer_state=optimizer_state, params=params, normalizer_params=normalizer), losses

    def collect(self, state: TrainingState, env_state, key: jax.Array):
        """One batch with the current policy, as `update` takes it: [env, time] trajectories.
        Of the next observations it keeps the last step's only ([env, 1, obs]), the one Brax's
        loss reads (its value bootstraps GAE): the update is the same to the bit, and each epoch
        shuffles half the data."""
        env_state, data, logged = self.unroll(env_state, self.make_policy(self.policy_params(state)), key)
        # [time, env] → [env, time]: each env's unroll is one trajectory for GAE.
        data = jax.tree.map(lambda x: jnp.swapaxes(x, 0, 1), data)
        return env_state, data._replace(next_observation=env_state[0].obs[:, None]), logged

    def _iteration(self, state: TrainingState, env_state):
        config = self.config
        key, unroll_key, sgd_key = jax.random.split(state.key, 3)
        env_state, data, logged = self.collect(state, env_state, unroll_key)
        updated, losses = self.update(state, data, sgd_key)
        new_state = updated._replace(env_steps=state.env_steps + config.env_steps_per_iteration,
                                     iteration=state.iteration + 1, key=key)
        ended = jnp.sum(logged["ended"])
        summary = {
            "episodes_ended": ended,
            "episode_reward": jnp.sum(logged["ended_return"]) / jnp.maximum(ended, 1.0),
            "episode_length": jnp.sum(logged["ended_length"]) / jnp.maximum(ended, 1.0),
            # NaN marks a robot a metric does not describe (a family's level, robots on another family).
            **{name: jnp.nanmean(value) for name, value in logged["metrics"].items()},
            **{f"loss/{name}": jnp.mean(value) for name, value in losses.items()},
        }
        return new_state, env_state, summary
