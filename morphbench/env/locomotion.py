"""The locomotion task: velocity tracking on rough terrain, written once for both engines.

`LocomotionEnv` has Brax's `Env` interface (reset(rng), step(state, action), observation_size,
action_size); every method is a pure function of its inputs, written for one robot, jittable and
vmappable. The physics goes through a `PhysicsBackend` (MJX or MuJoCo C); nothing here knows which.

Episodes end on base–terrain contact, on a physics blow-up (NaN or a velocity beyond
`blow_up_velocity`), or as a time-out after `episode_length_s` or at the height field's edge. With `auto_reset`, `step` starts the robot's next
episode itself: curriculum update, new tile, command, randomised world. Brax's own auto-reset
would restore the first state forever (docs/architecture.md), so training takes this env with no Brax wrapper
but vmap: `TrainingEnv` (env/batched.py), which calls `step`'s two halves, `advance` and
`restart_if_done`, and restarts only the robots that are done.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from brax.envs.base import Env, State

from morphbench.env import kinematics
from morphbench.env.config import TaskConfig
from morphbench.env.curriculum import commanded_step, next_level
from morphbench.env.observation import CRITIC, assemble, observation_parts, observation_size, part_slices, policy_size
from morphbench.env.physics import PhysicsBackend
from morphbench.env.rewards import REWARD_TERMS, RewardInputs, total_reward
from morphbench.env.scene import SceneLayout
from morphbench.terrain.maps import TerrainMap
from morphbench.terrain.scan import HeightFieldArrays, ScanGrid, height_scan, terrain_height


EDGE_MARGIN_M = 1.5
"""An episode ends (as a time-out, not a fall) when the base comes this close to the height
field's edge: the scan reaches 1 m ahead, and past the edge the robot would fall into nothing."""
FAMILY_LEVEL = "terrain_level/"
"""Prefix of the per-family curriculum levels in the metrics (`terrain_level/stairs_up`, ...)."""


class PhysicsState(NamedTuple):
    qpos: jax.Array
    qvel: jax.Array
    sensordata: jax.Array
    """From the last physics substep; zeros right after a reset."""


