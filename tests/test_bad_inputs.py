"""The bad-input battery: every command, tried as a careless or hostile user would.

Each case runs `morphbench` in this process on a fresh copy of real run and sweep folders (the
shared smoke run and the killed-and-resumed smoke sweep), damaged or prepared as the case says,
and asserts: exit code 2, one line on stderr with no traceback, and the folder tree (and a victim
file outside it that links point to) byte-for-byte as it was.
"""

from __future__ import annotations

import json
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import SMOKE_SWEEP_GROUP
from tree_state import tree_state
from morphbench.cli import main

BAD_NUMBERS = ["nan", "inf", "-inf", "abc", "", "1e400", "٣", "1_0", "0x10", "--", "1,5"]
BAD_COUNTS = BAD_NUMBERS + ["0", "-1", "1.5", "1e30", "2.5"]
BAD_SEEDS = ["nan", "inf", "-1", "1.5", "1e30", "2147483648", "abc", "٣", "-0.5"]
VICTIM_TEXT = "a file of the user's that no link may empty\n"

# --- what a case starts from ------------------------------------------------------------------


def _random_bytes(path: Path, size: int = 300) -> None:
    path.write_bytes(np.random.default_rng(len(str(path))).integers(0, 256, size, dtype=np.uint8).tobytes())


def _edit_json(path: Path, change) -> None:
    record = json.loads(path.read_text())
    change(record)
    path.write_text(json.dumps(record))


def _huge_header_checkpoint(path: Path) -> None:
    """A checkpoint whose every array header claims 2^45 elements (128 TiB as float32)."""
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
    header = np.lib.format.header_data_from_array_1_0(np.zeros(1, np.float32))
    header["shape"] = (2**45,)
    with zipfile.ZipFile(path, "w") as archive:
        for name in names:
            with archive.open(name, "w") as handle:
                np.lib.format.write_array_header_1_0(handle, header)
                handle.write(b"\0" * 64)


def _nan_checkpoint(path: Path) -> None:
    """The checkpoint of a training that diverged: every floating-point array NaN."""
    with np.load(path) as data:
        arrays = {k: np.full_like(data[k], np.nan) if np.issubdtype(data[k].dtype, np.floating) else data[k]
                  for k in data.files}
    with path.open("wb") as handle:
        np.savez(handle, **arrays)


def _fifo(path: Path) -> None:
    """A named pipe where a file should be: opening it to read or write blocks without O_NONBLOCK."""
    if path.exists() or path.is_symlink():
        path.unlink()
    os.mkfifo(path)


def _link(path: Path, target: Path) -> None:
    if path.exists() or path.is_symlink():
        shutil.rmtree(path) if path.is_dir() and not path.is_symlink() else path.unlink()
    path.symlink_to(os.path.relpath(target, path.parent))


