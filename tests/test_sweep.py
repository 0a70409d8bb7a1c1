"""`morphbench sweep` end to end on real (smoke-sized) training and evaluation, run as users run it:
the CLI in a child process, killed, rerun, broken on purpose, and on a local Ray."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from morphbench.errors import MorphbenchError
from morphbench.sweep import spec as sweep_spec
from morphbench.sweep.spec import SweepSpec, run_name

REPO = Path(__file__).resolve().parents[1]
SMOKE_TOML = REPO / "sweeps" / "smoke.toml"


def morphbench(*args: str, **kwargs) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.pop("RAY_ADDRESS", None)
    return subprocess.run([sys.executable, "-m", "morphbench", *args], capture_output=True, text=True, env=env,
                          timeout=900, **kwargs)


@pytest.fixture(scope="module")
def killed_and_resumed(killed_sweep):
    out, _, final = killed_sweep
    return out, None, final


def test_a_sweep_killed_at_random_moments_resumes_to_the_truth(killed_sweep):
    """conftest's smoke sweep, SIGKILLed five times at seeded random moments and rerun each time."""
    from conftest import SMOKE_SWEEP_KILLS, _tree_state

    out, kills, final = killed_sweep
    assert sum(k["killed"] for k in kills) == SMOKE_SWEEP_KILLS  # each kill landed before the sweep ended
    assert final.returncode == 0, final.stdout[-3000:] + final.stderr[-3000:]
    status = pd.read_csv(out / "status.csv")
    assert set(status["state"]) == {"done"} and (status["iterations_done"] == status["iterations"]).all()
    for name in status["run"]:
        run = out / "runs" / name
        metrics = pd.read_csv(run / "metrics.csv")
        assert list(metrics["iteration"]) == list(range(1, len(metrics) + 1))  # none missing, none twice
        assert len(metrics) == status.set_index("run").loc[name, "iterations"]
        assert json.loads((run / "DONE").read_text())["state"] == "done"
    # A run DONE before an attempt was never touched again: not retrained, not re-evaluated.
    for kill in kills:
        for name, files in kill["files"].items():
            now = _tree_state(out / "runs" / name)
            assert {k: now.get(k) for k in files if k != "log.txt"} == {k: v for k, v in files.items() if k != "log.txt"}
    for name in status["run"]:  # at most one attempt per command that found the run unfinished
        attempts = (out / "runs" / name / "log.txt").read_text().count("--- attempt started")
        assert 1 <= attempts <= 1 + sum(name not in k["done_before"] for k in kills)


def test_smoke_sweep_trains_and_evaluates_every_stroke_with_one_recipe(killed_and_resumed):
    out, _, _ = killed_and_resumed
    spec = sweep_spec.load(out / "sweep.toml")
    assert spec == sweep_spec.load(SMOKE_TOML)  # sweep.toml records what was asked, defaults spelled out
    status = pd.read_csv(out / "status.csv")
    assert list(status["run"]) == ["0-s0", "0.15-s0"] and set(status["state"]) == {"done"}
    assert (status["iterations_done"] == status["iterations"]).all()
    configs = [json.loads((out / "runs" / name / "config.json").read_text()) for name in status["run"]]
    assert configs[0]["recipe_hash"] == configs[1]["recipe_hash"]
    assert [c["action_size"] for c in configs] == [12, 16]
    for name, stroke in zip(status["run"], (0.0, 0.15)):
        cot = pd.read_csv(out / "runs" / name / "eval" / "cot.csv")
        assert sorted(cot["terrain"].unique()) == ["flat", "stairs_up"]
        assert len(cot) == 2 * spec.evaluation.runs and (cot["stroke_m"] == stroke).all()
        assert json.loads((out / "runs" / name / "DONE").read_text())["state"] == "done"
    # Same command seed for both bodies: the same commands, run by run.
    tracks = [pd.read_parquet(out / "runs" / name / "eval" / "tracking.parquet") for name in status["run"]]
    first_commands = [t.groupby(["terrain", "run"])["cmd_vx"].first().sort_index() for t in tracks]
    pd.testing.assert_series_equal(first_commands[0], first_commands[1])


