"""MuJoCo Warp (MJX's `impl="warp"`, the "warp" backend) against MuJoCo C, on the curriculum's
height fields with the randomised worlds on: the contact-rich case Warp is built for. On a CPU,
Warp compiles its kernels for a few minutes, so one env per engine is built for the module."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import morphbench

pytest.importorskip("warp", reason='the "warp" backend needs warp-lang (pip install -e ".[test]")')

# Randomisation stays on, so every robot has its own friction and base mass on both engines.
SETTINGS = {"noise.enabled": False, "auto_reset": False}
ROBOTS = 8


@pytest.fixture(scope="module")
def engines():
    runners = {}
    for backend in ("warp", "mujoco"):
        env = morphbench.make_env(0.15, "curriculum", backend, seed=3, robots=ROBOTS, **SETTINGS)
        runners[backend] = (env, jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step)))
    return runners


def _wiggle(engine, steps: int):
    env, reset, step = engine
    state = reset(jax.random.split(jax.random.PRNGKey(2), ROBOTS))
    trajectory = []
    for i in range(steps):
        action = jnp.full((ROBOTS, env.action_size), 0.2 * np.sin(0.1 * i))
        state = step(state, action)
        trajectory.append(state)
    return trajectory


def test_warp_agrees_with_mujoco_on_the_curriculum_height_fields(engines):
    import mujoco

    warp_env, c_env = engines["warp"][0], engines["mujoco"][0]
    assert warp_env.backend == "warp"
    assert c_env.physics._model.geom_type[c_env.layout.terrain_geom] == mujoco.mjtGeom.mjGEOM_HFIELD
    steps = warp_env.config.steps(1.0)
    warp_traj, c_traj = _wiggle(engines["warp"], steps), _wiggle(engines["mujoco"], steps)
    assert len(set(np.asarray(warp_traj[0].info["variant"]).tolist())) > 3  # many worlds at once
    warp_qpos = np.array([s.pipeline_state.qpos for s in warp_traj])
    c_qpos = np.array([s.pipeline_state.qpos for s in c_traj])
    assert not any(bool(s.done.any()) for s in warp_traj + c_traj)
    # Float32 against float64 and two solvers: on rough tiles a foot that slips in one engine and
    # not the other (MuJoCo 4.1: 0.026 rad, 3.17: 0.08 rad, one robot of 8) sends a leg its own
    # way within 0.2 s, while the base stays within millimetres. The rest agree to 0.01 rad.
    gap = np.abs(warp_qpos - c_qpos)
    joint_gap = gap[:, :, 7:].max(axis=(0, 2))
    assert gap[:, :, 2].max() < 0.005
    assert np.median(joint_gap) < 0.01 and joint_gap.max() < 0.15
    # The task on top sees the same world: each robot's mean reward over the second agrees to
    # 0.002 (its rewards per step are 0 to 0.04 here; all but the slipping robot's to 1e-4).
    warp_reward = np.array([s.reward for s in warp_traj]).mean(axis=0)
    c_reward = np.array([s.reward for s in c_traj]).mean(axis=0)
    assert c_reward.max() > 0.01
    np.testing.assert_allclose(warp_reward, c_reward, atol=0.002)


def test_warp_applies_each_robots_base_mass(engines):
    env, reset, step = engines["warp"]
    state = reset(jax.random.split(jax.random.PRNGKey(1), ROBOTS))
    pool_mass = [m.body_mass[env.layout.base_body] for m in _c_variants(engines)]
    light, heavy = int(np.argmin(pool_mass)), int(np.argmax(pool_mass))
    same_start = jax.tree.map(lambda x: jnp.broadcast_to(x[:1], x.shape), state)
    variants = jnp.array([light, heavy] * (ROBOTS // 2))
    after = step(same_start.replace(info={**same_start.info, "variant": variants}),
                 jnp.zeros((ROBOTS, env.action_size)))
    # Robot 0 in two worlds: with the heavier base it sinks faster in one control step.
    assert float(after.pipeline_state.qvel[1, 2]) < float(after.pipeline_state.qvel[0, 2])


def _c_variants(engines):
    return engines["mujoco"][0].physics._variants  # the same pool, seed 3, as the Warp engine's


def test_warp_without_a_robot_count_is_refused_in_one_sentence():
    from morphbench.errors import MorphbenchError

    with pytest.raises(MorphbenchError, match="robots=N"):
        morphbench.make_env(0.0, "flat", "warp")