class LocomotionEnv(Env):
    def __init__(
        self,
        layout: SceneLayout,
        terrain: TerrainMap,
        physics: PhysicsBackend,
        config: TaskConfig,
        home_qpos: np.ndarray,
        worlds: np.ndarray,
        curriculum: bool,
        privileged_critic: bool = False,
    ):
        self.layout = layout
        self.terrain = terrain
        self.physics = physics
        self.config = config
        self.curriculum = curriculum
        self._home_qpos = jnp.asarray(home_qpos, jnp.float32)
        self._worlds = jnp.asarray(worlds, jnp.float32)
        """[variants, 2]: each randomised world's ground friction and kg added to the base."""
        self._num_variants = len(worlds)
        self.privileged_critic = privileged_critic
        self._parts = observation_parts(layout.nu, config, privileged_critic)
        self._field = HeightFieldArrays.from_heightfield(terrain.heightfield)
        self._scan_offsets = jnp.asarray(ScanGrid().offsets_m(), jnp.float32)
        self._spawn = jnp.asarray(terrain.spawn_origins_m, jnp.float32)
        self._episode_steps = config.steps(config.episode_length_s)
        self._push_steps = config.steps(config.randomization.push_interval_s)
        resample = config.commands.resample_s
        self._resample_steps = config.steps(resample) if resample else 0
        self._default = jnp.asarray(layout.default_joint_pos, jnp.float32)
        self._action_scale = jnp.asarray(layout.action_scale, jnp.float32)
        self._ctrl_low = jnp.asarray(layout.ctrl_low, jnp.float32)
        self._ctrl_high = jnp.asarray(layout.ctrl_high, jnp.float32)
        self._effort = jnp.asarray(layout.effort_limit, jnp.float32)
        field = terrain.heightfield
        # A height field ends: past its edge there is no ground. A plane has no edge.
        half = np.asarray(field.extent_xy_m) / 2 - EDGE_MARGIN_M
        self._ground_half_extent = None if field.is_flat else jnp.asarray(half, jnp.float32)
        self._ground_centre = jnp.asarray(field.centre_xy_m, jnp.float32)

    # --- Brax's Env interface -------------------------------------------------------------

    @property
    def observation_size(self) -> int:
        return observation_size(self._parts)

    @property
    def policy_observation_size(self) -> int:
        """The policy's inputs, the observation's first entries; the rest is the critic's."""
        return policy_size(self._parts)

    @property
    def home_qpos(self) -> jax.Array:
        """The robot's start pose (the model's `home` keyframe), before a spawn moves it."""
        return self._home_qpos

    @property
    def observation_slices(self) -> dict[str, slice]:
        """Where each named part sits in the observation vector ('heights', 'joint_pos', ...)."""
        return part_slices(self._parts)

    @property
    def action_size(self) -> int:
        return self.layout.nu

    @property
    def backend(self) -> str:
        """Which engine steps the physics: 'mjx' or 'mujoco'."""
        return self.physics.name

    @property
    def dt(self) -> float:
        return self.config.control_dt_s

    def reset(self, rng: jax.Array) -> State:
        rng, row_key, col_key, start_key = jax.random.split(rng, 4)
        rows, cols = self.terrain.shape
        if self.curriculum:  # levels 1..initial_max_level, whether or not a flat level 0 lies below
            below = int(self.terrain.levels[0] == 0)
            low, high = below, min(below + self.config.curriculum.initial_max_level, rows)
        else:
            low, high = 0, rows
        row = jax.random.randint(row_key, (), low, high)
        col = jax.random.randint(col_key, (), 0, cols)
        if self.config.spawn_at_centre:
            row, col = jnp.asarray(rows // 2), jnp.asarray(cols // 2)
        return self._start_episode(start_key, row, col, self._zero_metrics())

    def reset_on_tile(self, rng: jax.Array, row: jax.Array, col: jax.Array) -> State:
        """A fresh episode on a given tile: a resumed training puts each robot back on the
        curriculum level it had reached, where `reset` would draw levels 1..initial_max_level."""
        return self._start_episode(rng, jnp.asarray(row, jnp.int32), jnp.asarray(col, jnp.int32),
                                   self._zero_metrics())

    def step(self, state: State, action: jax.Array) -> State:
        next_state, restart_key = self.advance(state, action)
        if not self.config.auto_reset:
            return next_state
        return self.restart_if_done(next_state, restart_key)

    # --- the step's two halves, for a batched caller that restarts only the robots that are done ---

    def advance(self, state: State, action: jax.Array) -> tuple[State, jax.Array]:
        """One control step without the auto-reset, and the key with which this step's
        `restart_if_done` draws the next episode: `step` is exactly the two in turn."""
        config, layout, info = self.config, self.layout, state.info
        rng, push_key, noise_key, command_key, reset_key = jax.random.split(info["rng"], 5)
        action = jnp.clip(action, -1.0, 1.0)
        target = jnp.clip(self._default + self._action_scale * action, self._ctrl_low, self._ctrl_high)

        qvel = state.pipeline_state.qvel + self._push(push_key, info["steps"])
        qpos, qvel, sensors = self.physics.step(state.pipeline_state.qpos, qvel, target, info["variant"])

        quat = qpos[3:7] / jnp.linalg.norm(qpos[3:7])
        base_lin_vel = kinematics.rotate_to_body(quat, qvel[0:3])
        base_ang_vel = qvel[3:6]  # a free joint's angular velocity is already in the body frame
        gravity = kinematics.projected_gravity(quat)
        scan = height_scan(self._field, qpos[:3], kinematics.yaw(quat), self._scan_offsets)

        foot_contact = sensors[layout.foot_contact_adr] > 0
        touching = foot_contact | info["last_foot_contact"]  # legged_gym's filter for missed contacts
        # A touch-down counts only after a real flight: a standing foot flickering out of contact
        # for a step or two is neither charged nor rewarded (its air time still restarts).
        first_contact = (info["air_time_s"] >= config.feet_air_time_min_s) & touching
        air_time = info["air_time_s"] + config.control_dt_s
        feet = sensors[layout.foot_pos_adr]  # [4, 3] foot-sphere centres
        clearance = feet[:, 2] - layout.foot_radius_m - terrain_height(self._field, feet[:, :2])
        swing_peak = jnp.maximum(info["swing_peak_m"], clearance)
        # A reset leaves no foot positions (the sensors read zero until the first step): no speed then.
        foot_speed = jnp.linalg.norm(feet[:, :2] - info["last_feet_xy"], axis=-1) / config.control_dt_s
        foot_speed = jnp.where(info["steps"] > 0, foot_speed, 0.0)

        inputs = RewardInputs(
            command=info["command"],
            base_lin_vel=base_lin_vel,
            base_ang_vel=base_ang_vel,
            gravity=gravity,
            base_height_m=jnp.mean(scan),  # = base_height_m(qpos), with the scan already taken
            normalised_force=sensors[layout.actuator_force_adr] / self._effort,
            action=action,
            last_action=info["last_action"],
            leg_contacts=sensors[layout.leg_contact_adr],
            first_contact=first_contact,
            air_time_s=air_time,
            swing_peak_m=swing_peak,
            landed=touching & (info["air_time_s"] > 0),
            foot_clearance_m=clearance,
            foot_speed_mps=foot_speed,
            tracking_sigma=config.tracking_sigma,
            desired_base_height_m=config.desired_base_height_m,
            air_time_target_s=config.feet_air_time_target_s,
            swing_height_target_m=config.feet_swing_height_target_m,
        )
        reward, weighted = total_reward(inputs, config.rewards, config.control_dt_s, config.clip_reward_at_zero)

        blown_up = ~(jnp.all(jnp.isfinite(qpos)) & jnp.all(jnp.isfinite(qvel))) | (
            jnp.max(jnp.abs(qvel)) > config.blow_up_velocity
        )
        terminated = (sensors[layout.base_contact_adr] > 0) | blown_up
        steps = info["steps"] + 1
        truncated = ((steps >= self._episode_steps) | self._at_edge(qpos[0:2])) & ~terminated
        done = terminated | truncated
        reward = jnp.where(blown_up, 0.0, reward)  # a blow-up never reaches the learner

        command, heading_target, follow_heading = info["command"], info["heading_target"], info["follow_heading"]
        if self._resample_steps:
            resample = steps % self._resample_steps == 0
            command = jnp.where(resample, self._sample_command(command_key), command)
            new_target, new_follow = self._sample_heading(command_key)
            heading_target = jnp.where(resample, new_target, heading_target)
            follow_heading = jnp.where(resample, new_follow, follow_heading)
        command = self._steer(command, heading_target, follow_heading, quat)

        metrics = {f"reward/{name}": jnp.where(blown_up, 0.0, value) for name, value in weighted.items()}
        metrics.update(
            tracking_lin_vel=jnp.where(blown_up, 0.0, REWARD_TERMS["tracking_lin_vel"](inputs)),
            tracking_ang_vel=jnp.where(blown_up, 0.0, REWARD_TERMS["tracking_ang_vel"](inputs)),
            terrain_level=self._level_of(info["terrain_row"]),
            blown_up=blown_up.astype(jnp.float32),
        )
        metrics.update(self._family_levels(info["terrain_row"], info["terrain_col"]))
        metrics = {**self._zero_metrics(), **metrics}
        physics = PhysicsState(qpos, qvel, sensors)
        safe = jax.tree.map(lambda x: jnp.where(jnp.isfinite(x), x, 0.0), physics)
        obs = self._observe(safe.qpos, safe.qvel, command, action, info["variant"], noise_key,
                            jnp.where(jnp.isfinite(scan), scan, 0.0))
        info = {
            **info,
            "rng": rng,
            "command": command,
            "heading_target": heading_target,
            "follow_heading": follow_heading,
            "last_action": action,
            "air_time_s": air_time * ~touching,
            "swing_peak_m": swing_peak * ~touching,
            "last_feet_xy": feet[:, :2],
            "last_foot_contact": foot_contact,
            "steps": steps,
            "truncation": truncated.astype(jnp.float32),
        }
        info["commanded_xy"], info["commanded_yaw"] = commanded_step(
            info["commanded_xy"], info["commanded_yaw"], info["command"], config.control_dt_s)
        return State(safe, obs, reward, done.astype(jnp.float32), metrics, info), reset_key

    def base_height_m(self, qpos: jax.Array) -> jax.Array:
        """Base z above the mean ground under the height scan: what the base-height reward sees."""
        quat = qpos[3:7] / jnp.linalg.norm(qpos[3:7])
        return jnp.mean(height_scan(self._field, qpos[:3], kinematics.yaw(quat), self._scan_offsets))

    def set_command(self, state: State, command: jax.Array) -> State:
        """The same state with another velocity command, in its info and in its observation."""
        part = next(p for p in self._parts if p.name == "command")
        where = part_slices(self._parts)["command"]
        obs = state.obs.at[..., where].set(part.scale * command)
        command = jnp.broadcast_to(command, state.info["command"].shape)
        # A command set from outside is kept as given: no heading steers its yaw rate.
        return state.replace(obs=obs, info={**state.info, "command": command,
                                            "follow_heading": jnp.zeros_like(state.info["follow_heading"])})

    # --- pieces ---------------------------------------------------------------------------

    def _zero_metrics(self) -> dict[str, jax.Array]:
        names = [f"reward/{n}" for n in REWARD_TERMS if getattr(self.config.rewards, n) != 0.0]
        names += ["tracking_lin_vel", "tracking_ang_vel", "terrain_level", "blown_up"]
        names += [f"{FAMILY_LEVEL}{kind}" for kind in self._families]
        return {name: jnp.zeros(()) for name in names}

    @property
    def _families(self) -> tuple[str, ...]:
        """The curriculum map's families, in column order; none off the curriculum."""
        return tuple(dict.fromkeys(self.terrain.kinds)) if self.curriculum else ()

    def _family_levels(self, row: jax.Array, col: jax.Array) -> dict[str, jax.Array]:
        """`terrain_level/KIND`: the robot's level under its own family's name, NaN under the
        others, so that a NaN-skipping mean over robots is each family's mean level."""
        kinds = self.terrain.kinds
        level = self._level_of(row)
        own = jnp.asarray([[kind == family for family in self._families] for kind in kinds])[col]
        return {f"{FAMILY_LEVEL}{family}": jnp.where(own[i], level, jnp.nan)
                for i, family in enumerate(self._families)}

    def _at_edge(self, xy: jax.Array) -> jax.Array:
        """Whether the base is within EDGE_MARGIN_M of the height field's edge (never on a plane)."""
        if self._ground_half_extent is None:
            return jnp.zeros((), bool)
        return jnp.any(jnp.abs(xy - self._ground_centre) > self._ground_half_extent)

    def _level_of(self, row: jax.Array) -> jax.Array:
        """Difficulty level 1..12 of a tile row (0 for evaluation parameters)."""
        levels = jnp.asarray([level or 0 for level in self.terrain.levels], jnp.float32)
        return levels[row]

    def _sample_command(self, rng: jax.Array) -> jax.Array:
        c = self.config.commands
        draw_key, zero_key = jax.random.split(rng)
        low = jnp.array([c.vx_mps[0], c.vy_mps[0], c.wz_radps[0]])
        high = jnp.array([c.vx_mps[1], c.vy_mps[1], c.wz_radps[1]])
        command = jax.random.uniform(draw_key, (3,), minval=low, maxval=high)
        slow = jnp.linalg.norm(command[:2]) < c.dead_band_mps
        command = command.at[:2].set(jnp.where(slow, 0.0, command[:2]))
        return jnp.where(jax.random.uniform(zero_key) < c.zero_probability, 0.0, command)

    def _sample_heading(self, rng: jax.Array) -> tuple[jax.Array, jax.Array]:
        """A target heading [rad, world] and whether this command follows it, from the command's key.
        fold_in leaves the command's own draw as it was, so heading_share 0 trains bit for bit as before."""
        target_key, share_key = jax.random.split(jax.random.fold_in(rng, 1))
        target = jax.random.uniform(target_key, (), minval=-jnp.pi, maxval=jnp.pi)
        return target, jax.random.uniform(share_key) < self.config.commands.heading_share

    def _steer(self, command: jax.Array, target: jax.Array, follow: jax.Array, quat: jax.Array) -> jax.Array:
        """The command with its yaw rate turning the base towards the target heading, where it follows one.
        A zero command stays zero: standing on command means not turning either."""
        c = self.config.commands
        offset = target - kinematics.yaw(quat)
        error = jnp.arctan2(jnp.sin(offset), jnp.cos(offset))
        rate = jnp.clip(c.heading_gain_per_s * error, c.wz_radps[0], c.wz_radps[1])
        steer = follow & jnp.any(command[:2] != 0.0)
        return command.at[2].set(jnp.where(steer, rate, command[2]))

    def _push(self, rng: jax.Array, steps: jax.Array) -> jax.Array:
        r = self.config.randomization
        if not r.enabled or r.push_max_mps <= 0:
            return jnp.zeros(self.layout.nv)
        size_key, angle_key = jax.random.split(rng)
        speed = jax.random.uniform(size_key, (), maxval=r.push_max_mps)
        angle = jax.random.uniform(angle_key, (), maxval=2 * jnp.pi)
        due = (steps > 0) & (steps % self._push_steps == 0)
        push = jnp.zeros(self.layout.nv).at[0:2].set(speed * jnp.array([jnp.cos(angle), jnp.sin(angle)]))
        return jnp.where(due, push, 0.0)

    def _observe(self, qpos, qvel, command, last_action, variant, rng, scan=None) -> jax.Array:
        """The observation; `scan` may be passed in when the caller has already taken it."""
        quat = qpos[3:7] / jnp.linalg.norm(qpos[3:7])
        if scan is None:
            scan = height_scan(self._field, qpos[:3], kinematics.yaw(quat), self._scan_offsets)
        values = {
            "command": command,
            "joint_pos": qpos[self.layout.joint_qpos_adr] - self._default,
            "joint_vel": qvel[self.layout.joint_qvel_adr],
            "last_action": last_action,
            "gravity": kinematics.projected_gravity(quat),
            "base_lin_vel": kinematics.rotate_to_body(quat, qvel[0:3]),
            "base_ang_vel": qvel[3:6],
            "heights": jnp.clip(scan - self.config.height_obs_offset_m, -1.0, 1.0),
        }
        if self.privileged_critic:
            values.update({CRITIC + name: value for name, value in values.items()})
            values[CRITIC + "friction"], values[CRITIC + "added_mass"] = self._worlds[variant]
        return assemble(self._parts, values, rng)

    def _start_episode(self, rng, row, col, metrics) -> State:
        """A fresh episode on tile (row, col): spawn, command and randomised world from rng."""
        rng, offset_key, yaw_key, command_key, variant_key, noise_key = jax.random.split(rng, 6)
        origin = self._spawn[row, col]
        offset = jax.random.uniform(offset_key, (2,), minval=-0.3, maxval=0.3)
        if self.config.spawn_at_centre:
            offset = jnp.zeros(2)
        heading = jax.random.uniform(yaw_key, (), minval=-jnp.pi, maxval=jnp.pi)
        qpos = self._home_qpos.at[0:2].set(origin[:2] + offset)
        qpos = qpos.at[2].add(origin[2]).at[3:7].set(kinematics.yaw_quat(heading))
        qvel = jnp.zeros(self.layout.nv)
        heading_target, follow_heading = self._sample_heading(command_key)
        command = self._steer(self._sample_command(command_key), heading_target, follow_heading, qpos[3:7])
        variant = jax.random.randint(variant_key, (), 0, self._num_variants)
        info = {
            "rng": rng,
            "command": command,
            "heading_target": heading_target,
            "follow_heading": follow_heading,
            "last_action": jnp.zeros(self.layout.nu),
            "air_time_s": jnp.zeros(4),
            "swing_peak_m": jnp.zeros(4),
            "last_feet_xy": jnp.zeros((4, 2)),
            "last_foot_contact": jnp.zeros(4, bool),
            "steps": jnp.zeros((), jnp.int32),
            "truncation": jnp.zeros(()),
            "start_xy": qpos[0:2],
            "terrain_row": jnp.asarray(row, jnp.int32),
            "terrain_col": jnp.asarray(col, jnp.int32),
            "variant": variant,
            "commanded_xy": qpos[0:2],  # where a perfect tracker of the commands would be
            "commanded_yaw": heading,
        }
        physics = PhysicsState(qpos, qvel, jnp.zeros(self.layout.nsensordata))
        obs = self._observe(qpos, qvel, command, info["last_action"], variant, noise_key)
        return State(physics, obs, jnp.zeros(()), jnp.zeros(()), metrics, info)

    def restart_if_done(self, state: State, rng: jax.Array) -> State:
        """Where the episode ended, start the next one; keep this step's reward, done and metrics.
        A robot whose episode goes on comes back exactly as it was."""
        info = state.info
        level_key, tile_key, start_key = jax.random.split(rng, 3)
        rows, cols = self.terrain.shape
        done = state.done > 0
        if self.curriculum:
            walked = jnp.linalg.norm(state.pipeline_state.qpos[0:2] - info["start_xy"])
            commanded = jnp.linalg.norm(info["commanded_xy"] - info["start_xy"])
            fell = done & (info["truncation"] == 0)
            row = next_level(
                info["terrain_row"],
                walked,
                commanded,
                fell,
                self.config.curriculum.promote_fraction_of_tile * self.terrain.geometry.size_m,
                self.config.curriculum.demote_fraction_of_command,
                rows,
                level_key,
            )
            col = info["terrain_col"]
        elif self.config.spawn_at_centre:
            row, col = jnp.asarray(rows // 2), jnp.asarray(cols // 2)
        else:
            row_key, col_key = jax.random.split(tile_key)
            row = jax.random.randint(row_key, (), 0, rows)
            col = jax.random.randint(col_key, (), 0, cols)
        fresh = self._start_episode(start_key, row, col, state.metrics)
        pick = lambda new, old: jnp.where(done, new, old)  # noqa: E731
        return state.replace(
            pipeline_state=jax.tree.map(pick, fresh.pipeline_state, state.pipeline_state),
            obs=pick(fresh.obs, state.obs),
            info={**jax.tree.map(pick, fresh.info, info), "truncation": info["truncation"]},
        )