def test_report_of_the_smoke_sweep(killed_and_resumed):
    out, _, _ = killed_and_resumed
    result = morphbench("report", str(out))
    assert result.returncode == 0, result.stderr[-3000:]
    report = out / "report"
    for stem in ("fig4_reward", "fig5_tracking_reward", "fig8_vx", "fig9_vy", "fig10_height",
                 "codesign_cot_vs_stroke", "paired_cot"):
        assert (report / f"{stem}.png").stat().st_size > 10_000 and (report / f"{stem}.pdf").exists()
    table = pd.read_csv(report / "table2_cot.csv")
    cot = pd.concat([pd.read_csv(out / "runs" / n / "eval" / "cot.csv") for n in ("0-s0", "0.15-s0")])
    for (terrain, stroke), group in cot.groupby(["terrain", "stroke_m"]):
        row = table[(table["terrain"] == terrain) & (table["stroke_m"] == stroke)].iloc[0]
        stood = group.loc[~group["fell"], "cot"].dropna()
        assert row["fell"] == group["fell"].sum() and row["n"] == len(stood)
        if len(stood):
            assert row["cot_mean"] == pytest.approx(stood.mean())
    page = (report / "index.html").read_text()
    assert "not</b> the paper's training budget" in page and "Partial sweep" not in page
    assert page.count("<img") >= 8


def test_a_failing_run_is_recorded_while_the_others_finish(killed_and_resumed, tmp_path):
    source, _, _ = killed_and_resumed
    out = tmp_path / "broken"
    shutil.copytree(source, out, ignore=shutil.ignore_patterns("report"))
    broken, healthy = out / "runs" / "0-s0", out / "runs" / "0.15-s0"
    (broken / "DONE").unlink()
    (broken / "checkpoints" / "latest.npz").write_bytes(b"not a checkpoint")  # a disk hiccup
    (healthy / "DONE").unlink()
    shutil.rmtree(healthy / "eval")  # trained but not evaluated: resumes straight into evaluation
    result = morphbench("sweep", "--out", str(out), "--jobs", "2")  # both at once: one fails beside the other
    assert result.returncode == 1, result.stdout[-3000:]
    assert "did not finish (0-s0)" in result.stdout
    status = pd.read_csv(out / "status.csv").set_index("run")
    assert status.loc["0-s0", "state"] == "failed" and "latest.npz" in status.loc["0-s0", "error"]
    assert status.loc["0.15-s0", "state"] == "done"
    assert (healthy / "eval" / "cot.csv").exists() and not (broken / "DONE").exists()
    failure = json.loads((broken / "FAILED").read_text())
    assert "Traceback" in failure["traceback"]
    report = morphbench("report", str(out))
    assert report.returncode == 0, report.stderr[-2000:]
    page = (out / "report" / "index.html").read_text()
    assert "Partial sweep" in page and "0-s0 is failed" in page
    table = pd.read_csv(out / "report" / "table2_cot.csv")
    assert set(table["stroke_m"]) == {0.15}


def test_a_done_run_that_lost_an_evaluation_file_is_repaired_without_training(killed_and_resumed, tmp_path):
    source, _, _ = killed_and_resumed
    out = tmp_path / "repair"
    shutil.copytree(source, out, ignore=shutil.ignore_patterns("report"))
    run = out / "runs" / "0-s0"
    before = {name: (run / name).read_bytes() for name in ("metrics.csv", "checkpoints/latest.npz", "eval/cot.csv")}
    (run / "eval" / "cot.csv").unlink()
    result = morphbench("sweep", "--out", str(out))
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "repairing 0-s0: eval/cot.csv missing" in result.stdout and "skipping 0.15-s0: done" in result.stdout
    log = (run / "log.txt").read_text()
    assert "trained: all" in log and "repairing: eval/cot.csv missing, evaluating again" in log
    # Not retrained; evaluated again to the same numbers (the protocol is deterministic).
    assert {name: (run / name).read_bytes() for name in before} == before
    assert morphbench("sweep", "--out", str(out)).stdout.count("skipping") == 2


def test_a_different_sweep_into_the_same_directory_is_refused(killed_and_resumed):
    out, _, _ = killed_and_resumed
    result = morphbench("sweep", "--strokes", "0,0.1", "--preset", "smoke", "--out", str(out))
    assert result.returncode == 2
    assert "holds a different sweep" in result.stderr and "strokes_m: (0.0, 0.15) → (0.0, 0.1)" in result.stderr
    assert result.stderr.count("\n") == 1
    both = morphbench("sweep", str(SMOKE_TOML), "--strokes", "0", "--out", str(out))
    assert both.returncode == 2 and "not both" in both.stderr


