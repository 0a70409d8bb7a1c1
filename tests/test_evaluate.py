"""Evaluation: the CoT function, the protocol's tables, determinism, errors, and rendering."""

from __future__ import annotations

import shutil
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pandas as pd
import pytest

import morphbench
from morphbench.cli import main
from morphbench.errors import MorphbenchError
from morphbench.evaluate.protocol import COT_COLUMNS, MIN_COMMAND_SPEED_MPS, evaluate, evaluation_commands
from morphbench.evaluate.settings import evaluation_task

TRACKING_COLUMNS = {"t", "terrain", "run", "cmd_vx", "cmd_vy", "cmd_wz", "vx", "vy", "wz", "base_height",
                    "desired_height", "fl_ext", "fr_ext", "hl_ext", "hr_ext"}


def test_cost_of_transport_on_a_hand_computed_case():
    force = [[2.0, 3.0], [1.0, -4.0]]
    velocity = [[1.0, 1.0], [2.0, 1.0]]  # powers [2, 3] and [2, −4]: the −4 does not count
    cot = morphbench.cost_of_transport(force, velocity, total_mass_kg=10.0, speed_mps=[1.0, 3.0])
    assert cot == pytest.approx(((2 + 3) + 2) / 2 / (10.0 * 9.81 * 2.0))


def test_negative_power_never_counts():
    braking = morphbench.cost_of_transport([[5.0, -5.0]], [[1.0, 1.0]], 1.0, [1.0], g=1.0)
    assert braking == pytest.approx(5.0)  # not 0: the braking actuator recovers nothing
    assert morphbench.cost_of_transport([[-5.0]], [[1.0]], 1.0, [1.0]) == 0.0


def test_cost_of_transport_refuses_bad_input():
    with pytest.raises(MorphbenchError, match="mean speed is zero"):
        morphbench.cost_of_transport([[1.0]], [[1.0]], 1.0, [0.0])
    with pytest.raises(MorphbenchError, match="must be"):
        morphbench.cost_of_transport([[1.0, 2.0]], [[1.0]], 1.0, [1.0])


def test_commands_are_fast_enough_and_depend_on_the_seed_only():
    commands = evaluation_commands(3, 50)
    assert commands.shape == (50, 2, 3)
    assert np.hypot(commands[..., 0], commands[..., 1]).min() >= MIN_COMMAND_SPEED_MPS
    np.testing.assert_array_equal(commands, evaluation_commands(3, 50))
    assert not np.array_equal(commands, evaluation_commands(4, 50))


@pytest.fixture(scope="module")
def evaluated(smoke_run):
    evaluate(smoke_run, ("flat", "stairs_up"), runs=2, duration_s=2.0, seed=1, print_fn=lambda _: None)
    return pd.read_csv(smoke_run / "eval" / "cot.csv"), pd.read_parquet(smoke_run / "eval" / "tracking.parquet")


def test_evaluation_writes_both_tables(evaluated):
    cot, tracking = evaluated
    assert list(cot.columns) == COT_COLUMNS
    assert sorted(zip(cot["terrain"], cot["run"])) == [("flat", 0), ("flat", 1), ("stairs_up", 0), ("stairs_up", 1)]
    assert (cot["stroke_m"] == 0.15).all() and (cot["seed"] == 1).all()
    assert cot["fell"].dtype == bool
    stood = cot[~cot["fell"]]
    assert np.isfinite(stood["cot"]).all() and (stood["cot"] > 0).all()
    assert set(tracking.columns) == TRACKING_COLUMNS
    assert (tracking["desired_height"] == 0.47).all()
    one = tracking[(tracking["terrain"] == "flat") & (tracking["run"] == 0)]
    if not cot[(cot.terrain == "flat") & (cot.run == 0)]["fell"].item():
        assert len(one) == 100 and one["t"].iloc[-1] == pytest.approx(2.0)


