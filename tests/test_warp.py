"""MuJoCo Warp (MJX's `impl="warp"`, the "warp" backend) against MuJoCo C, on the curriculum's
height fields with the randomised worlds on: the contact-rich case Warp is built for. On a CPU,
Warp compiles its kernels for about two minutes the first time, so one env per engine is built
for the module."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import morphbench
from morphbench.errors import MorphbenchError

from env_runner import Runner

pytest.importorskip("warp", reason='the "warp" backend needs warp-lang (pip install -e ".[test]")')

# Randomisation stays on, so every robot has its own friction and base mass on both engines.
SETTINGS = {"noise.enabled": False, "auto_reset": False}
ROBOTS = 8


@pytest.fixture(scope="module")
def engines():
    return {backend: Runner(morphbench.make_env(0.15, "curriculum", backend, seed=3, robots=ROBOTS, **SETTINGS))
            for backend in ("warp", "mujoco")}


def _wiggle(runner: Runner, steps: int):
    return runner.hold(runner.start(ROBOTS, seed=2), steps, lambda i: 0.2 * np.sin(0.1 * i))[1]


def test_warp_agrees_with_mujoco_on_the_curriculum_height_fields(engines):
    warp_env, c_env = engines["warp"].env, engines["mujoco"].env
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
    warp = engines["warp"]
    # The same pool (seed 3) as MuJoCo C's, whose variants are MjModels to read the masses from.
    pool_mass = [m.body_mass[warp.env.layout.base_body] for m in engines["mujoco"].env.physics._variants]
    light, heavy = int(np.argmin(pool_mass)), int(np.argmax(pool_mass))
    after = warp.first_robot_in_worlds(warp.start(ROBOTS, seed=1), [light, heavy] * (ROBOTS // 2))
    # Robot 0 in two worlds: with the heavier base it sinks faster in one control step.
    assert float(after.pipeline_state.qvel[1, 2]) < float(after.pipeline_state.qvel[0, 2])


def test_warp_without_a_robot_count_is_refused_in_one_sentence():
    with pytest.raises(MorphbenchError, match="robots=N"):
        morphbench.make_env(0.0, "flat", "warp")