def test_a_sweep_along_the_foot_radius_runs_end_to_end_on_a_local_ray_through_the_report(tmp_path):
    """Another co-design axis than the stroke: each body is built, trained, evaluated and compared
    along that axis (two smoke runs). The runs go through the Ray executor, on a local Ray started
    by the sweep (the killed smoke sweep covers the local executor): one sweep tests both, as two
    sweeps cost a minute more of start-ups and compiles."""
    pytest.importorskip("ray")
    out = tmp_path / "feet"
    result = morphbench("sweep", "--strokes", "0.15", "--foot-radii", "0.036,0.05", "--preset", "smoke", "--set",
                        "iterations=2", "--backend", "mujoco", "--terrains", "flat", "--eval-runs", "2",
                        "--eval-duration", "1", "--executor", "ray", "--out", str(out))
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "ray: " in result.stdout
    assert "(stroke 0.15 m, foot radius 0.05 m, seed 0)" in result.stdout
    status = pd.read_csv(out / "status.csv")
    assert list(status["run"]) == ["0.15-s0", "0.15-foot0.05-s0"] and set(status["state"]) == {"done"}
    assert list(status["iterations_done"]) == [2, 2]
    for name in status["run"]:
        cot = pd.read_csv(out / "runs" / name / "eval" / "cot.csv")
        assert len(cot) == 2 and np.isfinite(cot["duration_s"]).all()
    wide = out / "runs" / "0.15-foot0.05-s0"
    record = json.loads((wide / "config.json").read_text())
    assert record["morphology"] == {"stroke_m": 0.15, "foot_radius_m": 0.05, "actuator_mass_kg": 0.5, "slide_force_n": 500.0,
                                   "slider_mass_kg": 0.1, "slide_armature_kg": 1.0}
    # The body trained is the body asked for: its model's foot spheres have the radius.
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(wide / "model" / "spot_stroke_150mm_foot_50mm.xml"))
    feet = [model.geom(i) for i in range(model.ngeom) if model.geom(i).name.endswith("foot")]
    assert len(feet) == 4 and all(f.size[0] == pytest.approx(0.05) for f in feet)
    from morphbench import rundir
    from morphbench.evaluate.protocol import evaluation_env, run_task

    run = rundir.read_run(wide)
    assert run.body.foot_radius_m == 0.05 and run.record == record
    env, *_ = evaluation_env(run.body, "eval:flat", 0, run_task(run))
    assert sorted({round(float(env.physics._model.geom(f"{leg}_foot").size[0]), 4) for leg in ("fl", "hr")}) == [0.05]
    report = morphbench("report", str(out))
    assert report.returncode == 0, report.stderr[-3000:]
    table = pd.read_csv(out / "report" / "table2_cot.csv")
    assert list(table.columns[:2]) == ["terrain", "foot_radius_m"] and sorted(table["foot_radius_m"]) == [0.036, 0.05]
    assert "| Terrain | foot radius 0.036 m | foot radius 0.05 m |" in (out / "report" / "table2_cot.md").read_text()
    paired = pd.read_csv(out / "report" / "paired_cot.csv")
    assert list(paired["foot_radius_m"]) == [0.05] and list(paired["baseline_foot_radius_m"]) == [0.036]
    runs = pd.read_csv(out / "report" / "runs.csv")
    assert list(runs["foot_radius_m"]) == [0.036, 0.05] and list(runs["stroke_m"]) == [0.15, 0.15]
    page = (out / "report" / "index.html").read_text()
    assert "Stroke 0.15 m; foot radius 0.036 m, 0.05 m" in page and "foot radius 0.05 m, seed 0" in page


# --- the sweep definition, without training -------------------------------------------------------

def test_committed_sweeps_load_and_match_the_issue():
    paper = sweep_spec.load(REPO / "sweeps" / "paper.toml")
    assert paper.strokes_m == (0.0, 0.15) and paper.preset == "paper"
    codesign = sweep_spec.load(REPO / "sweeps" / "codesign.toml")
    assert codesign.strokes_m == pytest.approx(tuple(np.arange(7) * 0.05)) and len(codesign.seeds) == 3
    assert len(codesign.runs()) == 21
    for spec in (paper, codesign, sweep_spec.load(SMOKE_TOML)):
        sweep_spec.check(spec)