def test_the_protocol_records_how_the_policy_acted_and_the_mode_is_another_policy(evaluated, smoke_run, tmp_path):
    import json

    assert json.loads((smoke_run / "eval" / "protocol.json").read_text())["action"] == "mean"
    copy = tmp_path / "run"
    shutil.copytree(smoke_run, copy, ignore=shutil.ignore_patterns("eval"))
    evaluate(copy, ("flat",), runs=2, duration_s=2.0, seed=1, print_fn=lambda _: None, action="mode")
    assert json.loads((copy / "eval" / "protocol.json").read_text())["action"] == "mode"
    by_mode = pd.read_parquet(copy / "eval" / "tracking.parquet")
    by_mean = evaluated[1][evaluated[1]["terrain"] == "flat"]
    assert len(by_mode) == len(by_mean) and not np.allclose(by_mode["vx"], by_mean["vx"])
    with pytest.raises(MorphbenchError, match="policy action"):
        evaluate(copy, ("flat",), runs=1, duration_s=1.0, print_fn=lambda _: None, action="sample")


def test_the_two_command_phases_show_in_the_time_series(evaluated):
    _, tracking = evaluated
    run = tracking[(tracking["terrain"] == "stairs_up") & (tracking["run"] == 1)]
    first, second = run[run["t"] <= 1.0], run[run["t"] > 1.0]
    for phase in (first, second):
        assert phase[["cmd_vx", "cmd_vy", "cmd_wz"]].nunique().max() == 1  # constant within a half
    assert not np.allclose(first[["cmd_vx", "cmd_vy"]].iloc[0], second[["cmd_vx", "cmd_vy"]].iloc[0])
    np.testing.assert_allclose(first[["cmd_vx", "cmd_vy", "cmd_wz"]].iloc[0], evaluation_commands(1, 2)[1, 0])


def test_same_seed_same_cot(smoke_run, evaluated):
    cot, _ = evaluated
    evaluate(smoke_run, ("flat", "stairs_up"), runs=2, duration_s=2.0, seed=1, print_fn=lambda _: None)
    pd.testing.assert_frame_equal(pd.read_csv(smoke_run / "eval" / "cot.csv"), cot)


