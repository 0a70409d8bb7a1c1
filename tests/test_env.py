"""The locomotion task on both engines: sizes, standing, agreement, termination, curriculum,
randomisation and determinism. MJX compiles for about a minute on a CPU, so it is built once."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from brax.envs.wrappers.training import VmapWrapper

import morphbench
from morphbench.env import wrap_for_training
from morphbench.env.batched import restart_group_size
from morphbench.env.observation import part_slices
from morphbench.env.scene import build_task_model
from morphbench.errors import MorphbenchError
from morphbench.morphology import Morphology

from env_runner import Runner

QUIET = {"noise.enabled": False, "randomization.enabled": False, "auto_reset": False}
# jit compiles once per batch size, so every test of an env uses the same number of robots.
FLAT_ROBOTS, CURRICULUM_ROBOTS = 2, 8


@pytest.fixture(scope="module")
def flat_mujoco():
    return {stroke: Runner(morphbench.make_env(stroke, "flat", "mujoco", **QUIET)) for stroke in (0.0, 0.15)}


@pytest.fixture(scope="module")
def flat_mjx():
    return Runner(morphbench.make_env(0.15, "flat", "mjx", **QUIET))


@pytest.fixture(scope="module")
def curriculum_env():
    return Runner(morphbench.make_env(0.15, "curriculum", "mujoco", seed=3))


def test_observation_and_action_sizes_match_the_paper(flat_mujoco):
    assert (flat_mujoco[0.15].env.observation_size, flat_mujoco[0.15].env.action_size) == (291, 16)
    assert (flat_mujoco[0.0].env.observation_size, flat_mujoco[0.0].env.action_size) == (279, 12)
    state = flat_mujoco[0.15].start(FLAT_ROBOTS)
    assert state.obs.shape == (FLAT_ROBOTS, 291)


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_default_pose_stands_for_five_seconds_on_mujoco(flat_mujoco, stroke):
    runner = flat_mujoco[stroke]
    state, trajectory = runner.hold(runner.start(FLAT_ROBOTS), runner.env.config.steps(5.0))
    heights = np.array([s.pipeline_state.qpos[:, 2] for s in trajectory])
    assert heights.min() > 0.40
    assert not any(bool(s.done.any()) for s in trajectory)
    gravity = state.obs[:, part_slices(runner.env._parts)["gravity"]]
    np.testing.assert_allclose(gravity, [[0.0, 0.0, -1.0]] * FLAT_ROBOTS, atol=0.05)  # still level


def test_default_pose_stands_for_five_seconds_on_mjx_and_agrees_with_mujoco(flat_mjx, flat_mujoco):
    steps = flat_mjx.env.config.steps(5.0)
    wiggle = lambda i: 0.2 * np.sin(0.1 * i)  # noqa: E731  (exercise the actuators, not only gravity)
    _, mjx_traj = flat_mjx.hold(flat_mjx.start(FLAT_ROBOTS), steps, wiggle)
    _, c_traj = flat_mujoco[0.15].hold(flat_mujoco[0.15].start(FLAT_ROBOTS), steps, wiggle)
    mjx_qpos = np.array([s.pipeline_state.qpos for s in mjx_traj])
    c_qpos = np.array([s.pipeline_state.qpos for s in c_traj])
    assert mjx_qpos[:, :, 2].min() > 0.38
    assert not any(bool(s.done.any()) for s in mjx_traj)
    # Over the first second the engines agree to 2 mm in base height and 0.01 rad in every joint.
    # They are not bit-equal: MJX runs float32 and its own Newton solver, the C engine float64,
    # so contact forces differ in the last digits and the gaps grow slowly (0.9 mm, 8 mrad at 5 s).
    first_second = flat_mjx.env.config.steps(1.0)
    gap = np.abs(mjx_qpos[:first_second] - c_qpos[:first_second])
    assert gap[:, :, 2].max() < 0.002
    assert gap[:, :, 7:].max() < 0.01
    assert np.abs(mjx_qpos - c_qpos)[:, :, 2].max() < 0.005


def test_base_contact_terminates(flat_mujoco):
    runner = flat_mujoco[0.15]
    state = runner.start(FLAT_ROBOTS)
    qpos = state.pipeline_state.qpos.at[0, 2].set(0.05)  # robot 0's base box sits in the ground
    state = state.replace(pipeline_state=state.pipeline_state._replace(qpos=qpos))
    state = runner.step(state, jnp.zeros((FLAT_ROBOTS, runner.env.action_size)))
    assert state.done.tolist() == [1.0, 0.0]
    assert float(state.info["truncation"][0]) == 0.0  # a termination, not a time-out


def test_time_limit_truncates(flat_mujoco):
    runner = flat_mujoco[0.0]
    state = runner.start(FLAT_ROBOTS)
    last = runner.env.config.steps(runner.env.config.episode_length_s) - 1
    state = state.replace(info={**state.info, "steps": jnp.array([last, 0], jnp.int32)})
    state = runner.step(state, jnp.zeros((FLAT_ROBOTS, runner.env.action_size)))
    assert state.done.tolist() == [1.0, 0.0] and state.info["truncation"].tolist() == [1.0, 0.0]


def test_a_physics_blow_up_ends_the_episode_and_never_reaches_the_learner(curriculum_env):
    state = curriculum_env.start(CURRICULUM_ROBOTS)
    qvel = state.pipeline_state.qvel.at[0, 0].set(jnp.nan)
    state = state.replace(pipeline_state=state.pipeline_state._replace(qvel=qvel))
    state = curriculum_env.step(state, jnp.zeros((CURRICULUM_ROBOTS, curriculum_env.env.action_size)))
    assert float(state.done[0]) == 1.0 and float(state.metrics["blown_up"][0]) == 1.0
    assert float(state.reward[0]) == 0.0
    assert bool(jnp.all(jnp.isfinite(state.obs))) and bool(jnp.all(jnp.isfinite(state.pipeline_state.qvel)))
    assert int(state.info["steps"][0]) == 0  # auto-reset started a new episode
    assert float(state.done[1]) == 0.0  # the other robot is untouched


def _end_episode(runner, state, walked_m: float, commanded_m: float, fell: bool = False):
    """Force the next step to be the last of an episode that walked walked_m where a perfect
    tracker of its commands would have gone commanded_m (both along x, from the same start)."""
    env = runner.env
    last = env.config.steps(env.config.episode_length_s) - 1
    start_xy = state.pipeline_state.qpos[:, :2] - jnp.array([walked_m, 0.0])
    info = {**state.info, "steps": jnp.full_like(state.info["steps"], last), "start_xy": start_xy,
            "commanded_xy": start_xy + jnp.array([commanded_m, 0.0]),
            "commanded_yaw": jnp.zeros_like(state.info["commanded_yaw"])}
    state = state.replace(info=info)
    if fell:  # the base box sits in the ground: a termination, not a time-out
        sunk = state.pipeline_state.qpos.at[:, 2].add(-0.45)
        state = state.replace(pipeline_state=state.pipeline_state._replace(qpos=sunk))
    return runner.step(state, jnp.zeros((state.obs.shape[0], env.action_size)))


def test_curriculum_promotes_far_walkers_and_demotes_short_ones(curriculum_env):
    state = curriculum_env.start(CURRICULUM_ROBOTS, seed=5)
    rows = np.asarray(state.info["terrain_row"])
    assert rows.max() < 5  # new robots start on levels 1..5
    promoted = _end_episode(curriculum_env, state, walked_m=5.0, commanded_m=4.0)
    np.testing.assert_array_equal(promoted.info["terrain_row"], rows + 1)
    np.testing.assert_array_equal(promoted.info["terrain_col"], state.info["terrain_col"])
    demoted = _end_episode(curriculum_env, state, walked_m=0.5, commanded_m=20.0)
    np.testing.assert_array_equal(demoted.info["terrain_row"], np.maximum(rows - 1, 0))
    kept = _end_episode(curriculum_env, state, walked_m=3.0, commanded_m=4.0)
    np.testing.assert_array_equal(kept.info["terrain_row"], rows)
    # A circle's chord is what counts: 1.2 m where a perfect tracker went 2 m keeps the level.
    circling = _end_episode(curriculum_env, state, walked_m=1.2, commanded_m=2.0)
    np.testing.assert_array_equal(circling.info["terrain_row"], rows)
    fallen = _end_episode(curriculum_env, state, walked_m=3.0, commanded_m=3.0, fell=True)
    assert bool(jnp.all(fallen.done == 1.0)) and bool(jnp.all(fallen.info["truncation"] == 0.0))
    np.testing.assert_array_equal(fallen.info["terrain_row"], np.maximum(rows - 1, 0))
    # A robot that fell after crossing its tile's ground (past 4 m) is promoted all the same.
    far_then_fell = _end_episode(curriculum_env, state, walked_m=5.0, commanded_m=5.0, fell=True)
    np.testing.assert_array_equal(far_then_fell.info["terrain_row"], rows + 1)
    # ... and each robot is respawned on its new tile's platform.
    spawn = curriculum_env.env.terrain.spawn_origins_m
    rows2, cols = np.asarray(promoted.info["terrain_row"]), np.asarray(promoted.info["terrain_col"])
    np.testing.assert_allclose(promoted.pipeline_state.qpos[:, :2], spawn[rows2, cols, :2], atol=0.31)


def test_a_flat_level_zero_takes_the_robots_demoted_from_level_one():
    runner = Runner(morphbench.make_env(0.0, "curriculum", "mujoco", seed=3, **{
        "curriculum.flat_level_zero": True, "curriculum.kinds": ["stairs_down"]}))
    state = runner.start(CURRICULUM_ROBOTS, seed=5)
    rows = np.asarray(state.info["terrain_row"])
    assert rows.min() >= 1 and rows.max() <= 5  # new robots still start on levels 1..5
    stepped = runner.step(state, jnp.zeros((CURRICULUM_ROBOTS, runner.env.action_size)))
    np.testing.assert_array_equal(stepped.metrics["terrain_level"], rows)  # row r is level r
    at_level_one = state.replace(info={**state.info, "terrain_row": jnp.ones_like(state.info["terrain_row"])})
    fallen = _end_episode(runner, at_level_one, walked_m=1.0, commanded_m=1.0, fell=True)
    np.testing.assert_array_equal(fallen.info["terrain_row"], 0)
    spawn = runner.env.terrain.spawn_origins_m
    np.testing.assert_allclose(fallen.pipeline_state.qpos[:, :2], np.broadcast_to(spawn[0, 0, :2], (CURRICULUM_ROBOTS, 2)),
                               atol=0.31)
    # From flat ground a robot climbs back to level 1 by crossing 4 m, and is demoted no lower.
    promoted = _end_episode(runner, fallen, walked_m=5.0, commanded_m=4.0)
    np.testing.assert_array_equal(promoted.info["terrain_row"], 1)
    kept = _end_episode(runner, fallen, walked_m=0.5, commanded_m=20.0)
    np.testing.assert_array_equal(kept.info["terrain_row"], 0)


def test_the_commanded_path_is_a_perfect_trackers(flat_mujoco):
    runner, steps = flat_mujoco[0.0], 40
    env = runner.env
    state = runner.start(FLAT_ROBOTS)
    command = jnp.array([0.6, -0.2, 0.8])  # a circle of radius 0.79 m
    state = env.set_command(state, command)
    start_xy, yaw0 = np.asarray(state.info["commanded_xy"]), np.asarray(state.info["commanded_yaw"])
    np.testing.assert_allclose(start_xy, state.pipeline_state.qpos[:, :2])
    state, _ = runner.hold(state, steps)
    dt = env.config.control_dt_s
    yaw = yaw0[:, None] + command[2] * dt * np.arange(steps)[None, :]
    vx, vy = float(command[0]), float(command[1])
    expected = start_xy + dt * np.stack([(np.cos(yaw) * vx - np.sin(yaw) * vy).sum(1),
                                         (np.sin(yaw) * vx + np.cos(yaw) * vy).sum(1)], axis=1)
    np.testing.assert_allclose(state.info["commanded_xy"], expected, atol=1e-5)
    np.testing.assert_allclose(state.info["commanded_yaw"], yaw0 + command[2] * dt * steps, atol=1e-5)
    # The chord, not the arc: 0.64 rad of turning makes the displacement 1.7% shorter than the path.
    path, turn = np.hypot(vx, vy) * dt * steps, float(command[2]) * dt * steps
    chord = np.linalg.norm(state.info["commanded_xy"] - start_xy, axis=1)
    np.testing.assert_allclose(chord, path * np.sin(turn / 2) / (turn / 2), rtol=1e-4)


def test_randomisation_changes_between_episodes_and_acts_on_the_physics(curriculum_env):
    env = curriculum_env.env
    state = curriculum_env.start(CURRICULUM_ROBOTS, seed=1)
    first = np.asarray(state.info["variant"])
    second = np.asarray(_end_episode(curriculum_env, state, 1.0, 0.0).info["variant"])
    assert len(set(first)) > 3 and np.mean(first != second) > 0.5
    pool_friction = [m.geom_friction[env.layout.terrain_geom, 0] for m in env.physics._variants]
    pool_mass = [m.body_mass[env.layout.base_body] for m in env.physics._variants]
    assert 0.3 <= min(pool_friction) < max(pool_friction) <= 1.25
    assert np.ptp(pool_mass) > 5.0 and np.all(np.abs(np.array(pool_mass) - env.layout.base_mass_kg) <= 5.0)
    # Robot 0 in two worlds: with a heavier base it sinks faster in one control step.
    light, heavy = int(np.argmin(pool_mass)), int(np.argmax(pool_mass))
    after = curriculum_env.first_robot_in_worlds(state, [light, heavy] * (CURRICULUM_ROBOTS // 2))
    assert float(after.pipeline_state.qvel[1, 2]) < float(after.pipeline_state.qvel[0, 2])


def test_same_seed_same_numbers(curriculum_env):
    # The same key gives the same trajectory ...
    runs = [curriculum_env.hold(curriculum_env.start(CURRICULUM_ROBOTS, seed=4), 5, 0.1)[0] for _ in range(2)]
    np.testing.assert_array_equal(runs[0].obs, runs[1].obs)
    np.testing.assert_array_equal(runs[0].reward, runs[1].reward)
    # ... and the same env seed the same randomised worlds (another seed, others).
    env = curriculum_env.env
    pools = [morphbench.env.physics.VariantPool.sample(env.physics._model, env.layout.base_body, 32,
                                                       (0.3, 1.25), (-5.0, 5.0), seed) for seed in (3, 3, 4)]
    np.testing.assert_array_equal(pools[0].friction, pools[1].friction)
    np.testing.assert_array_equal([m.geom_friction[env.layout.terrain_geom, 0] for m in env.physics._variants],
                                  pools[0].friction)
    assert not np.array_equal(pools[0].friction, pools[2].friction)


def test_metrics_report_every_reward_term(curriculum_env):
    state, _ = curriculum_env.hold(curriculum_env.start(CURRICULUM_ROBOTS), 3)
    terms = {k for k in state.metrics if k.startswith("reward/")}
    scales = curriculum_env.env.config.rewards
    weighted = {f.name for f in dataclasses.fields(scales) if getattr(scales, f.name) != 0.0}
    assert terms == {f"reward/{name}" for name in weighted}
    assert "feet_air_time" in weighted and "feet_clearance" not in weighted  # a term at weight 0 is off, not logged
    assert 1.0 <= float(state.metrics["terrain_level"].mean()) <= 5.0
    # Each family's level: the robot's own level under its column's family, NaN under the others.
    kinds = curriculum_env.env.terrain.kinds
    families = {k[len("terrain_level/"):]: np.asarray(v) for k, v in state.metrics.items() if k.startswith("terrain_level/")}
    assert set(families) == set(kinds) == {"smooth_slope", "rough_slope", "stairs_up", "stairs_down", "random_obstacles"}
    level, column = np.asarray(state.metrics["terrain_level"]), np.asarray(state.info["terrain_col"])
    for family, levels in families.items():
        own = np.array([kinds[c] == family for c in column])
        np.testing.assert_array_equal(levels[own], level[own])
        assert np.isnan(levels[~own]).all()
    assert sum(np.isfinite(v) for v in families.values()).tolist() == [1] * CURRICULUM_ROBOTS


def test_training_wrapper_is_vmap_only(curriculum_env):
    # The env resets itself, so Brax's EpisodeWrapper and AutoResetWrapper must stay out.
    wrapped = wrap_for_training(curriculum_env.env, episode_length=1000, action_repeat=1)
    assert isinstance(wrapped, VmapWrapper) and wrapped.env is curriculum_env.env
    with pytest.raises(MorphbenchError, match="repeats no actions"):
        wrap_for_training(curriculum_env.env, episode_length=1000, action_repeat=2)


def test_training_restarts_only_the_robots_that_are_done_as_vmap_would(curriculum_env):
    env = curriculum_env.env
    batched = jax.jit(wrap_for_training(env).step)
    assert restart_group_size(CURRICULUM_ROBOTS) == 1
    state, _ = curriculum_env.hold(curriculum_env.start(CURRICULUM_ROBOTS), 3, 0.1)
    action = jnp.full((CURRICULUM_ROBOTS, env.action_size), 0.1)
    last_step = env.config.steps(env.config.episode_length_s) - 1
    # None done, one (a gathered restart), two and all (the whole batch restarted).
    for ending in ([], [5], [2, 6], list(range(CURRICULUM_ROBOTS))):
        steps = state.info["steps"].at[jnp.asarray(ending, jnp.int32)].set(last_step)
        before = state.replace(info={**state.info, "steps": steps})
        expected, got = curriculum_env.step(before, action), batched(before, action)
        assert np.flatnonzero(np.asarray(got.done)).tolist() == ending
        restarted = np.asarray(got.info["steps"]) == 0
        assert np.flatnonzero(restarted).tolist() == ending
        assert np.array_equal(np.asarray(got.info["steps"])[~restarted], np.asarray(steps)[~restarted] + 1)
        # Everything to the bit but a restarted robot's observation noise, whose last bit XLA may
        # round differently inside the restart loop.
        np.testing.assert_array_equal(got.obs[~restarted], expected.obs[~restarted])
        np.testing.assert_allclose(got.obs, expected.obs, rtol=0, atol=1e-6)
        for (path, want), have in zip(jax.tree_util.tree_leaves_with_path(expected.replace(obs=0)),
                                      jax.tree.leaves(got.replace(obs=0))):
            # NaN where a metric does not describe a robot (another family's level) equals NaN.
            assert np.array_equal(np.asarray(want), np.asarray(have), equal_nan=True), jax.tree_util.keystr(path)


def test_flat_ground_is_a_plane_and_other_terrains_a_height_field(flat_mujoco, curriculum_env):
    import mujoco

    for runner in (flat_mujoco[0.15], curriculum_env):
        model, layout = runner.env.physics._model, runner.env.layout
        expected = mujoco.mjtGeom.mjGEOM_PLANE if runner is flat_mujoco[0.15] else mujoco.mjtGeom.mjGEOM_HFIELD
        assert model.geom_type[layout.terrain_geom] == expected
    # Standing on the plane, each foot has exactly one contact and the scan reads the base height.
    runner = flat_mujoco[0.15]
    state, _ = runner.hold(runner.start(FLAT_ROBOTS), 50)
    np.testing.assert_array_equal(np.asarray(state.pipeline_state.sensordata[:, runner.env.layout.foot_contact_adr]), 1)
    heights = state.obs[:, part_slices(runner.env._parts)["heights"]] / 5.0 + runner.env.config.height_obs_offset_m
    np.testing.assert_allclose(heights, np.asarray(state.pipeline_state.qpos[:, 2:3]).repeat(231, 1), atol=1e-5)


def test_commands_include_zeros_and_a_dead_band():
    env = morphbench.make_env(0.15, "flat", "mujoco", **QUIET)
    commands = np.asarray(jax.vmap(env._sample_command)(jax.random.split(jax.random.PRNGKey(0), 4000)))
    planar = np.linalg.norm(commands[:, :2], axis=1)
    assert not np.any((planar > 0) & (planar < env.config.commands.dead_band_mps))
    all_zero = np.all(commands == 0, axis=1).mean()
    assert 0.08 < all_zero < 0.12  # zero_probability 0.1
    assert np.abs(commands[:, 0]).max() > 0.95 and np.abs(commands[:, 2]).max() > 0.95  # the ranges are kept


def test_standing_still_earns_no_air_time_charge(flat_mujoco, curriculum_env):
    """A standing robot asked to walk is not charged for feet that flicker out of contact."""
    for runner in (flat_mujoco[0.15], curriculum_env):
        state = runner.start(FLAT_ROBOTS if runner is flat_mujoco[0.15] else CURRICULUM_ROBOTS)
        state = runner.env.set_command(state, jnp.array([0.5, 0.0, 0.0]))
        _, trajectory = runner.hold(state, runner.env.config.steps(3.0))
        air_time = np.array([np.asarray(s.metrics["reward/feet_air_time"]) for s in trajectory])
        assert np.all(air_time >= 0.0)


def test_heading_commands_steer_the_yaw_rate_towards_the_target():
    from morphbench.env import kinematics

    env = morphbench.make_env(0.0, "flat", "mujoco", **QUIET, **{"commands.heading_share": 0.3})
    quat = kinematics.yaw_quat(jnp.asarray(-3.0))
    walk = jnp.array([0.5, 0.1, 0.7])

    def steer(target, command=walk, follow=True):
        return np.asarray(env._steer(command, jnp.asarray(target), jnp.asarray(follow), quat))

    # The error wraps: from −3 rad to 3 rad is −0.283 rad the short way, ωz = 0.5 × error.
    assert steer(3.0)[2] == pytest.approx(0.5 * (6.0 - 2 * np.pi), abs=1e-5)
    assert steer(-1.0)[2] == pytest.approx(1.0)  # 2 rad of error: 1 rad/s, the range's end
    np.testing.assert_allclose(steer(3.0)[:2], walk[:2])  # planar command untouched
    assert steer(3.0, follow=False)[2] == pytest.approx(0.7)  # a yaw-rate command keeps its rate
    assert steer(3.0, command=jnp.array([0.0, 0.0, 0.7]))[2] == pytest.approx(0.7)  # turning in place stays
    follows = np.asarray(jax.vmap(env._sample_heading)(jax.random.split(jax.random.PRNGKey(1), 4000))[1])
    assert 0.27 < follows.mean() < 0.33  # heading_share 0.3


def test_a_heading_command_is_followed_in_the_episode_and_a_set_command_is_not():
    from morphbench.env import kinematics
    from morphbench.evaluate.settings import evaluation_task

    assert evaluation_task({"commands.heading_share": 1.0})["commands.heading_share"] == 0.0
    runner = Runner(morphbench.make_env(0.0, "flat", "mujoco", **QUIET, **{"commands.heading_share": 1.0}))
    state, _ = runner.hold(runner.start(FLAT_ROBOTS), 3)
    qpos = state.pipeline_state.qpos
    yaw = np.asarray(jax.vmap(kinematics.yaw)(qpos[:, 3:7] / jnp.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)))
    error = np.angle(np.exp(1j * (np.asarray(state.info["heading_target"]) - yaw)))
    command = np.asarray(state.info["command"])
    moving = np.any(command[:, :2] != 0, axis=1)
    assert moving.any()
    np.testing.assert_allclose(command[moving, 2], np.clip(0.5 * error[moving], -1, 1), atol=1e-4)
    assert np.asarray(state.info["follow_heading"]).all()
    fixed = runner.env.set_command(state, jnp.array([0.5, 0.0, 0.3]))
    fixed, _ = runner.hold(fixed, 2)
    np.testing.assert_allclose(np.asarray(fixed.info["command"]), [[0.5, 0.0, 0.3]] * FLAT_ROBOTS)


@pytest.mark.parametrize("stroke", [0.0, 0.15])
def test_the_task_scene_has_only_the_sensors_the_task_reads(flat_mujoco, stroke):
    env = flat_mujoco[stroke].env
    layout, model = env.layout, env.physics.model
    read = np.concatenate([layout.foot_pos_adr.ravel(), layout.foot_contact_adr, layout.leg_contact_adr,
                           [layout.base_contact_adr], layout.actuator_force_adr])
    assert sorted(read.tolist()) == list(range(model.nsensordata))
    # The robot model's IMU sensors, put back, change nothing of the physics, to the last bit.
    with_imu = build_task_model(Morphology(stroke), env.terrain, dropped_sensors=())
    assert with_imu.nsensordata == model.nsensordata + 16  # quaternion, gyro, accelerometer, two velocities
    models = (model, with_imu)
    datas = [mujoco.MjData(m) for m in models]
    for m, d in zip(models, datas):
        mujoco.mj_resetDataKeyframe(m, d, 0)
    rng = np.random.default_rng(0)
    for _ in range(200):  # 1 s of random targets: the feet land, slip and lift
        ctrl = layout.default_joint_pos + layout.action_scale * rng.uniform(-1, 1, layout.nu)
        for m, d in zip(models, datas):
            d.ctrl[:] = ctrl
            mujoco.mj_step(m, d)
    np.testing.assert_array_equal(datas[0].qpos, datas[1].qpos)
    np.testing.assert_array_equal(datas[0].qvel, datas[1].qvel)
    for i in range(model.nsensor):
        name = model.sensor(i).name
        np.testing.assert_array_equal(datas[0].sensor(name).data, datas[1].sensor(name).data, err_msg=name)


def test_a_rod_on_the_ground_is_a_leg_contact_on_both_engines(flat_mjx, flat_mujoco):
    # The prismatic body's rods collide with the terrain and count in the collision penalty with
    # thighs and shanks (plain Spot has no rod: 8 watched leg parts against 12).
    assert len(flat_mujoco[0.0].env.layout.leg_contact_adr) == 8
    layout = flat_mujoco[0.15].env.layout
    assert len(layout.leg_contact_adr) == 12  # leg by leg: thigh, shank, rod
    rods = layout.leg_contact_adr[2::3]
    for runner in (flat_mujoco[0.15], flat_mjx):
        state = runner.start(FLAT_ROBOTS)
        # Robot 0 lies on its right side (rolled 90° about x): both right legs lie flat, 5 mm
        # above the ground, so their thigh, shank, rod and foot all touch; its base does not.
        half = np.sqrt(0.5)
        qpos = state.pipeline_state.qpos.at[0, 2].set(0.055 + 0.110945 + 0.005).at[0, 3:7].set([half, half, 0, 0])
        state = state.replace(pipeline_state=state.pipeline_state._replace(qpos=qpos, qvel=0 * state.pipeline_state.qvel))
        state = runner.step(state, jnp.zeros((FLAT_ROBOTS, runner.env.action_size)))
        touching = np.asarray(state.pipeline_state.sensordata)[:, rods] > 0
        assert touching[0].tolist() == [False, True, False, True]  # fl, fr, hl, hr
        assert not touching[1].any()  # robot 1 stands on its feet
        assert float(state.metrics["reward/collision"][0]) < 0.0


def test_swing_peak_is_each_flights_highest_clearance_above_the_ground(flat_mujoco, curriculum_env):
    """info["swing_peak_m"] (what rewards.feet_swing_height charges at touch-down) is the running
    maximum of the foot sphere's lowest point above the ground under it, restarted on contact."""
    from morphbench.terrain.scan import terrain_height

    for runner, robots in ((flat_mujoco[0.15], FLAT_ROBOTS), (curriculum_env, CURRICULUM_ROBOTS)):
        env, layout = runner.env, runner.env.layout
        state = runner.start(robots)
        expected, last_contact, peaks = np.zeros((robots, 4)), np.zeros((robots, 4), bool), []
        for i in range(120):  # bound on every joint, flipping every 0.25 s: the feet leave the ground
            state = runner.step(state, jnp.full((robots, env.action_size), 1.0 if i // 12 % 2 else -1.0))
            sensors = np.asarray(state.pipeline_state.sensordata)
            feet = sensors[:, layout.foot_pos_adr]
            ground = np.asarray(terrain_height(env._field, jnp.asarray(feet[..., :2])))
            clearance = feet[..., 2] - layout.foot_radius_m - ground
            contact = sensors[:, layout.foot_contact_adr] > 0
            expected = np.maximum(expected, clearance)
            peaks += list(expected[(contact | last_contact) & (expected > 0)])  # flights ending now
            expected = np.where(contact | last_contact, 0.0, expected)
            last_contact = contact
            restarted = (np.asarray(state.done) > 0) & env.config.auto_reset
            expected[restarted], last_contact[restarted] = 0.0, False
            live = ~restarted
            np.testing.assert_allclose(np.asarray(state.info["swing_peak_m"])[live], expected[live], atol=1e-5)
        assert len(peaks) > robots and np.median(peaks) > 0.01
        standing = clearance[contact]
        assert np.all(np.abs(standing) < 0.02)  # a foot in contact is at the ground, give or take its sink


def test_the_foot_lift_terms_are_charged_as_computed_from_the_feet():
    """rewards.feet_clearance and feet_swing_height on a body bounding in place, against the same
    terms computed here from the foot sensors: speeds from the feet's displacement, a touch-down
    after any flight, nothing on the first step after a reset."""
    weights = {"rewards.feet_clearance": -1.0, "rewards.feet_swing_height": -1.0, "commands.zero_probability": 0.0}
    runner = Runner(morphbench.make_env(0.0, "flat", "mujoco", **QUIET, **weights))
    env, layout, dt = runner.env, runner.env.layout, runner.env.config.control_dt_s
    state = runner.start(FLAT_ROBOTS)
    state = env.set_command(state, jnp.array([0.6, 0.0, 0.0]))
    last_feet, last_contact, peak = None, np.zeros((FLAT_ROBOTS, 4), bool), np.zeros((FLAT_ROBOTS, 4))
    air = np.zeros((FLAT_ROBOTS, 4), bool)
    charged = []
    for i in range(60):
        state = runner.step(state, jnp.full((FLAT_ROBOTS, env.action_size), 0.8 if i // 10 % 2 else -0.8))
        sensors = np.asarray(state.pipeline_state.sensordata)
        feet = sensors[:, layout.foot_pos_adr]
        clearance = feet[..., 2] - layout.foot_radius_m  # a plane at z = 0
        speed = np.zeros((FLAT_ROBOTS, 4)) if last_feet is None else np.linalg.norm(feet[..., :2] - last_feet, axis=-1) / dt
        contact = sensors[:, layout.foot_contact_adr] > 0
        touching = contact | last_contact
        peak = np.maximum(peak, clearance)
        landed = touching & air
        swing = np.sum(np.square(peak / 0.1 - 1.0) * landed, axis=-1)
        lift = np.sum(np.abs(clearance - 0.1) * np.sqrt(speed), axis=-1)
        np.testing.assert_allclose(state.metrics["reward/feet_clearance"], -dt * lift, rtol=1e-4, atol=1e-6)
        np.testing.assert_allclose(state.metrics["reward/feet_swing_height"], -dt * swing, rtol=1e-4, atol=1e-6)
        charged.append(swing.sum())
        peak, air, last_contact, last_feet = np.where(touching, 0.0, peak), ~touching, contact, feet[..., :2]
    assert sum(charged) > 0  # touch-downs happened and were charged