RUN_DAMAGE = {
    "config_truncated": lambda w: (w / "run/config.json").write_text((w / "run/config.json").read_text()[:200]),
    "config_random": lambda w: _random_bytes(w / "run/config.json"),
    "config_list": lambda w: (w / "run/config.json").write_text("[]"),
    "config_unknown_ppo_key": lambda w: _edit_json(w / "run/config.json", lambda r: r["train"]["ppo"].update(bogus=1)),
    "config_huge_observation": lambda w: _edit_json(w / "run/config.json", lambda r: r.update(observation_size=2**40)),
    "config_wide_network": lambda w: _edit_json(
        w / "run/config.json", lambda r: r["train"]["ppo"].update(policy_hidden_layers=[2**30])),
    "config_unknown_action_std": lambda w: _edit_json(
        w / "run/config.json", lambda r: r["train"]["ppo"].update(action_std="oracle")),
    "config_old_schema": lambda w: _edit_json(w / "run/config.json", lambda r: r.update(schema_version=1)),
    "config_no_train": lambda w: _edit_json(w / "run/config.json", lambda r: r.pop("train")),
    "config_seed_text": lambda w: _edit_json(w / "run/config.json", lambda r: r.update(seed="zero")),
    "config_body_out_of_range": lambda w: _edit_json(
        w / "run/config.json", lambda r: r["morphology"].update(foot_radius_m=5.0)),
    "config_body_unknown_part": lambda w: _edit_json(w / "run/config.json", lambda r: r["morphology"].update(wings=2)),
    "config_body_not_its_stroke": lambda w: _edit_json(w / "run/config.json", lambda r: r.update(stroke_m=0.1)),
    "config_body_text": lambda w: _edit_json(w / "run/config.json", lambda r: r.update(morphology="spot")),
    "config_is_folder": lambda w: ((w / "run/config.json").unlink(), (w / "run/config.json").mkdir()),
    "checkpoint_missing": lambda w: (w / "run/checkpoints/latest.npz").unlink(),
    "checkpoint_random": lambda w: _random_bytes(w / "run/checkpoints/latest.npz", 2000),
    "checkpoint_text": lambda w: (w / "run/checkpoints/latest.npz").write_text("not a checkpoint"),
    "checkpoint_huge_header": lambda w: _huge_header_checkpoint(w / "run/checkpoints/latest.npz"),
    "checkpoint_nan_weights": lambda w: _nan_checkpoint(w / "run/checkpoints/latest.npz"),
    "run_is_a_file": lambda w: (shutil.rmtree(w / "run"), (w / "run").write_text("x")),
    "run_missing": lambda w: shutil.rmtree(w / "run"),
}

SWEEP_RUN = "sweep/runs/0-s0"


def _undone(w: Path) -> None:
    (w / SWEEP_RUN / "DONE").unlink()


SWEEP_DAMAGE = {
    "sweep_toml_random": lambda w: _random_bytes(w / "sweep/sweep.toml"),
    "sweep_toml_folder": lambda w: ((w / "sweep/sweep.toml").unlink(), (w / "sweep/sweep.toml").mkdir()),
    "sweep_toml_invalid": lambda w: (w / "sweep/sweep.toml").write_text("strokes_m = [0.0"),
    "sweep_lock_link": lambda w: _link(w / "sweep/.sweep.lock", w / "victim.txt"),
    "sweep_status_link": lambda w: _link(w / "sweep/status.csv", w / "victim.txt"),
    "run_lock_link": lambda w: (_undone(w), _link(w / SWEEP_RUN / ".lock", w / "victim.txt")),
    "run_log_link": lambda w: (_undone(w), _link(w / SWEEP_RUN / "log.txt", w / "victim.txt")),
    "run_metrics_link": lambda w: (_undone(w), _link(w / SWEEP_RUN / "metrics.csv", w / "victim.txt")),
    "run_done_link": lambda w: _link(w / SWEEP_RUN / "DONE", w / "victim.txt"),
    "run_checkpoints_link": lambda w: (_undone(w), _link(w / SWEEP_RUN / "checkpoints", w / "elsewhere")),
    "sweep_lock_fifo": lambda w: _fifo(w / "sweep/.sweep.lock"),
    "run_lock_fifo": lambda w: (_undone(w), _fifo(w / SWEEP_RUN / ".lock")),
    "run_metrics_fifo": lambda w: (_undone(w), _fifo(w / SWEEP_RUN / "metrics.csv")),
    "sweep_toml_fifo": lambda w: _fifo(w / "sweep/sweep.toml"),
}