def test_an_adapted_policy_is_the_one_evaluated(smoke_run, evaluated, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(smoke_run, copy, ignore=shutil.ignore_patterns("eval"))
    seen = []

    def hold_the_home_pose(policy):
        def act(obs):
            seen.append(obs.shape)
            return jnp.zeros((obs.shape[0], 16))
        return act

    evaluate(copy, ("flat",), runs=2, duration_s=2.0, seed=1, print_fn=lambda _: None,
             adapt_policy=hold_the_home_pose)
    cot = pd.read_csv(copy / "eval" / "cot.csv")
    assert seen == [(2, 291)] * 100  # every control step of both runs went through the wrapper
    assert (cot["mean_speed_mps"] < 0.05).all() and not cot["fell"].any()
    trained = evaluated[0][evaluated[0]["terrain"] == "flat"]
    assert not np.allclose(cot["mean_speed_mps"], trained["mean_speed_mps"])
    # The ladder takes the same wrapper (blind_scan.py --levels blinds the policy through it).
    from morphbench.evaluate.ladder import evaluate_ladder

    seen.clear()
    evaluate_ladder(copy, ("smooth_slope",), (2,), runs=2, duration_s=2.0, seed=1, print_fn=lambda _: None,
                    adapt_policy=hold_the_home_pose)
    ladder = pd.read_csv(copy / "eval" / "ladder.csv")
    assert seen == [(2, 291)] * 100 and (ladder["mean_speed_mps"] < 0.05).all()


def test_unknown_terrains_and_runs_without_a_policy_are_clear_errors(smoke_run, tmp_path, capsys):
    assert main(["evaluate", str(smoke_run), "--terrains", "flat,lava"]) == 2
    assert "Unknown evaluation terrain lava" in capsys.readouterr().err
    assert main(["evaluate", str(tmp_path)]) == 2
    assert "not a training run" in capsys.readouterr().err
    (tmp_path / "config.json").write_text("{}")
    assert main(["evaluate", str(tmp_path)]) == 2
    assert "is not a morphbench run record" in capsys.readouterr().err
    (tmp_path / "config.json").write_text((smoke_run / "config.json").read_text())
    assert main(["evaluate", str(tmp_path)]) == 2
    assert "no trained policy" in capsys.readouterr().err


@pytest.fixture(scope="module")
def laddered(smoke_run):
    """The difficulty ladder from the CLI: two families at levels 2 and 12, 2 runs of 2 s."""
    import json

    assert main(["evaluate", str(smoke_run), "--levels", "12,2", "--terrains", "stairs_up,smooth_slope",
                 "--runs", "2", "--duration", "2", "--seed", "1"]) == 0
    return (pd.read_csv(smoke_run / "eval" / "ladder.csv"),
            json.loads((smoke_run / "eval" / "ladder.json").read_text()))


def test_the_ladder_runs_each_family_at_each_level_with_the_same_commands(laddered, smoke_run):
    from morphbench import rundir

    ladder, protocol = laddered
    assert list(ladder.columns) == rundir.LADDER_COLUMNS and len(ladder) == 2 * 2 * 2
    assert protocol == {"terrains": ["stairs_up", "smooth_slope"], "levels": [2, 12], "runs": 2, "duration_s": 2.0,
                        "seed": 1, "checkpoint": "latest", "action": "mean"}
    difficulty = ladder.groupby(["terrain", "level"])["difficulty"].first()
    assert difficulty["stairs_up", 2] == pytest.approx(0.05 + 0.30 / 11)  # the step height at level 2
    assert difficulty["stairs_up", 12] == pytest.approx(0.35) and difficulty["smooth_slope", 12] == pytest.approx(0.4)
    assert difficulty["smooth_slope", 2] == pytest.approx(0.05 + 0.35 / 11)
    assert (ladder["stroke_m"] == 0.15).all() and (ladder["seed"] == 1).all()
    assert (ladder["commanded_speed_mps"] >= MIN_COMMAND_SPEED_MPS * 0.99).all()
    # The commands depend on the seed and run only: wherever a run lasted, it was asked the same.
    whole = ladder[ladder["duration_s"] == 2.0]
    assert (whole.groupby("run")["commanded_speed_mps"].nunique() == 1).all()
    # The cot.csv of the protocol is not touched by the ladder.
    assert not (smoke_run / "eval" / "cot.csv").exists() or "level" not in pd.read_csv(smoke_run / "eval" / "cot.csv")


def test_ladder_levels_are_real_terrains_and_bad_levels_are_refused(smoke_run, capsys):
    from morphbench.env.build import make_terrain
    from morphbench.env.config import TaskConfig
    from morphbench.evaluate.settings import LADDER_LEVELS, ladder_levels

    low, _ = make_terrain("eval:stairs_up:2", TaskConfig())
    high, _ = make_terrain("eval:stairs_up:12", TaskConfig())
    def riser_m(terrain):  # the largest rise from one vertex to the next: the step height
        return float(np.abs(np.diff(terrain.heightfield.heights_m, axis=1)).max())

    assert riser_m(low) == pytest.approx(0.05 + 0.30 / 11, abs=0.005) and riser_m(high) == pytest.approx(0.35, abs=0.005)
    assert ladder_levels("auto", "curriculum") == LADDER_LEVELS and ladder_levels("auto", "flat") == ()
    assert ladder_levels("none", "curriculum") == () and ladder_levels("4, 2", "flat") == (2, 4)
    for bad, words in (("0", "level"), ("13", "level"), ("2,2", "twice"), ("", "is empty"), ("2,,4", "empty item"),
                       ("a", "whole levels")):
        assert main(["evaluate", str(smoke_run), "--levels", bad]) == 2, bad
        assert words in capsys.readouterr().err, bad
    assert main(["evaluate", str(smoke_run), "--levels", "2", "--terrains", "flat"]) == 2
    assert "training families" in capsys.readouterr().err


def test_evaluation_and_the_walk_replay_the_task_the_run_trained_on(tmp_path):
    """A run trained with changed task settings is evaluated on its own task, with only the
    protocol's changes (no noise, randomisation, pushes or resampled commands) on top."""
    from morphbench.evaluate.protocol import evaluation_env, run_task
    from morphbench.evaluate.walk import WALK_COMMANDS, walk_benchmark
    from morphbench.train.config import resolve_config
    from morphbench.rundir import read_run
    from morphbench.train.runner import train

    settings = {"iterations": 1, "task.action_scale_rad": 0.3, "task.commands.vx_mps": (-0.4, 0.6),
                "task.noise.joint_vel_radps": 0.5}
    run = train(0.0, resolve_config("smoke", settings), tmp_path / "run", backend="mujoco", print_fn=lambda _: None)
    env, *_ = evaluation_env(0.0, "eval:flat", 0, run_task(read_run(run)))
    assert env.config.action_scale_rad == 0.3 and env.config.commands.vx_mps == (-0.4, 0.6)
    np.testing.assert_allclose(env.layout.action_scale, 0.3)
    assert env.config.noise.joint_vel_radps == 0.5 and not env.config.noise.enabled
    assert not env.config.randomization.enabled and env.config.commands.resample_s is None
    assert not env.config.auto_reset
    summary = walk_benchmark(run, robots=4, duration_s=1.0, commands=WALK_COMMANDS[:1])
    walk_env, *_ = evaluation_env(0.0, "flat", 0, run_task(read_run(run)), spawn_at_centre=False)
    assert walk_env.config.action_scale_rad == 0.3
    forward = summary["results"][0]
    assert summary["action"] == "mean"
    assert forward["command"] == "forward" and forward["robots"] == 4 and forward["target"] == 0.5
    assert abs(forward["mean_along"]) < 0.3  # one iteration of training does not walk


def test_play_on_a_ladder_level_simulates_that_levels_tiling(smoke_run):
    from morphbench.evaluate.play import simulate

    def riser_m(rollout):  # the largest rise from one vertex to the next: the step height
        return float(np.abs(np.diff(rollout.env.terrain.heightfield.heights_m, axis=1)).max())

    low = simulate(smoke_run, "stairs_up", 0.1, level=2)
    paper = simulate(smoke_run, "stairs_up", 0.1)
    assert riser_m(low) == pytest.approx(0.05 + 0.30 / 11, abs=0.005)
    assert riser_m(paper) == pytest.approx(0.35, abs=0.005)
    assert len(low.qpos) == len(paper.qpos) > 0


def test_play_replays_the_evaluations_run_0_and_changes_command_where_it_does(smoke_run, tmp_path):
    # A picture of a fall must be the fall the evaluation counted: the same spawn, policy and
    # physics as the protocol's run 0, and the second command from the evaluation's half-way point,
    # not half-way through however much is rendered: 10 s before any evaluation (the protocol's
    # 20 s), and half of the duration in the run's eval/protocol.json after one.
    from morphbench.evaluate.play import simulate
    from morphbench.evaluate.protocol import rollout, run_task
    from morphbench.rundir import read_run
    from morphbench.train.policy import load_policy

    copy = tmp_path / "run"
    shutil.copytree(smoke_run, copy, ignore=shutil.ignore_patterns("eval"))
    shown = simulate(copy, "flat", 10.2, seed=1)
    run = read_run(copy)
    # A 0.8 s protocol changes command at 0.4 s: its first 0.4 s are the shown run's first 10 frames.
    measured = rollout(load_policy(run, "latest"), run.body, "flat", 2, 0.8, 1, run_task(run))
    np.testing.assert_allclose(shown.times_s[:10], 0.02 * np.arange(1, 20, 2))  # every second step, 25 frames/s
    np.testing.assert_allclose(shown.qpos[:10], measured["qpos"][:20:2, 0], atol=1e-6)
    first, second = evaluation_commands(1, 1)[0]
    assert (shown.commands[shown.times_s <= 10.0] == first).all()
    assert (shown.commands[shown.times_s > 10.0] == second).all() and (shown.times_s > 10.0).sum() == 5

    evaluate(copy, ("flat",), runs=2, duration_s=0.8, seed=1, print_fn=lambda _: None)
    replayed = simulate(copy, "flat", 0.8, seed=1)  # now the whole evaluated run, both commands
    np.testing.assert_allclose(replayed.qpos, measured["qpos"][::2, 0], atol=1e-6)
    assert (replayed.commands[replayed.times_s <= 0.4 + 1e-9] == first).all()
    assert (replayed.commands[replayed.times_s > 0.4 + 1e-9] == second).all()
    # A damaged record is one sentence, not a traceback, and not a silent 10 s.
    from morphbench.evaluate.play import evaluated_duration_s

    for text in ("{not json", "[0.8]", '{"runs": 2}', '{"duration_s": "long"}'):
        (copy / "eval" / "ladder.json").write_text(text)
        with pytest.raises(MorphbenchError, match="ladder.json' is damaged"):
            evaluated_duration_s(run, level=2)
    assert evaluated_duration_s(run) == 0.8


def test_play_writes_a_video_whose_frames_differ(smoke_run, tmp_path):
    # On a height field, drawn around the robot's path (the whole field is the slow part of software
    # OpenGL: tests/test_terrain.py checks that the window is the same ground). With --compare the
    # same run twice: the same terrain and commands, so the two halves are the same picture.
    import imageio.v2 as imageio

    video, strip = tmp_path / "walk.mp4", tmp_path / "strip.png"
    result = subprocess.run(
        [sys.executable, "-m", "morphbench", "play", str(smoke_run), "--terrain", "wavy", "--duration", "1",
         "--compare", str(smoke_run), "--out", str(video), "--snapshots", str(strip)],
        capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.count("rendered 25 of 25 frames") == 2
    frames = imageio.mimread(video)
    assert len(frames) >= 20 and frames[0].shape == (480, 1280, 3)
    assert np.abs(frames[0].astype(float) - frames[-1].astype(float)).mean() > 0.5  # the robot moved
    assert frames[0].std() > 10  # a picture, not a blank frame
    snapshots = imageio.imread(strip)
    assert snapshots.shape[:2] == (2 * 480, 6 * 640)  # a row per body
    np.testing.assert_array_equal(snapshots[:480], snapshots[480:])
    picture = snapshots[:480, :640].astype(int)
    yellow = (picture[..., 0] > 180) & (picture[..., 1] > 130) & (picture[..., 2] < 90)
    assert yellow.sum() > 500  # the robot's body, in its colour
    band = picture[:40].mean()  # the caption's dark band, lighter than the rest only where text is
    assert band < picture[100:].mean()
    from morphbench.evaluate.play import Rollout, caption  # what the band says
    from morphbench.morphology import Morphology

    rollout = Rollout(morphology=Morphology(0.15), env=None,
                      qpos=np.array([[0, 0, 0.5, 1, 0, 0, 0]], float), qvel=np.array([[0.4, 0, 0, 0, 0, 0.2]], float),
                      commands=np.array([[0.5, 0.0, 0.1]]), times_s=np.array([1.5]), fallen=np.array([True]))
    assert caption(rollout, 0) == ["stroke 0.15 m   t =  1.5 s   FELL",
                                   "command  vx +0.50  vy +0.00 m/s  yaw +0.10 rad/s",
                                   "measured vx +0.40  vy +0.00 m/s  yaw +0.20 rad/s"]


def test_reaching_the_time_limit_is_not_a_fall(evaluated):
    # The default pose (zero action) stands; running past the task's 20 s episode must not flag it.
    from morphbench.evaluate.protocol import rollout, tables

    data = rollout(lambda obs: np.zeros((obs.shape[0], 16), np.float32), 0.15, "flat", runs=2, duration_s=20.1, seed=1,
                   task=tuple(sorted(evaluation_task({}).items())))
    rows, frame = tables(data, "flat", 1, 0.15)
    assert [r["fell"] for r in rows] == [False, False]
    assert [r["duration_s"] for r in rows] == [pytest.approx(20.1), pytest.approx(20.1)]
    assert frame["t"].max() == pytest.approx(20.1)


def test_the_knee_limit_follows_the_sdk_table():
    from morphbench.evaluate.knee import knee_excess, knee_limit_nm

    angles = np.array([-2.79, -2.5, -1.65, -1.44, -0.845, -0.25, -0.2])
    np.testing.assert_allclose(knee_limit_nm(angles), [62, 62, 110, 113, (113 + 31) / 2, 31, 31])
    # Four knees over two steps: 60 N·m is under the table at −1.5 rad, over it near straight.
    torque = np.array([[60.0, -60.0, 20.0, 0.0], [100.0, 40.0, -120.0, 0.0]])
    angle = np.array([[-1.5, -0.25, -0.25, -1.5], [-1.5, -1.5, -1.5, -2.5]])
    share, peak = knee_excess(torque, angle)
    assert share == pytest.approx(2 / 8) and peak == pytest.approx(60 / 31)


def test_every_evaluation_run_measures_the_knee_excess(evaluated):
    cot, _ = evaluated
    assert cot["knee_over_limit_share"].between(0, 1).all()
    # A standing or stepping Spot loads its knees with tens of N·m: the peak ratio is neither 0 nor absurd.
    assert cot["knee_peak_over_limit"].between(0.05, 115 / 31).all()


def test_a_killed_evaluation_leaves_a_whole_one_or_none_and_the_next_gives_the_same_files(smoke_run, tmp_path):
    # SIGKILL at random moments of `evaluate` (the late ones fall in the writing): protocol.json,
    # written last, is there only beside the whole evaluation; the next run writes the same tables.
    import time

    run = tmp_path / "run"
    shutil.copytree(smoke_run, run, ignore=shutil.ignore_patterns("eval", "walk.json"))
    command = [sys.executable, "-m", "morphbench", "evaluate", str(run), "--terrains", "flat", "--runs", "1",
               "--duration", "1"]
    start = time.monotonic()
    subprocess.run(command, check=True, capture_output=True, timeout=600)
    took = time.monotonic() - start
    names = ("cot.csv", "tracking.parquet", "protocol.json")
    whole = {name: (run / "eval" / name).read_bytes() for name in names}
    tracking = pd.read_parquet(run / "eval" / "tracking.parquet")
    shutil.rmtree(run / "eval")
    rng = np.random.default_rng(1)
    for _ in range(5):
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.5, 1.0) * took)
        process.kill()
        process.wait()
        if (run / "eval" / "protocol.json").exists():
            assert {name: (run / "eval" / name).read_bytes() for name in names} == whole
    subprocess.run(command, check=True, capture_output=True, timeout=600)
    assert (run / "eval" / "cot.csv").read_bytes() == whole["cot.csv"]
    assert (run / "eval" / "protocol.json").read_bytes() == whole["protocol.json"]
    pd.testing.assert_frame_equal(pd.read_parquet(run / "eval" / "tracking.parquet"), tracking)
    assert sorted(p.name for p in (run / "eval").iterdir()) == sorted(names)  # no temporary left


