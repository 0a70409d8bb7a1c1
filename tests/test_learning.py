"""The learning test: the quick recipe, cut short, must teach Spot to walk forward when told to.

This is the guard against a change that silently stops learning (a reward sign, an observation
scale, a broken auto-reset): a few minutes of real PPO on the CPU, then the walking benchmark's
forward command. The budget and threshold come from snapshots of this very training every 10
iterations (docs/learning.md, "The learning test"): its deterministic policy, acting by its mean,
falls at 100–140 iterations, first walks steadily at 150 (3.5 m, none falling) and covers 4.0–5.4 m
in every snapshot from 160 to 400, none falling; this test stops at LEARNING_ITERATIONS and asks for
a fifth of the commanded distance.
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from morphbench.evaluate.walk import WALK_COMMANDS, walk_benchmark
from morphbench.train.config import resolve_config
from morphbench.evaluate.export import NumpyPolicy, export_numpy, export_policy
from morphbench.train.policy import load_policy
from morphbench.train.runner import train

LEARNING_ITERATIONS = 220
"""× 256 robots × 24 steps ≈ 1.35 M env steps: 70 iterations after the first snapshot that walked
steadily (150). The test guards seed 0's training, not every seed's: seeds differ in when they
first walk (docs/learning.md)."""
MIN_FORWARD_M = 1.0
"""Of 5 m commanded (0.5 m/s for 10 s); a standing policy covers about 0.05 m."""


@pytest.fixture(scope="module")
def learned_run(tmp_path_factory):
    config = resolve_config("quick", {"iterations": LEARNING_ITERATIONS, "checkpoint_every": LEARNING_ITERATIONS})
    return train(0.15, config, tmp_path_factory.mktemp("learning") / "run", seed=0, backend="mujoco",
                 print_fn=lambda _: None)


def test_the_quick_recipe_learns_to_walk_forward(learned_run):
    summary = walk_benchmark(learned_run, robots=8, commands=WALK_COMMANDS[:1])
    forward = summary["results"][0]
    assert forward["fell"] == 0, forward
    assert forward["mean_along"] >= MIN_FORWARD_M, forward


def test_the_numpy_export_of_a_learned_spread_policy_acts_as_it_does(learned_run, tmp_path):
    # The quick preset learns one spread per action (a parameter, not a network output): the export
    # carries it, so the NumPy policy's mean action is the JAX one.
    exported = NumpyPolicy(export_numpy(learned_run, tmp_path / "policy.npz", "latest"))
    assert exported.spread is not None and exported.spread.shape == (16,)
    obs = np.random.default_rng(0).normal(size=(16, 291)).astype(np.float32)
    np.testing.assert_allclose(exported(obs), np.asarray(load_policy(learned_run, "latest")(obs)), atol=1e-5)


def drive_exported(policy_path, interface_path, run_dir, command, duration_s: float):
    """Walk the robot in MuJoCo C with the ONNX policy, its interface file and the run's MJCF alone,
    as a program outside morphbench would: the observation is built from the interface's words.
    Flat ground at z = 0, so every scan point reads the base's height. Returns the base position and
    the observation of every control step."""
    import onnxruntime

    interface = json.loads(interface_path.read_text())
    model = mujoco.MjModel.from_xml_path(str(run_dir / interface["model_xml"]))
    data = mujoco.MjData(model)
    data.qpos[:] = interface["home_qpos"]
    session = onnxruntime.InferenceSession(str(policy_path))
    joints = [model.joint(name).id for name in interface["joints"]]
    qpos_adr, qvel_adr = model.jnt_qposadr[joints], model.jnt_dofadr[joints]
    actuator_of = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
    actuators = [actuator_of[j] for j in joints]
    scan = interface["observation"]["height_scan"]
    substeps = round(interface["control_dt_s"] / model.opt.timestep)
    last_action, rotation = np.zeros(len(joints)), np.empty(9)
    positions, observations = [], []
    for _ in range(round(duration_s / interface["control_dt_s"])):
        mujoco.mju_quat2Mat(rotation, data.qpos[3:7])
        to_body = rotation.reshape(3, 3).T
        values = {
            "command": np.asarray(command, float),
            "joint_pos": data.qpos[qpos_adr] - np.array(interface["default_joint_pos"]),
            "joint_vel": data.qvel[qvel_adr],
            "last_action": last_action,
            "gravity": to_body @ np.array([0.0, 0.0, -1.0]),
            "base_lin_vel": to_body @ data.qvel[0:3],
            "base_ang_vel": data.qvel[3:6],
            "heights": np.full(len(scan["points_forward_left_m"]), np.clip(data.qpos[2] - scan["offset_m"], -1, 1)),
        }
        obs = np.concatenate([values[part["name"]] * part["scale"] for part in interface["observation"]["parts"]])
        action, target = session.run(["action", "joint_target"], {"observation": obs.astype(np.float32)[None]})
        data.ctrl[actuators] = target[0]
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        last_action = action[0]
        positions.append(data.qpos[:3].copy())
        observations.append(obs.astype(np.float32))
    return np.array(positions), np.array(observations)


def test_the_onnx_export_alone_walks_the_robot_in_mujoco_c(learned_run, tmp_path):
    pytest.importorskip("onnxruntime")
    policy_path, interface_path = export_policy(learned_run, tmp_path / "policy.onnx", "onnx", "latest")
    positions, observations = drive_exported(policy_path, interface_path, learned_run, (0.5, 0.0, 0.0), 10.0)
    # The home pose faces +x: the forward command walks along x, as the walking benchmark's does.
    assert positions[:, 2].min() > 0.3, "the base came down: the robot fell"
    assert positions[-1, 0] - positions[0, 0] >= MIN_FORWARD_M
    # On the observations it met, the graph acts as the JAX policy does.
    import onnxruntime

    exported = onnxruntime.InferenceSession(str(policy_path)).run(["action"], {"observation": observations})[0]
    np.testing.assert_allclose(exported, np.asarray(load_policy(learned_run, "latest")(observations)), atol=1e-5)