REPORT_DAMAGE = {
    "sweep_toml_random": SWEEP_DAMAGE["sweep_toml_random"],
    "sweep_toml_folder": SWEEP_DAMAGE["sweep_toml_folder"],
    "sweep_toml_invalid": SWEEP_DAMAGE["sweep_toml_invalid"],
    "report_is_a_file": lambda w: (shutil.rmtree(w / "sweep/report", ignore_errors=True),
                                   (w / "sweep/report").write_text("x")),
    "report_is_a_link": lambda w: (shutil.rmtree(w / "sweep/report", ignore_errors=True),
                                   _link(w / "sweep/report", w / "elsewhere")),
    "config_random": lambda w: _random_bytes(w / SWEEP_RUN / "config.json"),
    "metrics_random": lambda w: _random_bytes(w / SWEEP_RUN / "metrics.csv"),
    "metrics_not_numeric": lambda w: (w / SWEEP_RUN / "metrics.csv").write_text(
        "iteration,env_steps,wall_s\n1,abc,2\n2,x,y\n"),
    "cot_random": lambda w: _random_bytes(w / SWEEP_RUN / "eval/cot.csv"),
    "metrics_fifo": lambda w: _fifo(w / SWEEP_RUN / "metrics.csv"),
    "cot_fifo": lambda w: _fifo(w / SWEEP_RUN / "eval/cot.csv"),
    "cot_not_numeric": lambda w: (w / SWEEP_RUN / "eval/cot.csv").write_text(
        (w / SWEEP_RUN / "eval/cot.csv").read_text().replace("flat,0,", "flat,zero,", 1)),
    "cot_truncated": lambda w: (w / SWEEP_RUN / "eval/cot.csv").write_text(
        "".join((w / SWEEP_RUN / "eval/cot.csv").read_text().splitlines(keepends=True)[:-1])),
    "cot_no_column": lambda w: (w / SWEEP_RUN / "eval/cot.csv").write_text("terrain,run\nflat,0\n"),
    "tracking_random": lambda w: _random_bytes(w / SWEEP_RUN / "eval/tracking.parquet"),
    # A missing protocol.json is no evaluation (a killed evaluate), named on the page, not an error:
    # tests/test_analysis.py::test_a_run_evaluated_under_another_protocol_or_not_to_the_end_is_left_out_and_named.
    "protocol_list": lambda w: (w / SWEEP_RUN / "eval/protocol.json").write_text("[1, 2]"),
}

SWEEP_FILES = {
    "missing": None,
    "binary": b"\x00\xff\xfe strokes",
    "folder": "FOLDER",
    "invalid_toml": "strokes_m = [0.0",
    "unknown_key": "strokes_m = [0.0]\nstroke = 1",
    "no_strokes": "seeds = [0]",
    "strokes_text": "strokes_m = ['a']",
    "strokes_nan": "strokes_m = [nan]",
    "strokes_too_long": "strokes_m = [0.5]",
    "strokes_minus_zero_twice": "strokes_m = [0.0, -0.0]",
    "seeds_fraction": "strokes_m = [0.0]\nseeds = [1.5]",
    "seeds_negative": "strokes_m = [0.0]\nseeds = [-1]",
    "seeds_huge": "strokes_m = [0.0]\nseeds = [9223372036854775807]",
    "seeds_twice": "strokes_m = [0.0]\nseeds = [1, 1]",
    "preset_unknown": "strokes_m = [0.0]\npreset = 'huge'",
    "backend_unknown": "strokes_m = [0.0]\nbackend = 'tpu'",
    "eval_seed_negative": "strokes_m = [0.0]\npreset = 'smoke'\n[evaluation]\nseed = -1",
    "eval_seed_huge": "strokes_m = [0.0]\npreset = 'smoke'\n[evaluation]\nseed = 9223372036854775807",
    "eval_runs_zero": "strokes_m = [0.0]\n[evaluation]\nruns = 0",
    "eval_runs_text": "strokes_m = [0.0]\n[evaluation]\nruns = 'five'",
    "eval_duration_negative": "strokes_m = [0.0]\n[evaluation]\nduration_s = -1.0",
    "eval_duration_nan": "strokes_m = [0.0]\n[evaluation]\nduration_s = nan",
    "eval_duration_huge": "strokes_m = [0.0]\n[evaluation]\nduration_s = 1e9",
    "eval_terrain_unknown": "strokes_m = [0.0]\n[evaluation]\nterrains = 'lava'",
    "eval_terrains_number": "strokes_m = [0.0]\n[evaluation]\nterrains = 3",
    "eval_checkpoint_unknown": "strokes_m = [0.0]\n[evaluation]\ncheckpoint = 'first'",
    "eval_action_unknown": "strokes_m = [0.0]\n[evaluation]\naction = 'sample'",
    "eval_action_number": "strokes_m = [0.0]\n[evaluation]\naction = 1",
    "eval_unknown_key": "strokes_m = [0.0]\n[evaluation]\nspeed = 1",
    "train_datetime": "strokes_m = [0.0]\n[train.set]\niterations = 1979-05-27T07:32:00Z",
    "train_text_count": "strokes_m = [0.0]\n[train.set]\niterations = 'abc'",
    "train_nested_text": "strokes_m = [0.0]\n[train.set.ppo]\nnum_envs = 'abc'",
    "train_nan_rate": "strokes_m = [0.0]\n[train.set]\n'ppo.learning_rate' = nan",
    "train_section_number": "strokes_m = [0.0]\n[train.set]\n'task.rewards' = 1",
    "train_unknown": "strokes_m = [0.0]\n[train.set]\nspeed = 1",
    "train_other_table": "strokes_m = [0.0]\n[train]\nset = {}\nother = 1",
}

