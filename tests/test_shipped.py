"""The policies shipped with the package (morphbench.shipped): the guard that a change to the
model, the task or the physics which breaks the README's policies fails CI, and their handling."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from morphbench import rundir, shipped
from morphbench.errors import MorphbenchError
from morphbench.train.config import recipe_hash, resolve_config

FRACTION_TOLERANCE = 0.02
"""How far a command's distance (as a share of its target) may move from the documented number.
On the hosts tried the benchmark reproduces walk.json to the last digit; a model or physics change
that matters moves a share by several per cent."""


SHIPPED_RUNS = [(study, run) for study in shipped.studies() for run in shipped.study_record(study)["runs"]]


@pytest.fixture(scope="module")
def copies(tmp_path_factory):
    """Each shipped study's working copy, made on first use."""
    root, made = tmp_path_factory.mktemp("work"), {}

    def copy_of(study: str):
        if study not in made:
            made[study] = shipped.materialize(f"shipped:{study}", root, print_fn=lambda _: None)
        return made[study]
    return copy_of


@pytest.fixture(scope="module")
def copy(copies):
    return copies("quick")


def test_the_readme_study_is_shipped_small_and_says_how_it_was_trained():
    assert "quick" in shipped.studies()
    record = shipped.study_record("quick")
    assert record["runs"] == ["0-s0", "0.15-s0"]
    assert record["trained_by"].startswith("morphbench sweep --strokes 0,0.15")
    assert len(record["code"]["commit"]) == 40 and record["code"]["dirty"] is False
    size = sum(f.stat().st_size for f in (shipped.shipped_root() / "quick").rglob("*") if f.is_file())
    assert size < 1_200_000, size  # a few hundred kilobytes per run
    # The README's quick rows: plain Spot seed 0 meets every walking target, and no robot fell.
    assert record["documented"]["0-s0"]["met"] is True
    assert all(c["fell"] == 0 for run in record["documented"].values() for c in run["commands"].values())


def test_the_terrain_study_ships_as_the_readme_reports_it():
    record = shipped.study_record("terrain")
    assert record["runs"] == ["0-s0", "0.15-s0", "0-s1", "0-s2", "0.15-s1", "0.15-s2"]
    assert record["trained_by"].startswith("morphbench sweep --strokes 0,0.15 --seeds 0 --preset terrain")
    plain, prismatic = record["added"]  # trained the same day, on the same processor
    assert plain["runs"] == ["0-s1", "0-s2"] and "--strokes 0 --seeds 2,1 --preset terrain" in plain["trained_by"]
    assert prismatic["runs"] == ["0.15-s1", "0.15-s2"] and "--strokes 0.15 --seeds 1,2" in prismatic["trained_by"]
    for code in (record["code"], plain["code"], prismatic["code"]):
        assert len(code["commit"]) == 40 and code["dirty"] is False
    recipes = {json.loads((shipped.shipped_root() / "terrain" / "runs" / run / "config.json").read_text())["recipe_hash"]
               for run in record["runs"]}
    assert recipes == {recipe_hash(resolve_config("terrain"))}  # the preset's, so one report compares them
    size = sum(f.stat().st_size for f in (shipped.shipped_root() / "terrain").rglob("*") if f.is_file())
    assert size < 9_000_000, size  # 4,000 iterations of metrics with the family levels: about 1.1 MB per run, packed
    # The README's terrain rows: every policy but plain Spot's seed 2 meets every walking target, and no robot fell.
    assert {run: record["documented"][run]["met"] for run in record["runs"]} == \
        {"0-s0": True, "0.15-s0": True, "0-s1": True, "0-s2": False, "0.15-s1": True, "0.15-s2": True}
    assert all(c["fell"] == 0 for run in record["documented"].values() for c in run["commands"].values())
    assert record["documented"]["0-s2"]["commands"]["sideways"]["fraction"] < 0.1  # the miss: it does not walk sideways