class _Interrupted(Exception):
    pass


def _stop_after(first_line: str):
    """A print_fn that stops the evaluation once the line of its first part is printed (that part is kept)."""
    def print_fn(line: str) -> None:
        if line.startswith(first_line):
            raise _Interrupted
    return print_fn


def test_an_interrupted_evaluation_goes_on_from_its_finished_terrains(smoke_run, evaluated, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(smoke_run, run, ignore=shutil.ignore_patterns("eval", "walk.json"))
    settings = dict(runs=2, duration_s=2.0, seed=1)
    with pytest.raises(_Interrupted):
        evaluate(run, ("flat", "stairs_up"), print_fn=_stop_after("[1/2]"), **settings)
    assert not (run / "eval" / "protocol.json").exists()
    lines = []
    evaluate(run, ("flat", "stairs_up"), print_fn=lines.append, **settings)
    assert "kept from an interrupted evaluation" in lines[0] and "kept" not in lines[1]
    cot, tracking = evaluated  # the same protocol, never interrupted
    pd.testing.assert_frame_equal(pd.read_csv(run / "eval" / "cot.csv"), cot)
    pd.testing.assert_frame_equal(pd.read_parquet(run / "eval" / "tracking.parquet"), tracking)
    assert sorted(p.name for p in (run / "eval").iterdir()) == ["cot.csv", "protocol.json", "tracking.parquet"]
    # A kept part of another protocol (here another seed) is never taken.
    with pytest.raises(_Interrupted):
        evaluate(run, ("flat", "stairs_up"), print_fn=_stop_after("[1/2]"), **settings)
    lines = []
    evaluate(run, ("flat",), runs=2, duration_s=2.0, seed=2, print_fn=lines.append)
    assert "kept" not in lines[0]
    assert (pd.read_csv(run / "eval" / "cot.csv")["seed"] == 2).all()


def test_an_interrupted_ladder_goes_on_from_its_finished_levels(smoke_run, laddered, tmp_path):
    from morphbench.evaluate.ladder import evaluate_ladder

    run = tmp_path / "run"
    shutil.copytree(smoke_run, run, ignore=shutil.ignore_patterns("eval", "walk.json"))
    settings = dict(kinds=("smooth_slope",), levels=(2, 12), runs=2, duration_s=2.0, seed=1)
    with pytest.raises(_Interrupted):
        evaluate_ladder(run, print_fn=_stop_after("[1/2]"), **settings)
    lines = []
    evaluate_ladder(run, print_fn=lines.append, **settings)
    assert "kept from an interrupted evaluation" in lines[0] and "kept" not in lines[1]
    ladder, _ = laddered  # stairs_up and smooth_slope at levels 2 and 12, never interrupted
    expected = ladder[ladder["terrain"] == "smooth_slope"].reset_index(drop=True)
    pd.testing.assert_frame_equal(pd.read_csv(run / "eval" / "ladder.csv"), expected)
    assert not (run / "eval" / "partial-ladder").exists()


def test_a_stray_or_unreadable_partial_folder_is_started_afresh(smoke_run, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(smoke_run, run, ignore=shutil.ignore_patterns("eval", "walk.json"))
    (run / "eval").mkdir()
    (run / "eval" / "partial-protocol").write_text("not a folder")
    evaluate(run, ("flat",), runs=1, duration_s=1.0, seed=1, print_fn=lambda _: None)
    assert sorted(p.name for p in (run / "eval").iterdir()) == ["cot.csv", "protocol.json", "tracking.parquet"]
    with pytest.raises(_Interrupted):
        evaluate(run, ("flat", "stairs_up"), runs=1, duration_s=1.0, seed=1, print_fn=_stop_after("[1/2]"))
    (run / "eval" / "partial-protocol" / "key.json").write_bytes(b"\xff\xfe")  # unreadable as text
    lines = []
    evaluate(run, ("flat",), runs=1, duration_s=1.0, seed=1, print_fn=lines.append)
    assert "kept" not in lines[0] and not (run / "eval" / "partial-protocol").exists()