# --- the cases --------------------------------------------------------------------------------


def _cases() -> list:
    cases = []

    def add(name, argv, setup=None, needs=(), expect=None):
        # Cases that copy the killed smoke sweep run on the worker that builds it (tests/conftest.py).
        marks = [pytest.mark.xdist_group(SMOKE_SWEEP_GROUP)] if "sweep" in needs else []
        cases.append(pytest.param(argv, setup, needs, expect, id=name, marks=marks))

    # model
    for value in BAD_NUMBERS + ["-0.05", "0.31", "1e-400x"]:
        add(f"model-stroke-{value!r}", ["model", "--stroke", value, "--out", "{w}/m"])
    for flag in ("--foot-radius", "--actuator-mass"):
        for value in ("nan", "inf", "-1", "abc", ""):
            add(f"model{flag}-{value!r}", ["model", "--stroke", "0.15", flag, value, "--out", "{w}/m"])
    add("model-out-proc", ["model", "--stroke", "0", "--out", "/proc/morphbench-x"])
    add("model-out-file", ["model", "--stroke", "0", "--out", "{w}/victim.txt"])
    add("model-no-stroke", ["model", "--out", "{w}/m"])

    # terrain
    add("terrain-unknown-kind", ["terrain", "lava", "--eval"])
    add("terrain-no-level", ["terrain", "stairs_up"])
    add("terrain-level-and-eval", ["terrain", "stairs_up", "--eval", "--level", "3"])
    for value in ("0", "13", "1.5", "two", "٣", "nan", "-1", "1e30", "", "12.0000001"):
        add(f"terrain-level-{value!r}", ["terrain", "stairs_up", "--level", value])
    for value in BAD_SEEDS:
        add(f"terrain-seed-{value!r}", ["terrain", "stairs_up", "--eval", "--seed", value])
    for value in ("0", "0.6", "nan", "abc", "-0.1", "inf"):
        add(f"terrain-resolution-{value!r}", ["terrain", "flat", "--eval", "--resolution", value])
    for name, path in (("proc", "/proc/x.npz"), ("suffix", "{w}/x.txt"), ("no-folder", "{w}/no/x.npz"),
                       ("folder", "{w}/folder.npz"), ("link", "{w}/link.npz")):
        add(f"terrain-save-{name}", ["terrain", "flat", "--eval", "--save", path],
            setup=lambda w: ((w / "folder.npz").mkdir(), (w / "link.npz").symlink_to("victim.txt")))
    for name, path in (("proc", "/proc/x.png"), ("suffix", "{w}/x.jpg")):
        add(f"terrain-image-{name}", ["terrain", "flat", "--eval", "--image", path])

    # train
    train = ["train", "--preset", "smoke", "--out", "{w}/new"]
    for value in BAD_NUMBERS[:6] + ["-0.05", "0.31"]:
        add(f"train-stroke-{value!r}", ["train", "--stroke", value, "--out", "{w}/new"])
    for value in BAD_SEEDS:
        add(f"train-seed-{value!r}", [*train, "--stroke", "0", "--seed", value])
    add("train-preset-unknown", ["train", "--stroke", "0", "--preset", "huge", "--out", "{w}/new"])
    add("train-backend-unknown", [*train, "--stroke", "0", "--backend", "tpu"])
    for setting in ["ppo.num_envs=abc", "ppo.num_envs=0", "ppo.num_envs=1.5", "ppo.num_envs=-4", "ppo.num_envs=true",
                    "ppo.num_envs=1e12", "iterations=abc", "iterations=0", "iterations=NaN", "iterations=1e30",
                    "iterations=[1]", "checkpoint_every=0", "ppo.learning_rate=NaN", "ppo.learning_rate=-1",
                    "ppo.learning_rate=0", "ppo.learning_rate=Infinity", "ppo.entropy_cost=-1",
                    "ppo.discounting=1.5", "ppo.discounting=0", "ppo.gae_lambda=2", "ppo.num_minibatches=3",
                    "ppo.activation=sigmoid", "ppo.learning_rate_schedule=cosine", "ppo.policy_hidden_layers=[]",
                    "ppo.policy_hidden_layers=[0]", "ppo.policy_hidden_layers=abc",
                    "ppo.policy_hidden_layers=[1e9]", "ppo.min_learning_rate=1", "ppo.action_std=oracle",
                    "ppo.initial_action_std=0", "ppo.initial_action_std=nan", "ppo=1", "ppo.unknown=1",
                    "unknown=1", "terrain=moon", "terrain=eval:flat", "preset=1", "task_overrides=[]",
                    "task.rewards.torques=nan", "task.rewards.torques=abc", "task.rewards=1",
                    "task.rewards.unknown=1", "task.noise.enabled=maybe", "task.noise.enabled=1",
                    "task.noise.height_m=-1", "task.commands.vx_mps=[1,-1]", "task.commands.vx_mps=[1]",
                    "task.commands.vx_mps=1", "task.commands.zero_probability=2", "task.commands.resample_s=0",
                    "task.control_dt_s=0", "task.control_dt_s=0.013", "task.terrain_level=13",
                    "task.terrain_seed=-1", "task.episode_length_s=-5", "task.randomization.variants=0",
                    "task.randomization.friction=[1,0.5]", "task.tracking_sigma=0",
                    "task.curriculum.kinds=[]", "task.curriculum.kinds=[\"flat\"]",
                    "task.curriculum.kinds=[\"stairs_up\",\"stairs_up\"]", "task.curriculum.kinds=stairs_up",
                    "task.observation_scales=[]", "task.observation_scales=[[\"heights\",1],[\"heights\",2]]",
                    "no-equals-sign", "=1", "task.=1"]:
        add(f"train-set-{setting}", [*train, "--stroke", "0", "--set", setting])
    resume = ["train", "--stroke", "0.15", "--preset", "smoke", "--out", "{w}/run", "--resume"]
    add("train-out-file", ["train", "--stroke", "0", "--preset", "smoke", "--out", "{w}/victim.txt"])
    add("train-out-proc", ["train", "--stroke", "0", "--preset", "smoke", "--out", "/proc/morphbench-run"])
    add("train-out-not-a-run", ["train", "--stroke", "0.15", "--preset", "smoke", "--out", "{w}/d",
                                "--set", "iterations=1"],
        setup=lambda w: ((w / "d").mkdir(), (w / "d/metrics.csv").write_text("iteration,loss\n1,0.5\n")))
    add("train-out-users-config", ["train", "--stroke", "0.15", "--preset", "smoke", "--out", "{w}/d"],
        setup=lambda w: ((w / "d").mkdir(), (w / "d/config.json").write_text('{"mine": 1}'),
                         (w / "d/metrics.csv").write_text("iteration,loss\n1,0.5\n")))
    add("train-out-holds-a-run", ["train", "--stroke", "0.15", "--preset", "smoke", "--out", "{w}/run"],
        needs=("run",))
    add("train-resume-other-seed", [*resume, "--seed", "1"], needs=("run",))
    add("train-resume-other-recipe", [*resume, "--set", "iterations=7"], needs=("run",))
    for name in ("config_random", "config_list", "config_old_schema", "checkpoint_random", "checkpoint_huge_header"):
        add(f"train-resume-{name}", resume, setup=RUN_DAMAGE[name], needs=("run",))
    add("train-resume-metrics-half", resume, needs=("run",), setup=lambda w: (w / "run/metrics.csv").write_text(
        "".join((w / "run/metrics.csv").read_text().splitlines(keepends=True)[:3])))
    add("train-resume-metrics-repeated", resume, needs=("run",), setup=lambda w: (w / "run/metrics.csv").write_text(
        (lambda lines: "".join(lines[:3] + lines[2:]))((w / "run/metrics.csv").read_text().splitlines(keepends=True))))
    add("train-resume-metrics-fifo", resume, needs=("run",), setup=lambda w: _fifo(w / "run/metrics.csv"))
    add("train-resume-lock-fifo", resume, needs=("run",), setup=lambda w: _fifo(w / "run/.lock"))
    add("train-resume-metrics-random", resume, needs=("run",), setup=lambda w: _random_bytes(w / "run/metrics.csv"))
    add("train-resume-metrics-link", resume, needs=("run",),
        setup=lambda w: _link(w / "run/metrics.csv", w / "victim.txt"))
    add("train-resume-tensorboard-link", resume, needs=("run",),
        setup=lambda w: _link(w / "run/tensorboard", w / "elsewhere"))

    add("train-set-twice", [*train, "--stroke", "0", "--set", "iterations=2", "--set", "iterations=3"])

    # Names a user typed: blank paths, line breaks shown in one line, ASCII digits only, no writing through a link.
    add("model-out-blank", ["model", "--stroke", "0", "--out", ""])
    add("train-out-blank", ["train", "--stroke", "0", "--preset", "smoke", "--out", " "])
    add("model-extra-argument-with-newline", ["model", "--stroke", "0", "--out", "{w}/m", "a\nb"])
    add("evaluate-terrains-newline", ["evaluate", "{w}/run", "--terrains", "fl\nat"], needs=("run",))
    for value in ("٣", "1_0"):
        add(f"evaluate-levels-{value!r}", ["evaluate", "{w}/run", "--terrains", "stairs_up", "--levels", value],
            needs=("run",))
    add("evaluate-eval-folder-a-link", ["evaluate", "{w}/run", "--terrains", "flat", "--runs", "1", "--duration", "1"],
        needs=("run",), setup=lambda w: (shutil.rmtree(w / "run/eval", ignore_errors=True),
                                          _link(w / "run/eval", w / "elsewhere")), expect="is a symbolic link")
    add("sweep-file-newline-in-name", ["sweep", "{w}/bad\nname.toml", "--out", "{w}/sw"],
        setup=lambda w: (w / "bad\nname.toml").write_text("strokes_m = [0.0"))

    add("export-interface-a-folder", ["export", "{w}/run", "--out", "{w}/p.onnx"], needs=("run",),
        setup=lambda w: (w / "p.json").mkdir(), expect="(the policy's interface): it is a folder or a link")
    for name in ("shipped:nope", "shipped:quick/0-s9", "shipped:quick"):
        add(f"walk-{name}", ["walk", name], expect="shipped")
    add("play-compare-not-a-run", ["play", "{w}/run", "--terrain", "flat", "--snapshots", "{w}/s.png",
                                   "--compare", "{w}/elsewhere"], needs=("run",))

    # evaluate, play, walk, export on damaged runs and bad values
    for command, extra in (("evaluate", []), ("play", ["--terrain", "flat", "--out", "{w}/v.mp4"]), ("walk", []),
                           ("export", ["--out", "{w}/p.onnx"])):
        for name, damage in RUN_DAMAGE.items():
            add(f"{command}-{name}", [command, "{w}/run", *extra], setup=damage, needs=("run",))
        for value in BAD_SEEDS if command != "export" else ():
            add(f"{command}-seed-{value!r}", [command, "{w}/run", *extra, "--seed", value], needs=("run",))
        add(f"{command}-checkpoint-unknown", [command, "{w}/run", *extra, "--checkpoint", "first"], needs=("run",))
        if command != "play":
            add(f"{command}-policy-action-unknown", [command, "{w}/run", "--policy-action", "sample"], needs=("run",))
        add(f"{command}-not-a-run", [command, "{w}", *extra], needs=("run",))
    for value in BAD_COUNTS + ["1001"]:
        add(f"evaluate-runs-{value!r}", ["evaluate", "{w}/run", "--runs", value], needs=("run",))
    for value in BAD_NUMBERS + ["0", "-1", "1e9"]:
        add(f"evaluate-duration-{value!r}", ["evaluate", "{w}/run", "--duration", value], needs=("run",))
        add(f"play-duration-{value!r}", ["play", "{w}/run", "--terrain", "flat", "--out", "{w}/v.mp4",
                                         "--duration", value], needs=("run",))
    for value in ("lava", "", "flat,lava", "all,flat", "flat,flat", "flat,", ",flat", "flat,,wavy"):
        add(f"evaluate-terrains-{value!r}", ["evaluate", "{w}/run", "--terrains", value], needs=("run",))
    for value in BAD_COUNTS + ["5000"]:
        add(f"walk-robots-{value!r}", ["walk", "{w}/run", "--robots", value], needs=("run",))
    play = ["play", "{w}/run", "--terrain", "flat"]
    add("play-nothing-to-write", play, needs=("run",))
    add("play-out-suffix", [*play, "--out", "{w}/v.avi"], needs=("run",))
    add("play-out-proc", [*play, "--out", "/proc/v.mp4"], needs=("run",))
    add("play-out-link", [*play, "--out", "{w}/link.mp4"], needs=("run",),
        setup=lambda w: (w / "link.mp4").symlink_to("victim.txt"))
    add("play-snapshots-suffix", [*play, "--snapshots", "{w}/s.jpg"], needs=("run",))
    add("play-terrain-two", ["play", "{w}/run", "--terrain", "flat,stairs_up", "--out", "{w}/v.mp4"], needs=("run",))
    add("play-terrain-unknown", ["play", "{w}/run", "--terrain", "lava", "--out", "{w}/v.mp4"], needs=("run",))
    add("play-level-not-a-family", [*play, "--out", "{w}/v.mp4", "--level", "2"], needs=("run",),
        expect="a training family")
    for value in BAD_COUNTS + ["13"]:
        add(f"play-level-{value!r}", ["play", "{w}/run", "--terrain", "stairs_up", "--out", "{w}/v.mp4",
                                      "--level", value], needs=("run",))

    # sweep
    sweep = ["sweep", "--preset", "smoke", "--out", "{w}/sw"]
    for value in BAD_NUMBERS[:7] + ["0,-0", "0.31", "0,0", "0,nan", ",", "0,,0.15", "0,0.15,", ",0", "0,0.0"]:
        add(f"sweep-strokes-{value!r}", [*sweep, "--strokes", value])
    for value in BAD_SEEDS + ["0,0", ",", "", "0,", "1,01"]:
        add(f"sweep-seeds-{value!r}", [*sweep, "--strokes", "0", "--seeds", value])
    for value in BAD_COUNTS[:8] + ["1.5", "0"]:
        add(f"sweep-eval-runs-{value!r}", [*sweep, "--strokes", "0", "--eval-runs", value])
        add(f"sweep-jobs-{value!r}", [*sweep, "--strokes", "0", "--jobs", value])
    for value in ("0", "-1", "nan", "inf", "abc", "1e9"):
        add(f"sweep-eval-duration-{value!r}", [*sweep, "--strokes", "0", "--eval-duration", value])
    for setting in ("iterations=abc", "ppo.num_envs=abc", "ppo.learning_rate=NaN", "task.rewards=1", "bogus=1"):
        add(f"sweep-set-{setting}", [*sweep, "--strokes", "0", "--set", setting])
    add("sweep-terrains-unknown", [*sweep, "--strokes", "0", "--terrains", "lava"])
    for value in ("", "flat,flat", "flat,"):
        add(f"sweep-terrains-{value!r}", [*sweep, "--strokes", "0", "--terrains", value])
    add("sweep-set-twice", [*sweep, "--strokes", "0", "--set", "iterations=2", "--set", "iterations=3"])
    add("sweep-backend-unknown", [*sweep, "--strokes", "0", "--backend", "tpu"])
    add("sweep-preset-unknown", ["sweep", "--strokes", "0", "--preset", "huge", "--out", "{w}/sw"])
    add("sweep-executor-unknown", [*sweep, "--strokes", "0", "--executor", "slurm"])
    add("sweep-nothing-asked", ["sweep", "--out", "{w}/sw"])
    add("sweep-file-and-strokes", ["sweep", "{w}/s.toml", "--strokes", "0", "--out", "{w}/sw"],
        setup=lambda w: (w / "s.toml").write_text("strokes_m = [0.0]\n"))
    for name, text in SWEEP_FILES.items():
        add(f"sweep-file-{name}", ["sweep", "{w}/s.toml", "--out", "{w}/sw"], setup=_sweep_file(text))
    add("sweep-out-file", [*sweep, "--strokes", "0", "--out", "{w}/victim.txt"])
    add("sweep-out-proc", ["sweep", "--strokes", "0", "--preset", "smoke", "--out", "/proc/morphbench-sweep"])
    add("sweep-out-not-a-sweep", [*sweep, "--strokes", "0"],
        setup=lambda w: ((w / "sw").mkdir(), (w / "sw/notes.txt").write_text("mine")))
    add("sweep-out-different-sweep", ["sweep", "--strokes", "0,0.1", "--preset", "smoke", "--out", "{w}/sweep"],
        needs=("sweep",))
    for name, damage in SWEEP_DAMAGE.items():
        add(f"sweep-resume-{name}", ["sweep", "--out", "{w}/sweep"], setup=damage, needs=("sweep",))

    # report
    add("report-missing", ["report", "{w}/nope"])
    add("report-not-a-sweep", ["report", "{w}"])
    add("report-of-a-file", ["report", "{w}/victim.txt"])
    for name, damage in REPORT_DAMAGE.items():
        add(f"report-{name}", ["report", "{w}/sweep"], setup=damage, needs=("sweep",))

    # the command line itself
    add("no-command", [])
    add("unknown-command", ["fly"])
    add("unknown-flag", ["walk", "{w}/run", "--speed", "2"], needs=("run",))
    return cases