def test_sweep_toml_round_trips(tmp_path):
    spec = SweepSpec(strokes_m=(0.0, 0.05, 0.3), seeds=(2, 0), preset="smoke",
                     settings=(("iterations", 3), ("task.noise.enabled", False), ("ppo.policy_hidden_layers", (8, 8))),
                     evaluation=sweep_spec.EvaluationSpec(terrains="flat", runs=2, duration_s=1.5, seed=4))
    path = tmp_path / "s.toml"
    path.write_text(sweep_spec.to_toml(spec, "header line"))
    assert sweep_spec.load(path) == spec
    assert [run_name(s, seed) for s, seed in spec.runs()] == ["0-s2", "0.05-s2", "0.3-s2", "0-s0", "0.05-s0", "0.3-s0"]
    feet = SweepSpec(strokes_m=(0.15,), foot_radii_m=(0.03, 0.036), seeds=(1,))
    path.write_text(sweep_spec.to_toml(feet))
    assert sweep_spec.load(path) == feet and feet.axis.field == "foot_radius_m"
    assert [run_name(body, seed) for body, seed in feet.runs()] == ["0.15-foot0.03-s1", "0.15-s1"]
    masses = sweep_spec.from_dict({"strokes_m": [0.1], "actuator_masses_kg": [0.25, 1.0]}, "x")
    assert [run_name(b, s) for b, s in masses.runs()] == ["0.1-act0.25-s0", "0.1-act1-s0"]
    forces = sweep_spec.from_dict({"strokes_m": [0.15], "slide_forces_n": [250, 500, 1000]}, "x")
    assert forces.axis.field == "slide_force_n"
    assert [run_name(b, s) for b, s in forces.runs()] == ["0.15-force250-s0", "0.15-s0", "0.15-force1000-s0"]
    path.write_text(sweep_spec.to_toml(forces))
    assert sweep_spec.load(path) == forces
    # A sweep written before bodies had more than a stroke reads as plain Spot's feet and actuators.
    assert sweep_spec.from_dict({"strokes_m": [0.0, 0.15]}, "x") == SweepSpec(strokes_m=(0.0, 0.15))



def test_a_sweep_grows_by_seeds_or_bodies_and_nothing_else(tmp_path):
    from morphbench.sweep import runner

    out = tmp_path / "sweep"
    first = SweepSpec(strokes_m=(0.0, 0.15), seeds=(0,), preset="smoke")
    runner.prepare(first, out)
    record = (out / "runs" / "0-s0" / "run.json").read_text()
    grown = SweepSpec(strokes_m=(0.0, 0.1, 0.15), seeds=(0, 1), preset="smoke")
    assert sweep_spec.grows(first, grown) and not sweep_spec.grows(grown, first)
    runs = runner.prepare(grown, out)
    assert sweep_spec.load(out / "sweep.toml") == grown
    assert sorted(run.name for run in runs) == ["0-s0", "0-s1", "0.1-s0", "0.1-s1", "0.15-s0", "0.15-s1"]
    assert (out / "runs" / "0-s0" / "run.json").read_text() == record  # the runs it had are untouched
    assert all((out / "runs" / run.name / "run.json").is_file() for run in runs)
    # Fewer seeds, another recipe, protocol or body parameter: refused, and the sweep stays as it was.
    for other in (SweepSpec(strokes_m=(0.0, 0.1, 0.15), seeds=(1,), preset="smoke"),
                  SweepSpec(strokes_m=(0.0, 0.1, 0.15), seeds=(0, 1), preset="quick"),
                  SweepSpec(strokes_m=(0.0, 0.1, 0.15), seeds=(0, 1, 2), preset="smoke",
                            settings=(("iterations", 3),)),
                  SweepSpec(strokes_m=(0.0, 0.1, 0.15), seeds=(0, 1), preset="smoke",
                            evaluation=sweep_spec.EvaluationSpec(runs=2))):
        with pytest.raises(MorphbenchError, match="holds a different sweep.*add seeds or body values"):
            runner.check_folder(other, out)
    assert sweep_spec.load(out / "sweep.toml") == grown

