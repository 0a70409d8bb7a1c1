"""Training: a smoke run's artefacts, the shared recipe, kill-and-resume, checkpoints, export."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from morphbench.cli import main
from morphbench.env import make_env, wrap_for_training
from morphbench.errors import MorphbenchError
from morphbench.train import checkpoint
from morphbench.train.config import recipe_hash, resolve_config, task_config, warmup_task_config
from morphbench.evaluate.export import NumpyPolicy, export_numpy, export_policy
from morphbench.train.policy import load_policy, load_training_state, squashed_mean
from morphbench.terrain.generators import TRAINING_KINDS
from morphbench.train.ppo import Learner

REQUIRED_COLUMNS = {"iteration", "env_steps", "wall_s", "episode_reward", "tracking_lin_vel", "tracking_ang_vel",
                    "terrain_level", "env_steps_per_s"}


def _rows(run_dir: Path) -> list[dict[str, str]]:
    with (run_dir / "metrics.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_smoke_run_writes_every_artefact(smoke_run):
    record = json.loads((smoke_run / "config.json").read_text())
    assert record["stroke_m"] == 0.15 and record["preset"] == "smoke" and record["backend"] == "mujoco"
    assert len(record["recipe_hash"]) == 16 and record["code"]["commit"]
    assert {"jax", "brax", "mujoco", "mujoco-mjx"} <= set(record["libraries"])
    assert record["device"]["platform"] == "cpu" and " family " in record["device"]["cpu"]
    assert (record["observation_size"], record["action_size"]) == (291, 16)
    assert sorted(p.name for p in (smoke_run / "model").iterdir()) == ["spot_stroke_150mm.urdf", "spot_stroke_150mm.xml"]
    rows = _rows(smoke_run)
    assert [int(r["iteration"]) for r in rows] == list(range(1, 7))
    assert REQUIRED_COLUMNS <= set(rows[0])
    assert {c for c in rows[0] if c.startswith("reward/")} >= {"reward/tracking_lin_vel", "reward/torques"}
    steps = [int(r["env_steps"]) for r in rows]
    assert steps == [256 * i for i in range(1, 7)]  # 32 envs × 8 steps per iteration
    assert all(float(r["env_steps_per_s"]) > 0 for r in rows)
    events = list((smoke_run / "tensorboard").glob("events.out.tfevents.*"))
    assert events and events[0].stat().st_size > 1000
    assert {p.name for p in (smoke_run / "checkpoints").iterdir()} == {"latest.npz", "best.npz", "tiles.npz"}
    assert record["morphology"] == {"stroke_m": 0.15, "foot_radius_m": 0.036, "actuator_mass_kg": 0.5, "slide_force_n": 500.0,
                                   "slider_mass_kg": 0.1, "slide_armature_kg": 1.0}


def test_resuming_with_another_body_is_refused_before_anything_is_written(smoke_run, tmp_path):
    from morphbench.morphology import Morphology
    from morphbench.train.runner import train

    copy = tmp_path / "copy"
    shutil.copytree(smoke_run, copy)
    before = {p: p.stat().st_mtime_ns for p in copy.rglob("*")}
    with pytest.raises(MorphbenchError, match="another recipe, body, seed or starting point"):
        train(Morphology(0.15, foot_radius_m=0.05), resolve_config("smoke"), copy, seed=0, backend="mujoco",
              resume=True, print_fn=lambda _: None)
    assert {p: p.stat().st_mtime_ns for p in copy.rglob("*")} == before


def test_a_warm_start_carries_weights_and_statistics_but_not_the_optimiser(smoke_run, tmp_path):
    from morphbench.train.runner import train

    source, _ = load_training_state(smoke_run, "best")
    run_dir = train(0.15, resolve_config("smoke", {"iterations": 1}), tmp_path / "warm", seed=1, backend="mujoco",
                    init_from=smoke_run, print_fn=lambda _: None)
    state, record = load_training_state(run_dir, "latest")
    assert record["init_from"] == {"run": str(smoke_run.resolve()), "checkpoint": "best", "preset": "smoke",
                                   "recipe_hash": recipe_hash(resolve_config("smoke")),
                                   "env_steps": int(source.env_steps)}
    # The observation statistics go on counting from the source's; the step count and Adam start at 0.
    assert int(state.normalizer_params.count) == int(source.normalizer_params.count) + 256
    assert int(state.env_steps) == 256 and int(state.optimizer_state[1].count) == 2 * 2
    first = state.params.policy["params"]["hidden_0"]["kernel"]
    moved = np.abs(np.asarray(first) - np.asarray(source.params.policy["params"]["hidden_0"]["kernel"]))
    assert moved.max() < 0.05  # four small SGD steps from the source's weights, not a new initialisation


@pytest.mark.parametrize("stroke, settings, message", [
    (0.0, {}, "a warm start keeps the body"),
    (0.15, {"ppo.policy_hidden_layers": [16, 16]}, "the networks must match"),
])
def test_a_warm_start_from_another_body_or_network_is_refused(smoke_run, tmp_path, stroke, settings, message):
    from morphbench.train.runner import train

    with pytest.raises(MorphbenchError, match=message):
        train(stroke, resolve_config("smoke", settings), tmp_path / "warm", init_from=smoke_run, backend="mujoco",
              print_fn=lambda _: None)
    assert not (tmp_path / "warm").exists()


def test_checkpoint_holds_the_whole_training_state(smoke_run):
    state, _ = load_training_state(smoke_run, "latest")
    assert int(state.iteration) == 6 and float(state.env_steps) == 6 * 256
    adam = state.optimizer_state[1]
    assert float(adam.hyperparams["learning_rate"]) != 1e-3  # the adaptive-KL rate moved and was kept
    assert int(adam.count) == 6 * 2 * 2  # iterations × epochs × minibatches
    assert np.any(np.asarray(state.normalizer_params.mean) != 0)  # the statistics were updated
    # A round trip is exact, optimiser moments included.
    copy_path = smoke_run.parent / "roundtrip.npz"
    checkpoint.save(copy_path, state)
    again = checkpoint.load(copy_path, state)
    for a, b in zip(jax.tree.leaves(state), jax.tree.leaves(again)):
        np.testing.assert_array_equal(a, b)


def test_numpy_export_matches_the_jax_policy(smoke_run, tmp_path):
    path = export_numpy(smoke_run, tmp_path / "policy.npz", "latest")
    obs = np.random.default_rng(0).normal(size=(16, 291)).astype(np.float32)
    actions = {}
    for action in ("mean", "mode"):
        exported = NumpyPolicy(path, action)(obs)
        np.testing.assert_allclose(exported, np.asarray(load_policy(smoke_run, "latest", action)(jnp.asarray(obs))),
                                   atol=1e-5)
        actions[action] = exported
    mean, mode = actions["mean"], actions["mode"]
    # The squashed mean never acts beyond the mode, and the smoke policy's wide spread (about 0.7)
    # shrinks it visibly.
    assert np.all(np.abs(mean) <= np.abs(mode) + 1e-6) and np.all(np.sign(mean) == np.sign(mode))
    assert np.abs(mode).mean() - np.abs(mean).mean() > 0.02


def test_the_onnx_export_acts_as_the_jax_policy_and_says_how_to_drive_the_robot(smoke_run, tmp_path):
    onnxruntime = pytest.importorskip("onnxruntime")
    record = json.loads((smoke_run / "config.json").read_text())
    obs = np.random.default_rng(1).normal(size=(32, record["observation_size"])).astype(np.float32)
    for action in ("mean", "mode"):
        policy_path, interface_path = export_policy(smoke_run, tmp_path / f"{action}.onnx", "onnx", "latest", action)
        assert interface_path == tmp_path / f"{action}.json"
        session = onnxruntime.InferenceSession(str(policy_path))
        exported, target = session.run(["action", "joint_target"], {"observation": obs})
        expected = np.asarray(load_policy(smoke_run, "latest", action)(jnp.asarray(obs)))
        np.testing.assert_allclose(exported, expected, atol=1e-5)
        interface = json.loads(interface_path.read_text())
        assert interface["action"] == action and interface["format"] == "onnx"
        low, high = np.array(interface["joint_target_low"]), np.array(interface["joint_target_high"])
        np.testing.assert_allclose(target, np.clip(np.array(interface["default_joint_pos"])
                                                   + np.array(interface["action_scale"]) * expected, low, high), atol=1e-5)
    # The interface describes the observation the run trained on, part by part, without gaps.
    parts = interface["observation"]["parts"]
    assert [p["name"] for p in parts][0] == "command" and parts[-1]["name"] == "heights"
    assert all(a["start"] + a["size"] == b["start"] for a, b in zip(parts, parts[1:]))
    assert interface["observation"]["size"] == parts[-1]["start"] + parts[-1]["size"] == record["observation_size"]
    assert len(interface["observation"]["height_scan"]["points_forward_left_m"]) == parts[-1]["size"] == 231
    assert len(interface["joints"]) == len(interface["action_scale"]) == record["action_size"] == 16
    assert sum(j.endswith("_ext") for j in interface["joints"]) == 4  # the four slides
    assert len(interface["home_qpos"]) == 7 + 16 and interface["body"]["stroke_m"] == 0.15
    assert (smoke_run / interface["model_xml"]).is_file() and interface["control_dt_s"] == 0.02


def test_the_export_command_writes_the_policy_and_its_interface_or_nothing(smoke_run, tmp_path, capsys):
    out = tmp_path / "policy.npz"
    assert main(["export", str(smoke_run), "--format", "numpy", "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out and sorted(p.name for p in tmp_path.iterdir()) == ["policy.json", "policy.npz"]
    obs = np.random.default_rng(2).normal(size=(4, 291)).astype(np.float32)
    np.testing.assert_allclose(NumpyPolicy(out)(obs), np.asarray(load_policy(smoke_run, "latest")(obs)), atol=1e-5)
    for argv, message in (
        (["--out", str(tmp_path / "p.npz")], "must end in .onnx"),  # the default format is onnx
        (["--format", "numpy", "--out", str(tmp_path / "p.onnx")], "must end in .npz"),
        (["--out", str(tmp_path / "missing" / "p.onnx")], "does not exist"),
        (["--format", "numpy", "--policy-action", "mode", "--out", str(tmp_path / "q.npz")], "carries both actions"),
    ):
        assert main(["export", str(smoke_run), *argv]) == 2, argv
        assert message in capsys.readouterr().err, argv
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.json", "policy.npz"]


def test_the_squashed_mean_is_the_tanh_normals_expected_action():
    z = np.linspace(-12, 12, 200_001)
    density = np.exp(-z**2 / 2) / np.sqrt(2 * np.pi)
    loc = np.array([-3.0, -1.0, -0.2, 0.0, 0.5, 1.5, 4.0], np.float32)
    for spread in (1e-3, 0.1, 0.5, 1.0, 2.0):
        scale = np.full_like(loc, spread)
        exact = np.trapezoid(np.tanh(loc[:, None] + spread * z) * density, z, axis=1)
        np.testing.assert_allclose(squashed_mean(loc, scale), exact, atol=2e-5)
        np.testing.assert_allclose(np.asarray(squashed_mean(jnp.asarray(loc), jnp.asarray(scale), jnp)), exact,
                                   atol=2e-5)
    np.testing.assert_allclose(squashed_mean(loc, np.full_like(loc, 1e-4)), np.tanh(loc), atol=1e-4)


def test_an_export_without_the_spread_acts_by_the_mode_only(smoke_run, tmp_path):
    path = export_numpy(smoke_run, tmp_path / "policy.npz", "latest")
    with np.load(path) as data:
        old = {k: data[k] for k in data.files if k not in ("min_std", "var_scale")}
    np.savez(tmp_path / "old.npz", **old)
    with pytest.raises(MorphbenchError, match="export it again"):
        NumpyPolicy(tmp_path / "old.npz")
    obs = np.zeros((2, 291), np.float32)
    np.testing.assert_allclose(NumpyPolicy(tmp_path / "old.npz", "mode")(obs), NumpyPolicy(path, "mode")(obs))


def test_the_recipe_is_the_same_for_both_strokes_apart_from_sizes():
    config = resolve_config("smoke")
    learners = {}
    for stroke in (0.0, 0.15):
        env = make_env(stroke, config.terrain, "mujoco", 0, **dict(config.task_overrides))
        learners[stroke] = Learner(wrap_for_training(env), config.ppo)
    shapes = {s: jax.tree.map(jnp.shape, l.init(0).params) for s, l in learners.items()}
    policy = {s: shapes[s].policy["params"] for s in shapes}
    assert policy[0.0]["hidden_0"]["kernel"] == (279, 32) and policy[0.15]["hidden_0"]["kernel"] == (291, 32)
    assert policy[0.0]["hidden_1"] == policy[0.15]["hidden_1"]  # same width and depth
    assert policy[0.0]["hidden_2"]["kernel"] == (32, 2 * 12) and policy[0.15]["hidden_2"]["kernel"] == (32, 2 * 16)
    assert learners[0.0].config == learners[0.15].config
    # One hash for both; any learning setting changes it.
    assert recipe_hash(config) == recipe_hash(resolve_config("smoke"))
    for change in ({"ppo.entropy_cost": 0.02}, {"iterations": 7}, {"task.rewards.torques": 0.0}):
        assert recipe_hash(resolve_config("smoke", change)) != recipe_hash(config)


def test_an_iteration_returns_the_types_it_takes_so_it_compiles_once():
    # A weakly typed leaf (a Python float's dtype) that comes back strongly typed from the first
    # iteration makes jit compile the whole iteration again for the second.
    config = resolve_config("quick")
    env = wrap_for_training(make_env(0.0, config.terrain, "mujoco", 0, **dict(config.task_overrides)))
    learner = Learner(env, config.ppo)
    inputs = (learner.init(0), learner.reset_envs(jax.random.PRNGKey(0)))
    outputs = jax.eval_shape(learner._iteration, *inputs)[:2]
    changed = [jax.tree_util.keystr(path) for (path, before), after
               in zip(jax.tree_util.tree_leaves_with_path(inputs), jax.tree.leaves(outputs))
               if jax.typeof(before) != jax.typeof(after)]
    assert changed == []


def test_the_batch_keeps_only_the_next_observation_ppo_reads():
    # Brax's loss bootstraps GAE from the value of the last step's next observation and reads no
    # other: the batch keeps that one, and its update is the one of the whole [env, time] layout.
    config = resolve_config("smoke")
    env = wrap_for_training(make_env(0.15, config.terrain, "mujoco", 0, **dict(config.task_overrides)))
    learner = Learner(env, config.ppo)
    state = learner.init(0)
    env_state, data, _ = jax.jit(learner.collect)(state, learner.reset_envs(jax.random.PRNGKey(1)), state.key)
    envs, steps = config.ppo.num_envs, config.ppo.unroll_length
    assert data.observation.shape == (envs, steps, env.observation_size)
    assert data.next_observation.shape == (envs, 1, env.observation_size)
    np.testing.assert_array_equal(data.next_observation[:, 0], env_state[0].obs)
    # Any earlier next observations at all (here: noise) leave the update as it is.
    earlier = jax.random.normal(jax.random.PRNGKey(2), (envs, steps - 1, env.observation_size))
    whole = data._replace(next_observation=jnp.concatenate([earlier, data.next_observation], axis=1))
    update = jax.jit(learner.update)
    for kept, full in zip(jax.tree.leaves(update(state, data, jax.random.PRNGKey(3))),
                          jax.tree.leaves(update(state, whole, jax.random.PRNGKey(3)))):
        np.testing.assert_array_equal(kept, full)


def test_scan_weights_can_start_at_zero_and_nothing_else_changes():
    config = resolve_config("smoke")
    env = wrap_for_training(make_env(0.0, config.terrain, "mujoco", 0, **dict(config.task_overrides)))
    random_start = Learner(env, config.ppo).init(0).params
    zero_config = dataclasses.replace(config.ppo, scan_weights_start_at_zero=True)
    zero_start = Learner(env, zero_config).init(0).params
    scan = env.observation_slices["heights"]
    assert scan == slice(48, 279)
    for random_net, zero_net in ((random_start.policy, zero_start.policy), (random_start.value, zero_start.value)):
        first, first_zero = (np.asarray(n["params"]["hidden_0"]["kernel"]) for n in (random_net, zero_net))
        assert np.all(first_zero[scan] == 0) and np.all(first[scan] != 0)
        np.testing.assert_array_equal(first_zero[:scan.start], first[:scan.start])  # same draw elsewhere
        for name in ("hidden_1", "hidden_2"):
            np.testing.assert_array_equal(zero_net["params"][name]["kernel"], random_net["params"][name]["kernel"])
    assert recipe_hash(dataclasses.replace(config, ppo=zero_config)) != recipe_hash(config)
    # With an asymmetric critic the value network's own scan starts at zero too.
    critic_env = make_env(0.0, config.terrain, "mujoco", 0, privileged_critic=True, **dict(config.task_overrides))
    critic_zero = Learner(wrap_for_training(critic_env), dataclasses.replace(zero_config, privileged_critic=True)).init(0)
    value_first = np.asarray(critic_zero.params.value["params"]["hidden_0"]["kernel"])
    critic_slices = critic_env.observation_slices
    assert np.all(value_first[critic_slices["heights"]] == 0) and np.all(value_first[critic_slices["critic_heights"]] == 0)
    assert np.all(value_first[critic_slices["critic_gravity"]] != 0)
    assert np.all(np.asarray(critic_zero.params.policy["params"]["hidden_0"]["kernel"])[scan] == 0)


def test_missing_and_corrupt_checkpoints_are_clear_errors(smoke_run, tmp_path, capsys):
    broken = tmp_path / "broken"
    (broken / "checkpoints").mkdir(parents=True)
    (broken / "config.json").write_text((smoke_run / "config.json").read_text())
    with pytest.raises(MorphbenchError, match="No checkpoint"):
        load_training_state(broken, "latest")
    (broken / "checkpoints" / "latest.npz").write_bytes(b"not a zip file")
    with pytest.raises(MorphbenchError, match="corrupt"):
        load_training_state(broken, "latest")
    assert main(["train", "--stroke", "0.15", "--preset", "smoke", "--out", str(broken), "--resume"]) == 2
    assert "corrupt" in capsys.readouterr().err
    with pytest.raises(MorphbenchError, match="not a training run"):
        load_policy(tmp_path)


def test_kill_and_resume_gives_a_continuous_metrics_file(tmp_path):
    run_dir = tmp_path / "killed"
    command = [sys.executable, "-m", "morphbench", "train", "--stroke", "0", "--preset", "smoke", "--out",
               str(run_dir), "--backend", "mujoco", "--set", "iterations=80", "--set", "checkpoint_every=10"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 240
    while time.time() < deadline:  # kill it between checkpoints, mid-run
        rows = _rows(run_dir) if (run_dir / "metrics.csv").exists() else []
        if len(rows) >= 30:
            break
        time.sleep(0.2)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    before = _rows(run_dir)
    assert 30 <= len(before) < 80, "the run was not killed mid-way"
    saved, _ = load_training_state(run_dir, "latest")
    saved_iteration = int(saved.iteration)
    assert saved_iteration % 10 == 0 and saved_iteration <= len(before)

    resumed = subprocess.run(command + ["--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f"resuming from iteration {saved_iteration}" in resumed.stdout
    after = _rows(run_dir)
    assert [int(r["iteration"]) for r in after] == list(range(1, 81))  # none missing, none twice
    assert after[:saved_iteration] == before[:saved_iteration]  # the saved history is untouched
    assert [int(r["env_steps"]) for r in after] == [256 * i for i in range(1, 81)]
    assert float(after[saved_iteration]["wall_s"]) > float(after[saved_iteration - 1]["wall_s"])


def test_a_learned_action_spread_is_one_per_action_and_starts_where_it_is_set():
    # action_std="parameter": the tanh-normal's spread is a parameter, the same in every state;
    # the default takes it from the network, so it differs from state to state.
    from morphbench.train.config import PPOConfig
    from morphbench.train.ppo import initial_training_state, make_network, make_optimizer

    obs = jnp.asarray(np.random.default_rng(0).normal(size=(8, 10)), jnp.float32)
    spreads = {}
    for source in ("network", "parameter"):
        config = PPOConfig(policy_hidden_layers=(16, 16), value_hidden_layers=(16,), action_std=source,
                           initial_action_std=0.4)
        network = make_network(10, 4, config)
        state = initial_training_state(network, make_optimizer(config), 10, 0)
        params = network.policy_network.apply(state.normalizer_params, state.params.policy, obs)
        assert params.shape == (8, 8)
        spreads[source] = np.asarray(network.parametric_action_distribution.create_dist(params).scale)
        if source == "parameter":
            layers = state.params.policy["params"]
            assert set(layers) == {"hidden_0", "hidden_1", "hidden_2", "spread"}  # Brax's layer names
            assert layers["hidden_2"]["kernel"].shape == (16, 4)  # the mean alone

            def log_prob(spread):
                policy = {"params": {**layers, "spread": spread}}
                out = network.policy_network.apply(state.normalizer_params, policy, obs)
                return network.parametric_action_distribution.log_prob(out, jnp.zeros((8, 4))).sum()

            assert np.all(np.asarray(jax.grad(log_prob)(layers["spread"])) != 0)  # PPO's loss reaches it
    np.testing.assert_allclose(spreads["parameter"], 0.4, rtol=1e-5)
    assert np.ptp(spreads["network"], axis=0).min() > 1e-3  # one spread per state


def test_one_writer_per_run_a_second_training_or_an_evaluation_is_refused(tmp_path):
    """Two writers for real: a training runs; a second training of the same run and an evaluation
    of it are refused in one sentence; once the first is killed, its lock is gone with it."""
    import pandas as pd

    run = tmp_path / "run"
    command = [sys.executable, "-m", "morphbench", "train", "--stroke", "0", "--preset", "smoke",
               "--set", "iterations=100000", "--out", str(run)]
    first = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 600
        while not (run / "checkpoints" / "latest.npz").exists():
            assert first.poll() is None, first.stderr.read()[-2000:]
            assert time.monotonic() < deadline
            time.sleep(0.5)
        second = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=600)
        assert second.returncode == 2, second.stderr[-2000:]
        assert "is being written by another morphbench process" in second.stderr
        evaluation = subprocess.run([sys.executable, "-m", "morphbench", "evaluate", str(run), "--terrains", "flat",
                                     "--runs", "1", "--duration", "1"], capture_output=True, text=True, timeout=600)
        assert evaluation.returncode == 2 and "being written" in evaluation.stderr, evaluation.stderr[-2000:]
        assert first.poll() is None  # the first writer went on undisturbed
    finally:
        first.kill()
        first.wait()
    iterations = pd.read_csv(run / "metrics.csv")["iteration"]
    assert list(iterations) == list(range(1, len(iterations) + 1))  # one writer: each iteration once
    assert not (run / "eval").exists()
    after = subprocess.run([sys.executable, "-m", "morphbench", "evaluate", str(run), "--terrains", "flat",
                            "--runs", "1", "--duration", "1"], capture_output=True, text=True, timeout=600)
    assert after.returncode == 0, after.stderr[-2000:]
    assert (run / "eval" / "cot.csv").exists()


def test_the_shipped_studies_keep_their_recipe_hash():
    # A setting added later (config.LATER_SETTINGS) is hashed only when it differs from what the
    # shipped runs trained with, so the presets still hash as those runs.
    for study in ("quick", "terrain"):
        for config_path in (Path(__file__).parents[1] / "morphbench" / "policies" / study / "runs").glob("*/config.json"):
            record = json.loads(config_path.read_text())
            assert recipe_hash(resolve_config(record["preset"])) == record["recipe_hash"], config_path
    terrain = recipe_hash(resolve_config("terrain"))
    for later in ({"ppo.privileged_critic": True}, {"task.rewards.feet_swing_height": -0.05},
                  {"warmup.task.rewards.feet_swing_height": -0.05}, {"task.feet_swing_height_target_m": 0.12},
                  {"task.curriculum.stairs_tread_m": 0.3}, {"task.curriculum.flat_level_zero": False}):
        assert recipe_hash(resolve_config("terrain", later)) != terrain, later
    assert recipe_hash(resolve_config("terrain", {"task.rewards.feet_swing_height": 0.0})) == terrain


def test_warmup_task_settings_change_the_warmup_stage_alone():
    config = resolve_config("terrain", {"warmup.task.rewards.feet_swing_height": -0.05})
    assert warmup_task_config(config).rewards.feet_swing_height == -0.05
    assert warmup_task_config(config).noise.height_m == 0.0  # the preset's own warm-up change is kept
    assert task_config(config).rewards.feet_swing_height == 0.0
    with pytest.raises(MorphbenchError, match="warmup.task.NAME"):
        resolve_config("terrain", {"warmup.task_overrides": ()})
    with pytest.raises(MorphbenchError, match="must share task.action_scale_rad"):
        resolve_config("terrain", {"task.action_scale_rad": 0.5})  # one policy, two meanings of its actions
    both = resolve_config("terrain", {"task.action_scale_rad": 0.5, "warmup.task.action_scale_rad": 0.5})
    assert warmup_task_config(both).action_scale_rad == task_config(both).action_scale_rad == 0.5
    with pytest.raises(MorphbenchError, match="rewards.feet_swing_heigth"):
        resolve_config("terrain", {"warmup.task.rewards.feet_swing_heigth": -0.05})


def test_the_privileged_critic_reads_the_clean_state_and_the_world_and_the_policy_does_not():
    config = resolve_config("smoke", {"ppo.privileged_critic": True, "ppo.action_std": "parameter"})
    plain_env = make_env(0.15, "curriculum", "mujoco", 0)
    env = make_env(0.15, "curriculum", "mujoco", 0, privileged_critic=True, **{"noise.enabled": False})
    noisy = make_env(0.15, "curriculum", "mujoco", 0, privileged_critic=True)
    assert env.policy_observation_size == plain_env.observation_size == 291
    # The parts with noise again, noise-free (16 joints: 16 + 16 + 3 + 3 + 3 + 231), then friction and mass.
    assert env.observation_size == 291 + 272 + 2
    slices = env.observation_slices
    state = env.reset(jax.random.PRNGKey(3))
    obs = np.asarray(state.obs)
    for name in ("joint_pos", "joint_vel", "gravity", "base_lin_vel", "base_ang_vel", "heights"):
        np.testing.assert_array_equal(obs[slices["critic_" + name]], obs[slices[name]])
    noisy_obs = np.asarray(noisy.reset(jax.random.PRNGKey(3)).obs)
    np.testing.assert_array_equal(noisy_obs[291:], obs[291:])  # the same robot, its critic part noise-free
    assert np.abs(noisy_obs[slices["heights"]] - obs[slices["heights"]]).max() > 0.1  # the policy's is not
    # The world is the variant's: friction in the randomised range, kg added to the base × 0.2.
    variant = int(state.info["variant"])
    friction, added = obs[slices["critic_friction"]][0], obs[slices["critic_added_mass"]][0] / 0.2
    assert 0.3 <= friction <= 1.25 and -5.0 <= added <= 5.0
    assert [friction, added] == pytest.approx(np.asarray(env._worlds[variant]).tolist(), abs=1e-6)

    learner = Learner(wrap_for_training(env), config.ppo)
    state = learner.init(0)
    assert state.params.policy["params"]["hidden_0"]["kernel"].shape[0] == 291
    assert state.params.value["params"]["hidden_0"]["kernel"].shape[0] == 565
    network, params = learner.network, state.params
    full = jnp.asarray(np.random.default_rng(0).normal(size=(4, 565)), jnp.float32)
    other_critic = full.at[:, 291:].add(1.0)
    policy = lambda o: network.policy_network.apply(state.normalizer_params, params.policy, o)  # noqa: E731
    value = lambda o: network.value_network.apply(state.normalizer_params, params.value, o)  # noqa: E731
    # The policy reads its own part: the same for the whole vector, the part alone or another critic part.
    np.testing.assert_array_equal(policy(full), policy(full[:, :291]))
    np.testing.assert_array_equal(policy(full), policy(other_critic))
    assert np.abs(np.asarray(value(full) - value(other_critic))).min() > 0


def test_opening_the_scan_opens_the_critics_scan_too():
    from morphbench.train.ppo import open_scan

    config = resolve_config("smoke", {"ppo.privileged_critic": True, "ppo.action_std": "parameter"})
    env = make_env(0.0, "curriculum", "mujoco", 0, privileged_critic=True)
    state = Learner(wrap_for_training(env), config.ppo).init(0)
    slices = env.observation_slices
    opened = open_scan(state, slices["heights"], 0.5, slices["critic_heights"])
    policy_first = np.asarray(opened.params.policy["params"]["hidden_0"]["kernel"])
    value_first = np.asarray(opened.params.value["params"]["hidden_0"]["kernel"])
    for first, scans in ((policy_first, [slices["heights"]]), (value_first, [slices["heights"], slices["critic_heights"]])):
        for scan in scans:
            assert np.all(first[scan] == 0)
        assert np.all(first[: slices["heights"].start] != 0)
    assert np.all(value_first[slices["critic_friction"]] != 0)
    std = np.asarray(opened.normalizer_params.std)
    assert np.all(std[slices["heights"]] == 0.5) and np.all(std[slices["critic_heights"]] == 0.5)
    assert np.all(std[slices["critic_friction"]] == np.asarray(state.normalizer_params.std)[slices["critic_friction"]])


def test_a_run_with_a_privileged_critic_evaluates_and_exports_on_the_policys_observation(tmp_path):
    # Warm-up then the map (the scan opened in both networks), then every reader of the run: they
    # build the evaluation's env, which gives the paper's observation alone.
    from morphbench import rundir
    from morphbench.evaluate.protocol import evaluation_env, run_task

    run_dir = tmp_path / "critic"
    assert main(["train", "--stroke", "0", "--preset", "smoke", "--out", str(run_dir), "--backend", "mujoco",
                 "--set", "ppo.privileged_critic=true", "--set", "terrain=curriculum",
                 "--set", "warmup.iterations=2", "--set", "iterations=4"]) == 0
    run = rundir.read_run(run_dir)
    assert (run.observation_size, run.policy_observation_size) == (279 + 264 + 2, 279)
    # The map's families get their own level columns when the map stage starts: blank on flat ground.
    rows = _rows(run_dir)
    families = [c for c in rows[0] if c.startswith("terrain_level/")]
    assert sorted(families) == sorted(f"terrain_level/{k}" for k in TRAINING_KINDS)
    assert [r[families[0]] for r in rows[:2]] == ["", ""] and [float(r["terrain_level"]) for r in rows[:2]] == [0, 0]
    for row in rows[2:]:
        levels = [float(row[c]) for c in families if row[c] != "nan"]
        assert levels and all(1 <= v <= 12 for v in levels)
        assert min(levels) <= float(row["terrain_level"]) <= max(levels)
    env, reset, step, _ = evaluation_env(run.body, "eval:smooth_slope", 0, run_task(run))
    assert env.observation_size == 279
    policy = load_policy(run_dir, "latest")
    state = reset(jax.random.split(jax.random.PRNGKey(0), 2))
    for _ in range(3):
        action = policy(state.obs)
        assert action.shape == (2, 12) and np.all(np.isfinite(np.asarray(action)))
        state = step(state, action)
    path = export_numpy(run_dir, tmp_path / "policy.npz", "latest")
    obs = np.asarray(state.obs)
    np.testing.assert_allclose(NumpyPolicy(path)(obs), np.asarray(policy(state.obs)), atol=1e-5)


def test_the_cpu_identity_names_family_model_and_vector_unit(tmp_path):
    from morphbench.train.provenance import cpu_identity

    cpuinfo = tmp_path / "cpuinfo"
    processor = "vendor_id\t: AuthenticAMD\ncpu family\t: {family}\nmodel\t\t: {model}\nflags\t\t: fpu sse2 {flags}\n\n"
    cpuinfo.write_text(processor.format(family=26, model=2, flags="avx avx2 avx512f") * 2)
    assert cpu_identity(cpuinfo) == "AuthenticAMD family 26 model 2, avx512f"
    cpuinfo.write_text(processor.format(family=25, model=1, flags="avx avx2"))
    assert cpu_identity(cpuinfo) == "AuthenticAMD family 25 model 1, avx2"
    assert cpu_identity(tmp_path / "absent") != ""


def test_a_warm_up_may_train_fewer_robots_than_the_map(tmp_path):
    # The warm-up is the quick recipe; the map may take more robots per iteration (warmup.num_envs).
    run_dir = tmp_path / "stages"
    assert main(["train", "--stroke", "0", "--preset", "smoke", "--out", str(run_dir), "--backend", "mujoco",
                 "--set", "warmup.iterations=2", "--set", "iterations=4", "--set", "warmup.num_envs=16"]) == 0
    rows = _rows(run_dir)
    assert [int(r["env_steps"]) for r in rows] == [128, 256, 512, 768]  # 16 robots × 8 steps, then 32 × 8
    record = json.loads((run_dir / "config.json").read_text())
    assert record["num_timesteps"] == 768 and record["train"]["warmup"]["num_envs"] == 16
    smoke = resolve_config("smoke", {"warmup.iterations": 2})
    assert recipe_hash(resolve_config("smoke", {"warmup.iterations": 2, "warmup.num_envs": 0})) == recipe_hash(smoke)
    assert recipe_hash(resolve_config("smoke", {"warmup.iterations": 2, "warmup.num_envs": 16})) != recipe_hash(smoke)
    with pytest.raises(MorphbenchError, match="warmup.num_envs must be a multiple of ppo.num_minibatches"):
        resolve_config("smoke", {"warmup.iterations": 2, "warmup.num_envs": 15})


def test_a_resumed_run_puts_its_robots_back_on_the_curriculum_levels_they_had_reached(tmp_path, monkeypatch):
    # Fresh episodes would draw levels 1..initial_max_level again and throw the curriculum's
    # progress away; the checkpoint's tiles.npz keeps each robot's tile.
    from morphbench.train import runner

    class Stop(Exception):
        pass

    def stop_at_iteration_5(line: str):
        if line.startswith("iter     5/"):
            raise Stop

    config = resolve_config("smoke", {"terrain": "curriculum"})
    run_dir = tmp_path / "map"
    with pytest.raises(Stop):
        runner.train(0.0, config, run_dir, backend="mujoco", print_fn=stop_at_iteration_5)
    saved = dict(np.load(run_dir / "checkpoints" / runner.TILES))
    assert int(saved[".iteration"]) == int(load_training_state(run_dir, "latest")[0].iteration) == 4
    rows = saved[".terrain_row"]
    assert rows.shape == (32,) and rows.min() >= 0 and len(set(rows.tolist())) > 1

    given = []
    reset_envs = Learner.reset_envs

    def spy(self, key, tiles=None):
        env_state = reset_envs(self, key, tiles)
        given.append(np.asarray(env_state[0].info["terrain_row"]))
        return env_state

    monkeypatch.setattr(Learner, "reset_envs", spy)
    # As if another checkout and host had started the run: config.json keeps them, and lists this one.
    record = json.loads((run_dir / "config.json").read_text())
    started = {"commit": "0" * 40, "dirty": False}
    (run_dir / "config.json").write_text(json.dumps({**record, "code": started,
                                                     "device": {**record["device"], "host": "first-host"}}))
    lines = []
    runner.train(0.0, config, run_dir, backend="mujoco", resume=True, print_fn=lines.append)
    assert "resuming from iteration 4 (1,024 env steps)" in lines
    record = json.loads((run_dir / "config.json").read_text())
    assert record["code"] == started and record["device"]["host"] == "first-host"
    [resumed] = record["resumed"]
    assert resumed["from_iteration"] == 4 and resumed["code"]["commit"] != started["commit"]
    assert resumed["device"]["host"] != "first-host" and resumed["libraries"]["mujoco"] == record["libraries"]["mujoco"]
    np.testing.assert_array_equal(given[-1], rows)  # every robot starts on its saved tile
    assert not any("no robot tiles" in line for line in lines)

    # Without the file (a checkpoint from before tiles were saved) the robots start on fresh levels, and it says so.
    (run_dir / "checkpoints" / runner.TILES).unlink()
    lines.clear()
    runner.train(0.0, config, run_dir, backend="mujoco", resume=True, print_fn=lines.append)
    assert any(line.startswith("no robot tiles saved") for line in lines)
    assert given[-1].max() < 5  # rows 0..4 hold levels 1..5, the first levels' draw