def _sweep_file(text):
    def setup(w: Path) -> None:
        path = w / "s.toml"
        if text == "FOLDER":
            path.mkdir()
        elif isinstance(text, bytes):
            path.write_bytes(text)
        elif text is not None:
            path.write_text(text)
    return setup


CASES = _cases()


def test_the_battery_is_big_enough():
    assert len(CASES) >= 250


# --- running a case ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def reported_sweep(killed_sweep):
    out, _, final = killed_sweep
    assert final.returncode == 0, final.stderr[-2000:]
    if not (out / "report").exists():
        assert main(["report", str(out)]) == 0
    return out


SOURCES = {"run": "smoke_run", "sweep": "reported_sweep"}


@pytest.mark.parametrize("argv, setup, needs, expect", CASES)
def test_bad_input_is_one_sentence_exit_2_and_nothing_written(argv, setup, needs, expect, request, tmp_path, capsys):
    world = tmp_path / "w"
    world.mkdir()
    (world / "victim.txt").write_text(VICTIM_TEXT)
    (world / "elsewhere").mkdir()
    for name in needs:
        shutil.copytree(request.getfixturevalue(SOURCES[name]), world / name, symlinks=True)
    if setup is not None:
        setup(world)
    before = tree_state(world)
    capsys.readouterr()
    try:
        code = main([a.replace("{w}", str(world)) for a in argv])
    except SystemExit as stop:  # argparse's own refusals
        code = stop.code
    error = capsys.readouterr().err
    assert code == 2, error
    assert error.count("\n") == 1 and error.endswith("\n") and "Traceback" not in error, error
    if expect:
        assert expect in error
    assert tree_state(world) == before
    assert (world / "victim.txt").read_text() == VICTIM_TEXT