@pytest.mark.parametrize("text, message", [
    ("strokes_m = [0.0, 0.5]", "between 0 and 0.3"),
    ("strokes_m = [0.1, 0.1]", "same stroke twice"),
    ("strokes_m = [0.1]\nseeds = [1, 1]", "distinct"),
    ("strokes = [0.1]", "unknown key strokes"),
    ("strokes_m = [0.1]\n[evaluation]\nruns = 'five'", "'runs' must be a whole number"),
    ("strokes_m = [0.1", "not valid TOML"),
    ("strokes_m = [0.1]\nfoot_radii_m = [0.05, 0.05]", "same foot radius twice"),
    ("strokes_m = [0.1]\nfoot_radii_m = [0.5]", "foot radius must be between 0.01 and 0.08 m"),
    ("strokes_m = [0.1]\nfoot_radii_m = []", "foot_radii_m is empty"),
    ("strokes_m = [0.1]\nfoot_radii_m = ['big']", "'foot_radii_m' must be a list of numbers in m"),
    ("strokes_m = [0.0, 0.1]\nfoot_radii_m = [0.03, 0.05]", "varies strokes_m and foot_radii_m"),
    ("strokes_m = [0.0]\nactuator_masses_kg = [0.5, 1.0]", "counts only with a prismatic joint"),
    ("strokes_m = [0.0]\nslide_forces_n = [250, 500]", "slide force counts only with a prismatic joint"),
    ("strokes_m = [0.15]\nslide_forces_n = [20]", "slide force must be between 50 and 5000 N"),
    ("strokes_m = [0.0]\nslider_masses_kg = [0.1, 0.3]", "slider mass counts only with a prismatic joint"),
    ("strokes_m = [0.15]\nslide_armatures_kg = [20]", "slide armature must be between 0 and 10 kg"),
    ("strokes_m = [0.15]\nslide_armatures_kg = [0.05]", "slider mass plus the slide armature must be at least 0.2 kg"),
])
def test_bad_sweep_files_get_one_clear_error(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(MorphbenchError, match=message):
        sweep_spec.load(path)


def test_unknown_preset_or_terrain_is_refused_before_any_run_starts(tmp_path):
    result = morphbench("sweep", "--strokes", "0", "--preset", "smoke", "--terrains", "lava", "--out", str(tmp_path / "x"))
    assert result.returncode == 2 and "Unknown evaluation terrain lava" in result.stderr
    assert not (tmp_path / "x" / "sweep.toml").exists()


def test_local_executor_gives_each_run_its_own_gpu(tmp_path, monkeypatch):
    """With GPUs listed by nvidia-smi, runs go one per GPU, side by side (here the runs fail at once:
    their directories hold no run.json, which is all this test needs to see the assignment)."""
    from morphbench.sweep import local
    from morphbench.morphology import Morphology
    from morphbench.sweep.runner import Progress, Run

    fake_bin = tmp_path / "bin"
    fake_bin.mkdir()
    (fake_bin / "nvidia-smi").write_text("#!/bin/sh\necho 'GPU 0: Fake (UUID: a)'\necho 'GPU 1: Fake (UUID: b)'\n")
    (fake_bin / "nvidia-smi").chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake_bin}:{os.environ['PATH']}")
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES", raising=False)
    assert local.visible_gpus() == ["0", "1"]
    monkeypatch.setenv("CUDA_VISIBLE_DEVICES", "3,5")
    assert local.visible_gpus() == ["3", "5"]
    monkeypatch.delenv("CUDA_VISIBLE_DEVICES")

    runs = [Run(f"r{i}", Morphology(0.0), i, tmp_path / f"r{i}") for i in range(3)]
    for run in runs:
        run.directory.mkdir()
    lines = []
    local.run_all(runs, None, Progress(runs, 1, tmp_path, len(runs), lines.append), lines.append)
    devices = [(run.directory / "log.txt").read_text().split("CUDA_VISIBLE_DEVICES=")[1].split()[0] for run in runs]
    assert sorted(devices[:2]) == ["0", "1"] and devices[2] in ("0", "1")
    assert "GPUs 0, 1: one run per GPU" in lines
    assert all("run.json' is missing" in json.loads((run.directory / "FAILED").read_text())["error"]
               for run in runs)  # one sentence naming the file


def test_a_second_sweep_process_on_the_same_directory_is_refused(tmp_path, capsys):
    from morphbench.cli import main
    from morphbench.files import lock_exclusively
    from morphbench.sweep.runner import SWEEP_LOCK

    out = tmp_path / "busy"
    out.mkdir()
    held = lock_exclusively(out / SWEEP_LOCK, "held by the test")
    try:
        assert main(["sweep", str(SMOKE_TOML), "--out", str(out)]) == 2
        assert "Another morphbench sweep is running in" in capsys.readouterr().err
        assert not (out / "sweep.toml").exists()
    finally:
        held.close()