@pytest.mark.parametrize("study, run", SHIPPED_RUNS, ids=[f"{study}/{run}" for study, run in SHIPPED_RUNS])
def test_each_shipped_policy_still_walks_as_documented(copies, study, run):
    from morphbench.evaluate.walk import walk_benchmark, write_results

    summary = walk_benchmark(copies(study) / "runs" / run, "latest")
    write_results(copies(study) / "runs" / run, summary)  # for the packing test below
    documented = shipped.study_record(study)["documented"][run]
    measured = shipped.documented_walk(summary)
    assert measured["robots"] == documented["robots"]
    for command, expected in documented["commands"].items():
        got = measured["commands"][command]
        assert abs(got["fraction"] - expected["fraction"]) <= FRACTION_TOLERANCE, (run, command, got, expected)
        assert got["fell"] == expected["fell"], (run, command)
    assert measured["met"] == documented["met"], summary["misses"]


def test_a_shipped_copy_is_a_sweep_folder_made_once(copy, tmp_path):
    from morphbench.sweep import spec as sweep_spec
    from morphbench.sweep.worker import missing_outputs, read_run

    spec = sweep_spec.load(copy / "sweep.toml")
    assert spec.strokes_m == (0.0, 0.15) and spec.seeds == (0,) and spec.preset == "quick"
    assert spec.evaluation == sweep_spec.EvaluationSpec()  # the README's protocol: every terrain
    for run in ("0-s0", "0.15-s0"):
        run_dir = copy / "runs" / run
        rows = (run_dir / rundir.METRICS).read_text().splitlines()
        assert len(rows) == 801 and not (run_dir / (rundir.METRICS + ".gz")).exists()
        assert missing_outputs(run_dir, read_run(run_dir))[0]  # not evaluated: `reproduce` does it
    # Reused, not copied again; a folder that is not the copy is refused.
    assert shipped.materialize("shipped:quick/0-s0", copy.parent, print_fn=pytest.fail) == copy / "runs" / "0-s0"
    (tmp_path / "quick").mkdir()
    with pytest.raises(MorphbenchError, match="is not a copy of the shipped study 'quick'"):
        shipped.materialize("shipped:quick", tmp_path)
    for text, message in (("shipped:nope", "No shipped study 'nope'; shipped: shipped:quick"),
                          ("shipped:quick/0-s9", "has no run '0-s9'; it has 0-s0, 0.15-s0")):
        with pytest.raises(MorphbenchError, match=message):
            shipped.parse(text)


def test_a_policy_checkpoint_acts_like_the_training_one_and_refuses_training(copy, tmp_path):
    from morphbench.train import checkpoint
    from morphbench.train.policy import load_run, load_training_state

    run_dir = copy / "runs" / "0.15-s0"
    assert checkpoint.holds_policy_only(rundir.checkpoint_path(run_dir, "latest"))
    with pytest.raises(MorphbenchError, match="holds a policy only"):
        load_training_state(run_dir, "latest")
    # Written again from the loaded state, the same arrays.
    state, *_ = load_run(run_dir, "latest")
    again = tmp_path / "again.npz"
    checkpoint.save_policy(again, state)
    with np.load(again) as a, np.load(rundir.checkpoint_path(run_dir, "latest")) as b:
        assert sorted(a.files) == sorted(b.files) and all(np.array_equal(a[k], b[k]) for k in a.files)
        assert not any(name.startswith(".optimizer_state") for name in a.files)


def test_packing_the_copy_again_gives_the_shipped_study(copy, tmp_path):
    # Needs walk.json in the copy: written by the walking test above (same file, same worker group).
    if not all((copy / "runs" / run / rundir.WALK).is_file() for run in ("0-s0", "0.15-s0")):
        pytest.skip("runs after the walking test")
    record = shipped.study_record("quick")
    out = shipped.pack(copy, "quick", record["runs"], record["trained_by"], record["host"]["described"],
                       out_root=tmp_path)
    packed = json.loads((out / shipped.STUDY_FILE).read_text())
    # The walk is this host's: on another CPU the same policy's fractions can differ in the fourth
    # digit (0.9939 against the shipped 0.9942, 2026-12-24); how far, the walking test bounds.
    walked = {run: shipped.documented_walk(json.loads((copy / "runs" / run / rundir.WALK).read_text()))
              for run in record["runs"]}
    assert packed["documented"] == walked and packed["code"] == record["code"]
    assert {k: packed[k] for k in ("study", "runs", "trained_by", "libraries")} == \
        {k: record[k] for k in ("study", "runs", "trained_by", "libraries")}
    assert (out / "sweep.toml").read_text() == (shipped.shipped_root() / "quick" / "sweep.toml").read_text()


def test_runs_of_the_same_recipe_are_added_with_their_own_provenance(copy, tmp_path):
    if not all((copy / "runs" / run / rundir.WALK).is_file() for run in ("0-s0", "0.15-s0")):
        pytest.skip("runs after the walking test")
    record = shipped.study_record("quick")
    out = shipped.pack(copy, "quick", ["0-s0"], record["trained_by"], "first host", out_root=tmp_path / "ship")
    # A later training of the same recipe: plain Spot's run, as seed 7 of another sweep folder.
    later = tmp_path / "later"
    (later / "runs").mkdir(parents=True)
    shutil.copytree(copy / "runs" / "0-s0", later / "runs" / "0-s7")
    config = json.loads((later / "runs" / "0-s7" / "config.json").read_text())
    (later / "runs" / "0-s7" / "config.json").write_text(json.dumps({**config, "seed": 7}))
    shipped.add(later, "quick", ["0-s7"], "morphbench sweep --seeds 7", "second host", out_root=tmp_path / "ship")
    added = json.loads((out / shipped.STUDY_FILE).read_text())
    assert added["runs"] == ["0-s0", "0-s7"] and added["trained_by"] == record["trained_by"]
    assert [(a["runs"], a["trained_by"], a["host"]["described"]) for a in added["added"]] == \
        [(["0-s7"], "morphbench sweep --seeds 7", "second host")]
    assert added["documented"]["0-s7"] == added["documented"]["0-s0"]  # the same policy, walked once
    assert "seeds = [0, 7]" in (out / "sweep.toml").read_text()
    with np.load(rundir.checkpoint_path(out / "runs" / "0-s7", "latest")) as a, \
            np.load(rundir.checkpoint_path(copy / "runs" / "0-s0", "latest")) as b:
        assert all(np.array_equal(a[k], b[k]) for k in b.files)
    # Another recipe, a name already shipped, a run without its walk: refused before anything is copied.
    (later / "runs" / "0-s7" / "config.json").write_text(json.dumps({**config, "seed": 8, "recipe_hash": "0" * 16}))
    shutil.move(later / "runs" / "0-s7", later / "runs" / "0-s8")
    for runs, message in ((["0-s8"], "trained by recipe 0000000000000000"), (["0-s0"], "already has a run '0-s0'")):
        with pytest.raises(MorphbenchError, match=message):
            shipped.add(later if runs == ["0-s8"] else copy, "quick", runs, "x", "y", out_root=tmp_path / "ship")
    (later / "runs" / "0-s8" / "config.json").write_text(json.dumps({**config, "seed": 8}))
    (later / "runs" / "0-s8" / rundir.WALK).unlink()
    with pytest.raises(MorphbenchError, match="has no walk.json"):
        shipped.add(later, "quick", ["0-s8"], "x", "y", out_root=tmp_path / "ship")
    assert json.loads((out / shipped.STUDY_FILE).read_text()) == added


def test_commands_take_a_shipped_name(tmp_path):
    def morphbench(*args):
        return subprocess.run([sys.executable, "-m", "morphbench", *args], capture_output=True, text=True,
                              cwd=tmp_path, timeout=600)

    result = morphbench("export", "shipped:quick/0-s0", "--out", "p.npz", "--format", "numpy")
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "results" / "shipped" / "quick" / "runs" / "0-s0").is_dir() and (tmp_path / "p.npz").is_file()
    assert "copied the shipped study 'quick' to results/shipped/quick" in result.stdout
    for args, message in ((("walk", "shipped:quick"), "is a shipped study; name one of its runs: shipped:quick/0-s0"),
                          (("report", "shipped:quick/0-s0"), "report takes a study, not a run"),
                          (("play", "shipped:other/0-s0", "--terrain", "flat"), "No shipped study 'other'")):
        result = morphbench(*args)
        assert result.returncode == 2 and message in result.stderr, result.stderr
