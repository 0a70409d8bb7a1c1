"""analysis/: the numbers of the CoT table, the paired differences and the curves, against hand
calculations on small synthetic tidy tables; and the report built from a synthetic sweep on disk."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pandas as pd
import pytest

from morphbench.analysis import cot as cot_analysis
from morphbench.analysis.codesign import plot_cot_vs_stroke, plot_paired_differences
from morphbench.analysis.curves import plot_training_curves, training_curve
from morphbench.analysis.stats import mean_ci
from morphbench.analysis.tracking import plot_tracking, tracking_errors
from morphbench.errors import MorphbenchError

# Student t quantiles (two-sided 95%), from tables: df = 3, 4 and 5.
T_975 = {3: 3.182446305284263, 4: 2.7764451051977987, 5: 2.570581835636314}


def hand_ci(values):
    values = np.asarray(values, dtype=float)
    n = len(values)
    mean = values.sum() / n
    sd = math.sqrt(((values - mean) ** 2).sum() / (n - 1))
    half = T_975[n - 1] * sd / math.sqrt(n)
    return mean, mean - half, mean + half


def test_mean_ci_is_the_student_t_interval():
    mean, low, high, n = mean_ci([1.0, 2.0, 3.0, 4.0])
    assert (mean, low, high) == pytest.approx(hand_ci([1, 2, 3, 4]), abs=1e-12) and n == 4
    assert (low, high) == pytest.approx((0.4457397432, 4.5542602568))
    assert mean_ci([2.0, np.nan, 4.0])[3] == 2  # non-finite values are not observations
    one = mean_ci([3.0])
    assert one[0] == 3.0 and math.isnan(one[1]) and one[3] == 1
    assert math.isnan(mean_ci([])[0])


def synthetic_cot() -> pd.DataFrame:
    """2 terrains × strokes 0 and 0.15 × seeds 0, 1 × evaluation runs 0-2; one stroke-0 run falls."""
    rows = []
    base = {"stairs_up": [5.0, 5.4, 4.6, 5.2, 4.8, 5.0], "flat": [0.50, 0.52, 0.54, 0.56, 0.58, 0.60]}
    gain = {"stairs_up": [-3.1, -3.3, -3.0, -3.2, -3.4, -3.0], "flat": [0.2, 0.21, 0.19, 0.2, 0.22, 0.18]}
    for terrain in ("flat", "stairs_up"):
        for i, (seed, run) in enumerate([(s, r) for s in (0, 1) for r in range(3)]):
            fell = terrain == "stairs_up" and seed == 1 and run == 2
            rows.append({"terrain": terrain, "stroke_m": 0.0, "seed": seed, "eval_seed": 0, "run": run,
                         "cot": base[terrain][i], "fell": fell})
            rows.append({"terrain": terrain, "stroke_m": 0.15, "seed": seed, "eval_seed": 0, "run": run,
                         "cot": base[terrain][i] + gain[terrain][i], "fell": False})
    return pd.DataFrame(rows)


def test_cot_table_means_intervals_and_falls():
    table = cot_analysis.cot_table(synthetic_cot())
    assert list(table["terrain"]) == ["stairs_up", "stairs_up", "flat", "flat"]  # Table II's order
    row = table[(table["terrain"] == "stairs_up") & (table["stroke_m"] == 0.0)].iloc[0]
    mean, low, high = hand_ci([5.0, 5.4, 4.6, 5.2, 4.8])  # the fallen run is left out
    assert (row["cot_mean"], row["ci_low"], row["ci_high"]) == pytest.approx((mean, low, high))
    assert (row["n"], row["fell"], row["runs"], row["seeds"]) == (5, 1, 6, 2)
    flat = table[(table["terrain"] == "flat") & (table["stroke_m"] == 0.15)].iloc[0]
    assert (flat["cot_mean"], flat["ci_low"], flat["ci_high"]) == pytest.approx(
        hand_ci([0.70, 0.73, 0.73, 0.76, 0.80, 0.78]))


def test_paired_differences_pair_same_seed_and_run_and_skip_falls():
    paired = cot_analysis.paired_differences(synthetic_cot())
    stairs = paired[paired["terrain"] == "stairs_up"].iloc[0]
    mean, low, high = hand_ci([-3.1, -3.3, -3.0, -3.2, -3.4])  # the pair with a fallen baseline is dropped
    assert (stairs["diff_mean"], stairs["ci_low"], stairs["ci_high"]) == pytest.approx((mean, low, high))
    assert stairs["n_pairs"] == 5 and stairs["p_value"] < 1e-4 and stairs["stroke_m"] == 0.15
    flat = paired[paired["terrain"] == "flat"].iloc[0]
    assert flat["diff_mean"] == pytest.approx(0.2) and flat["n_pairs"] == 6


def test_table_ii_layout_in_markdown_and_latex():
    table = cot_analysis.cot_table(synthetic_cot())
    wide = cot_analysis.wide_table(table)
    assert list(wide.columns) == ["w/o prismatic", "0.15 m stroke"] and list(wide.index) == ["StairsUp", "Flat"]
    mean, low, high = hand_ci([5.0, 5.4, 4.6, 5.2, 4.8])
    assert wide.loc["StairsUp", "w/o prismatic"] == f"{mean:.2f} ± {(high - low) / 2:.2f} (1/6 fell)"
    markdown = cot_analysis.to_markdown(table)
    assert "| StairsUp | 5.00 ± 0.39 (1/6 fell) | 1.83 ± 0.29 |" in markdown
    latex = cot_analysis.to_latex(table, "Average CoT")
    assert r"\multicolumn{2}{c|}{\textit{\textbf{Cost of Transport}}}" in latex
    assert r"\textit{StairsUp} & 5.00 $\pm$ 0.39 (1/6 fell) & 1.83 $\pm$ 0.29 \\ \hline" in latex


def test_training_curve_mean_and_spread_over_seeds():
    metrics = pd.DataFrame({
        "stroke_m": [0.0] * 4 + [0.15] * 2, "seed": [0, 0, 1, 1, 0, 0], "iteration": [1, 2, 1, 2, 1, 2],
        "env_steps": [10, 20, 10, 20, 10, 20], "episode_reward": [1.0, 2.0, 3.0, np.nan, 5.0, 6.0],
    })
    curve = training_curve(metrics, "episode_reward")
    first = curve[(curve["stroke_m"] == 0.0) & (curve["iteration"] == 1)].iloc[0]
    assert (first["mean"], first["low"], first["high"], first["seeds"]) == (2.0, 1.0, 3.0, 2)
    second = curve[(curve["stroke_m"] == 0.0) & (curve["iteration"] == 2)].iloc[0]
    assert second["mean"] == 2.0 and second["seeds"] == 1  # a NaN (no episode ended) is not a zero
    figure = plot_training_curves(metrics, {"episode_reward": "reward"}, "reward", window=2)
    lines = figure.axes[0].get_lines()
    assert len(lines) == 4  # each body: the raw curve, faint, and its moving average
    assert [line.get_alpha() for line in lines] == [0.3, None, 0.3, None]
    assert list(lines[1].get_ydata()) == [2.0, 2.0]  # plain Spot: means 2.0 and 2.0 (one seed at iteration 2)
    assert list(lines[3].get_ydata()) == [5.0, 5.5]


def test_smoothed_curve_is_a_trailing_moving_average():
    from morphbench.analysis.curves import smoothed

    curve = pd.DataFrame({"iteration": [3, 1, 2, 4], "mean": [3.0, 1.0, 2.0, 10.0], "low": [3.0, 1.0, 2.0, 10.0],
                          "high": [3.0, 1.0, 2.0, 10.0]})
    result = smoothed(curve, window=3)
    assert list(result["iteration"]) == [1, 2, 3, 4]
    assert list(result["mean"]) == pytest.approx([1.0, 1.5, 2.0, 5.0])


def synthetic_tracking() -> pd.DataFrame:
    t = np.arange(1, 5) * 0.02
    frames = []
    for stroke, offset in ((0.0, 0.1), (0.15, -0.2)):
        for terrain in ("flat", "wavy"):
            frames.append(pd.DataFrame({
                "stroke_m": stroke, "seed": 0, "eval_seed": 0, "terrain": terrain, "run": 0, "t": t,
                "cmd_vx": 0.5, "cmd_vy": 0.0, "cmd_wz": 0.1, "vx": 0.5 + offset, "vy": offset, "wz": 0.1,
                "base_height": 0.5 + offset / 2, "desired_height": 0.5}))
    return pd.concat(frames, ignore_index=True)


def test_tracking_errors_and_figure():
    errors = tracking_errors(synthetic_tracking())
    row = errors[(errors["terrain"] == "wavy") & (errors["stroke_m"] == 0.15)].iloc[0]
    assert (row["rms_vx"], row["rms_vy"], row["rms_wz"], row["rms_height"]) == pytest.approx((0.2, 0.2, 0.0, 0.1))
    figure = plot_tracking(synthetic_tracking(), "base_height")
    visible = [ax for ax in figure.axes if ax.get_visible()]
    assert [ax.get_title() for ax in visible] == ["Wavy", "Flat"]
    assert len(visible[0].get_lines()) == 3  # desired + two strokes


def test_codesign_figures_have_one_point_per_stroke():
    table = cot_analysis.cot_table(synthetic_cot())
    figure = plot_cot_vs_stroke(table)
    line = figure.axes[0].get_lines()[0]
    assert list(line.get_xdata()) == [0.0, 0.15]
    paired = plot_paired_differences(cot_analysis.paired_differences(synthetic_cot()))
    assert paired.axes[0].get_title() == "StairsUp"


# --- the report of a synthetic sweep on disk --------------------------------------------------------

def write_synthetic_sweep(out, recipe_hashes=("abc", "abc"), done=(True, True), actions=("mean", "mean")):
    """A sweep directory as `morphbench sweep` leaves it, with synthetic tables in its runs; an
    action of None writes protocol.json as morphbench did before it named the policy's action."""
    from morphbench.sweep.runner import prepare
    from morphbench.sweep.spec import EvaluationSpec, SweepSpec

    spec = SweepSpec(strokes_m=(0.0, 0.15), seeds=(0, 1), preset="smoke",
                     evaluation=EvaluationSpec(terrains="flat,stairs_up", runs=3))
    runs = prepare(spec, out)
    cot, tracking = synthetic_cot(), synthetic_tracking()
    for i, run in enumerate(runs):
        run_index = spec.strokes_m.index(run.stroke_m)
        (run.directory / "config.json").write_text(json.dumps(
            {"recipe_hash": recipe_hashes[run_index], "preset": "smoke", "num_timesteps": 1536}))
        pd.DataFrame({"iteration": [1, 2], "env_steps": [256, 512], "wall_s": [1.0, 2.0],
                      "episode_reward": [0.1 * i, 0.2 * i], "tracking_lin_vel": [0.3, 0.4],
                      "tracking_ang_vel": [0.5, 0.6]}).to_csv(run.directory / "metrics.csv", index=False)
        if not done[run_index]:
            continue
        eval_dir = run.directory / "eval"
        eval_dir.mkdir()
        mine = cot[(cot["stroke_m"] == run.stroke_m) & (cot["seed"] == run.seed)]
        mine = mine.assign(mean_speed_mps=0.5, distance_m=10.0, duration_s=20.0)  # cot.csv has every column
        mine.drop(columns=["seed"]).rename(columns={"eval_seed": "seed"}).to_csv(eval_dir / "cot.csv", index=False)
        track = tracking[tracking["stroke_m"] == run.stroke_m].drop(columns=["stroke_m", "seed", "eval_seed"])
        track.to_parquet(eval_dir / "tracking.parquet")
        protocol = {"seed": 0, "terrains": ["flat", "stairs_up"], "runs": 3}
        if actions[run_index] is not None:
            protocol["action"] = actions[run_index]
        (eval_dir / "protocol.json").write_text(json.dumps(protocol))
        ladder = synthetic_ladder()
        ladder = ladder[(ladder["stroke_m"] == run.stroke_m) & (ladder["seed"] == run.seed)]
        ladder.drop(columns=["seed"]).rename(columns={"eval_seed": "seed"}).to_csv(eval_dir / "ladder.csv", index=False)
        (eval_dir / "ladder.json").write_text(json.dumps(
            {"terrains": ["stairs_up", "smooth_slope"], "levels": [2, 12], "runs": 3, "seed": 0}))
        (run.directory / "DONE").write_text(json.dumps({"state": "done", "wall_s": 3.0}))
    return spec


# The ladder's synthetic numbers, per (seed, run) in the order (0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2).
LADDER_PLAIN = {("stairs_up", 2): [2.0, 2.2, 1.8, 2.1, 1.9, 2.0], ("stairs_up", 12): [4.0, 4.4, 3.6, 4.2, 3.8, 4.0],
                ("smooth_slope", 2): [1.0, 1.1, 0.9, 1.0, 1.05, 0.95], ("smooth_slope", 12): [9.0, 9.0, 1.5] * 2}
LADDER_DIFF = {("stairs_up", 2): [-0.5, -0.6, -0.4, -0.5, -0.55, -0.45],
               ("stairs_up", 12): [-2.0, -2.2, -1.8, -2.1, -1.9, -2.0],
               ("smooth_slope", 2): [0.2, 0.25, 0.15, 0.2, 0.2, 0.2], ("smooth_slope", 12): [-7.8, -7.8, -0.3] * 2}


def synthetic_ladder() -> pd.DataFrame:
    """Two families at levels 2 and 12, both bodies, seeds 0 and 1, 3 runs. StairsUp: both cross
    both levels, the 0.15 m body cheaper at each. SmoothSlope: both cross level 2 (the 0.15 m body
    dearer); at level 12 plain Spot falls in 4 of 6 runs and the 0.15 m body keeps a third of the
    commanded speed, so neither crosses it."""
    rows = []
    for (terrain, level), plain in LADDER_PLAIN.items():
        height = {2: 0.05 + 0.3 / 11, 12: 0.35} if terrain == "stairs_up" else {2: 0.05 + 0.35 / 11, 12: 0.4}
        for i, (seed, run) in enumerate([(s, r) for s in (0, 1) for r in range(3)]):
            common = {"terrain": terrain, "level": level, "difficulty": height[level], "seed": seed, "eval_seed": 0,
                      "run": run, "distance_m": 10.0, "duration_s": 20.0}
            slow = terrain == "smooth_slope" and level == 12
            rows.append({**common, "stroke_m": 0.0, "cot": plain[i], "fell": slow and run < 2,
                         "mean_speed_mps": 0.5, "commanded_speed_mps": 0.5})
            rows.append({**common, "stroke_m": 0.15, "cot": plain[i] + LADDER_DIFF[terrain, level][i], "fell": False,
                         "mean_speed_mps": 0.15 if slow else 0.5, "commanded_speed_mps": 0.45 if slow else 0.5})
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def synthetic_report(tmp_path_factory):
    from morphbench.report import write_report

    out = tmp_path_factory.mktemp("synthetic") / "sweep"
    write_synthetic_sweep(out)
    lines = []
    write_report(out, print_fn=lines.append)
    return out, lines


def test_report_cot_table_has_the_hand_computed_numbers(synthetic_report):
    out, _ = synthetic_report
    table = pd.read_csv(out / "report" / "table2_cot.csv")
    row = table[(table["terrain"] == "stairs_up") & (table["stroke_m"] == 0.0)].iloc[0]
    assert (row["cot_mean"], row["ci_low"], row["ci_high"]) == pytest.approx(hand_ci([5.0, 5.4, 4.6, 5.2, 4.8]))
    assert row["fell"] == 1 and row["seeds"] == 2
    assert "| StairsUp | 5.00 ± 0.39 (1/6 fell) | 1.83 ± 0.29 |" in (out / "report" / "table2_cot.md").read_text()
    paired = pd.read_csv(out / "report" / "paired_cot.csv")
    assert paired.loc[paired["terrain"] == "stairs_up", "diff_mean"].item() == pytest.approx(-3.2)


def test_report_page_shows_every_figure_and_the_budget(synthetic_report):
    out, lines = synthetic_report
    page = (out / "report" / "index.html").read_text()
    for stem in ("fig2_terrains", "fig4_reward", "fig5_tracking_reward", "fig8_vx", "fig9_vy", "fig10_height",
                 "codesign_cot_vs_stroke", "paired_cot"):
        assert f'<img src="{stem}.png"' in page and (out / "report" / f"{stem}.pdf").exists()
    assert "not</b> the paper's training budget" in page and "preset <b>smoke</b>" in page
    assert "Partial sweep" not in page and not any(line.startswith("missing") for line in lines)
    assert "acted by its mean." in page and "different policy actions" not in page


def test_report_of_a_partial_sweep_says_what_is_missing(tmp_path):
    from morphbench.report import write_report

    write_synthetic_sweep(tmp_path / "partial", done=(True, False))
    write_report(tmp_path / "partial", print_fn=lambda _: None)
    page = (tmp_path / "partial" / "report" / "index.html").read_text()
    assert "Partial sweep" in page and "0.15-s0 is interrupted (2/6 iterations)" in page
    table = pd.read_csv(tmp_path / "partial" / "report" / "table2_cot.csv")
    assert set(table["stroke_m"]) == {0.0}
    assert "paired comparisons need evaluated runs" in page


def test_a_run_evaluated_under_another_protocol_or_not_to_the_end_is_left_out_and_named(tmp_path):
    from morphbench.results import load_sweep

    out = tmp_path / "sweep"
    write_synthetic_sweep(out)
    # An extra `evaluate --terrains wavy --seed 3` over one run's evaluation, and a killed one.
    other = out / "runs/0-s1/eval/protocol.json"
    other.write_text(json.dumps({"seed": 3, "terrains": ["wavy"], "runs": 3}))
    (out / "runs/0.15-s1/eval/protocol.json").unlink()
    results = load_sweep(out)
    assert set(zip(results.cot["stroke_m"], results.cot["seed"])) == {(0.0, 0), (0.15, 0)}
    assert set(results.cot["terrain"]) == {"flat", "stairs_up"}
    lines = "\n".join(results.missing)
    assert f"0-s1 was evaluated under another protocol than the sweep's (terrains ['wavy'], the sweep's " \
           f"['flat', 'stairs_up']; seed 3, the sweep's 0; {other})" in lines
    assert "0.15-s1 is done but has no evaluation" in lines and "protocol.json is missing" in lines


def test_a_killed_report_leaves_the_last_whole_report_and_the_next_one_is_the_same(tmp_path):
    import subprocess
    import sys
    import time

    out = tmp_path / "sweep"
    write_synthetic_sweep(out)
    command = [sys.executable, "-m", "morphbench", "report", str(out)]
    start = time.monotonic()
    subprocess.run(command, check=True, capture_output=True)
    took = time.monotonic() - start
    whole = {p.name: p.read_bytes() for p in (out / "report").iterdir()}
    rng = np.random.default_rng(0)
    for _ in range(5):  # SIGKILL at a random moment: the report is the last whole one, or none
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.2, 0.9) * took)
        process.kill()
        process.wait()
        if (out / "report").exists():
            assert sorted(p.name for p in (out / "report").iterdir()) == sorted(whole)
    subprocess.run(command, check=True, capture_output=True)
    again = {p.name: p.read_bytes() for p in (out / "report").iterdir()}
    assert sorted(again) == sorted(whole)
    for name in again:  # figures carry their creation time; tables and text are byte for byte
        if name.endswith((".csv", ".md", ".tex")):
            assert again[name] == whole[name], name
    assert not list(out.glob(".report-*")), "a killed report's staging folder was left behind"


def test_report_refuses_mixed_recipes_unless_told(tmp_path):
    from morphbench.report import write_report

    write_synthetic_sweep(tmp_path / "mixed", recipe_hashes=("abc", "def"))
    with pytest.raises(MorphbenchError, match="different recipes .*abc: 0-s0, 0-s1; def: 0.15-s0, 0.15-s1"):
        write_report(tmp_path / "mixed", print_fn=lambda _: None)
    write_report(tmp_path / "mixed", allow_mixed_recipes=True, print_fn=lambda _: None)
    assert "different recipes" in (tmp_path / "mixed" / "report" / "index.html").read_text()


def test_report_cli_errors(tmp_path):
    from morphbench.cli import main

    assert main(["report", str(tmp_path)]) == 2


def test_every_paper_figure_script_writes_its_artefact(synthetic_report):
    """`python paper_figures/NAME.py DIR`, one script per artefact, each through the report's own function."""
    import subprocess
    import sys
    from pathlib import Path

    from morphbench.report import ARTEFACTS

    out, _ = synthetic_report
    scripts = sorted((Path(__file__).resolve().parents[1] / "paper_figures").glob("*.py"))
    assert {s.stem for s in scripts} <= set(ARTEFACTS)
    assert {"fig2_terrains", "fig4_reward", "fig5_tracking_reward", "fig8_vx", "fig9_vy", "fig10_height",
            "table2_cot", "codesign_cot_vs_stroke"} <= {s.stem for s in scripts}
    for script in scripts:
        for written in (out / "report").glob(f"{script.stem}.*"):
            written.unlink()
        result = subprocess.run([sys.executable, str(script), str(out)], capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stderr[-2000:]
        made = sorted(p.suffix for p in (out / "report").glob(f"{script.stem}.*"))
        assert made in ([".pdf", ".png"], [".csv", ".md"], [".csv", ".md", ".tex"]), (script.stem, made)
    usage = subprocess.run([sys.executable, str(scripts[0])], capture_output=True, text=True)
    assert usage.returncode == 2 and "usage: python paper_figures/" in usage.stderr


def test_speed_summary_and_the_standing_warning():
    from morphbench.analysis.tracking import speed_summary
    from morphbench.report.checks import speed_check

    speeds = speed_summary(synthetic_tracking()).set_index("stroke_m")
    assert speeds.loc[0.0, "commanded_speed_mps"] == pytest.approx(0.5)
    assert speeds.loc[0.0, "measured_speed_mps"] == pytest.approx(math.hypot(0.6, 0.1))
    assert speeds.loc[0.15, "ratio"] == pytest.approx(math.hypot(0.3, 0.2) / 0.5)
    assert "barely move" not in speed_check(synthetic_tracking())
    standing = synthetic_tracking().assign(vx=0.01, vy=0.0)
    assert "barely move" in speed_check(standing) and "0 m seed 0: 0.01 m/s of 0.50 m/s" in speed_check(standing)
    # Walking on average but not on one terrain: that terrain is named, with each slow body.
    tracking = synthetic_tracking()
    slow = (tracking["terrain"] == "wavy") & (tracking["stroke_m"] == 0.15)
    tracking.loc[slow, ["vx", "vy"]] = 0.05, 0.0
    by_terrain = speed_summary(tracking, per_terrain=True).set_index(["terrain", "stroke_m"])
    assert by_terrain.loc[("wavy", 0.15), "ratio"] == pytest.approx(0.1)
    check = speed_check(tracking)
    assert "On some terrains the policies barely move" in check and "Wavy: 0.15 m seed 0 at 10%" in check
    assert "Flat" not in check.split("barely move")[-1].split("</div>")[0]


def test_terrains_where_policies_fall_are_named():
    from morphbench.report.checks import fall_check

    cot = synthetic_cot()
    assert "fall" not in fall_check(cot.assign(fell=False))
    cot["fell"] = (cot["terrain"] == "stairs_up") & (cot["stroke_m"] == 0.15)
    check = fall_check(cot)
    runs = int(((cot["terrain"] == "stairs_up") & (cot["stroke_m"] == 0.15) & (cot["seed"] == 0)).sum())
    assert "On some terrains the policies fall" in check and f"StairsUp: 0.15 m seed 0 fell in {runs} of {runs}" in check
    assert "Flat" not in check and "0 m seed" not in check


def test_one_standing_seed_is_named_though_the_other_walks():
    """Averaged over seeds, a walking seed would hide a standing one (the quick preset's seed 1 stood)."""
    from morphbench.analysis.tracking import speed_summary
    from morphbench.report.checks import speed_check

    walking = synthetic_tracking()
    standing = synthetic_tracking().assign(seed=1)
    standing.loc[standing["stroke_m"] == 0.0, ["vx", "vy"]] = 0.02, 0.0
    tracking = pd.concat([walking, standing], ignore_index=True)
    pooled = speed_summary(tracking).set_index("stroke_m")
    assert pooled.loc[0.0, "ratio"] > 0.25  # the seed-pooled mean walks ...
    per_seed = speed_summary(tracking, per_seed=True).set_index(["stroke_m", "seed"])
    assert per_seed.loc[(0.0, 1), "ratio"] == pytest.approx(0.04)  # ... one seed does not
    check = speed_check(tracking)
    assert "Some policies barely move" in check and "0 m seed 1: 0.02 m/s of 0.50 m/s" in check
    table = check.split("<h2>Speed: measured over commanded</h2>")[1]
    header = re.findall(r"<th>([^<]*)</th>", table.split("</thead>")[0])
    assert header[-4:] == ["0 m, seed 0", "0 m, seed 1", "0.15 m, seed 0", "0.15 m, seed 1"]
    rows = [re.findall(r"<t[hd]>([^<]*)</t[hd]>", row) for row in table.split("<tbody>")[1].split("</tr>")[:-1]]
    assert [row[0] for row in rows] == ["Wavy", "Flat"]
    assert rows[1][1:] == [f"{math.hypot(0.6, 0.1) / 0.5:.0%}", "4%", f"{math.hypot(0.3, 0.2) / 0.5:.0%}",
                           f"{math.hypot(0.3, 0.2) / 0.5:.0%}"]


def test_knee_torque_table_per_terrain_and_body():
    from morphbench.report.checks import knee_table

    cot = synthetic_cot().assign(knee_over_limit_share=0.0, knee_peak_over_limit=0.5)
    heavy = (cot["terrain"] == "stairs_up") & (cot["stroke_m"] == 0.0)
    cot.loc[heavy, "knee_over_limit_share"] = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
    cot.loc[heavy, "knee_peak_over_limit"] = [1.1, 1.2, 1.3, 1.4, 1.5, 1.9]
    table = knee_table(cot)
    rows = [re.findall(r"<t[hd]>([^<]*)</t[hd]>", row) for row in table.split("<tbody>")[1].split("</tr>")[:-1]]
    assert rows == [["StairsUp", "3.5% (peak 1.90×)", "0.0% (peak 0.50×)"],
                    ["Flat", "0.0% (peak 0.50×)", "0.0% (peak 0.50×)"]]


def test_the_speed_table_shows_falls_next_to_speeds():
    """A run's speed counts until it fell: a policy that races downhill and falls looks fast alone."""
    from morphbench.report.checks import speed_check

    one_seed = pd.concat([synthetic_tracking(), synthetic_tracking().assign(terrain="stairs_up")], ignore_index=True)
    tracking = pd.concat([one_seed, one_seed.assign(seed=1)], ignore_index=True)
    cot = synthetic_cot()
    table = speed_check(tracking, cot=cot).split("<h2>Speed: measured over commanded</h2>")[1]
    rows = {row[0]: row[1:] for row in (re.findall(r"<t[hd]>([^<]*)</t[hd]>", r)
                                        for r in table.split("<tbody>")[1].split("</tr>")[:-1])}
    ratio = f"{math.hypot(0.6, 0.1) / 0.5:.0%}"
    assert rows["StairsUp"][:2] == [ratio, f"{ratio} (1 of 3 fell)"]  # stroke 0, seeds 0 and 1
    assert not any("fell" in cell for cell in rows["Flat"])


def test_report_warns_when_bodies_were_evaluated_with_different_policy_actions(tmp_path):
    from morphbench.report import write_report
    from morphbench.results import load_sweep

    write_synthetic_sweep(tmp_path / "sweep", actions=("mean", None))  # stroke 0.15 evaluated before the key
    results = load_sweep(tmp_path / "sweep")
    by_stroke = results.cot.groupby("stroke_m")["policy_action"].unique()
    assert list(by_stroke[0.0]) == ["mean"] and list(by_stroke[0.15]) == ["mode"]
    write_report(tmp_path / "sweep", print_fn=lambda _: None)
    page = (tmp_path / "sweep" / "report" / "index.html").read_text()
    assert "different policy actions" in page and "acted by its mean and its mode" in page


# --- the difficulty ladder ----------------------------------------------------------------------------

def test_ladder_summary_judges_crossing_by_falls_and_speed():
    from morphbench.analysis.ladder import ladder_summary

    summary = ladder_summary(synthetic_ladder()).set_index(["terrain", "level", "stroke_m"])
    assert list(summary.index.get_level_values("terrain").unique()) == ["stairs_up", "smooth_slope"]
    stairs = summary.loc["stairs_up", 12, 0.15]
    assert (stairs["cot_mean"], stairs["ci_low"], stairs["ci_high"]) == pytest.approx(
        hand_ci([2.0, 2.2, 1.8, 2.1, 1.9, 2.0]))
    assert stairs["crossed"] and stairs["speed_ratio"] == pytest.approx(1.0) and stairs["difficulty"] == 0.35
    fallen = summary.loc["smooth_slope", 12, 0.0]
    assert (fallen["fell"], fallen["runs"], fallen["n"]) == (4, 6, 2) and fallen["fall_share"] == pytest.approx(4 / 6)
    assert fallen["cot_mean"] == pytest.approx(1.5) and not fallen["crossed"]  # the fallen runs are not averaged
    slow = summary.loc["smooth_slope", 12, 0.15]
    assert slow["fell"] == 0 and slow["speed_ratio"] == pytest.approx(1 / 3) and not slow["crossed"]
    assert summary.loc["smooth_slope", 2, 0.15]["crossed"] and summary.loc["smooth_slope", 2, 0.0]["crossed"]


def test_paired_ladder_and_where_the_prismatic_joint_pays():
    from morphbench.analysis.ladder import highest_crossed, ladder_summary, paired_ladder, pays_from

    ladder = synthetic_ladder()
    summary, paired = ladder_summary(ladder), paired_ladder(ladder)
    row = paired[(paired["terrain"] == "stairs_up") & (paired["level"] == 2)].iloc[0]
    assert (row["diff_mean"], row["ci_low"], row["ci_high"]) == pytest.approx(
        hand_ci([-0.5, -0.6, -0.4, -0.5, -0.55, -0.45]))
    assert row["n_pairs"] == 6 and row["stroke_m"] == 0.15
    slope = paired[(paired["terrain"] == "smooth_slope") & (paired["level"] == 12)].iloc[0]
    assert slope["n_pairs"] == 2 and slope["diff_mean"] == pytest.approx(-0.3)  # pairs where both stood
    starts = pays_from(summary, paired).set_index("terrain")["pays_from_level"]
    assert starts["stairs_up"] == 2  # cheaper at every level both cross, from the lowest
    assert math.isnan(starts["smooth_slope"])  # dearer at level 2; level 12 is not crossed by both
    highest = highest_crossed(summary).set_index("terrain")
    assert list(highest.columns) == ["highest_w/o prismatic", "highest_0.15 m stroke", "highest_all_bodies",
                                     "difficulty"]
    assert highest.loc["stairs_up"].tolist() == [12, 12, 12, 0.35]
    assert highest.loc["smooth_slope"].tolist() == pytest.approx([2, 2, 2, 0.05 + 0.35 / 11])


def test_a_level_only_the_other_body_crosses_ends_the_paying_run():
    """Counting down from the top: a level both cross where the body is not cheaper stops the run."""
    from morphbench.analysis.ladder import ladder_summary, paired_ladder, pays_from

    ladder = synthetic_ladder()
    dearer = (ladder["terrain"] == "stairs_up") & (ladder["level"] == 2) & (ladder["stroke_m"] == 0.15)
    ladder.loc[dearer, "cot"] += 1.0  # now 0.5 dearer at level 2, still 2 cheaper at 12
    starts = pays_from(ladder_summary(ladder), paired_ladder(ladder)).set_index("terrain")["pays_from_level"]
    assert starts["stairs_up"] == 12


def test_table_ii_at_the_highest_level_every_body_crosses(synthetic_report):
    out, _ = synthetic_report
    report = out / "report"
    crossed = pd.read_csv(report / "table2_crossed.csv")
    assert set(zip(crossed["terrain"], crossed["level"])) == {("stairs_up", 12), ("smooth_slope", 2)}
    plain = crossed[(crossed["terrain"] == "stairs_up") & (crossed["stroke_m"] == 0.0)].iloc[0]
    assert (plain["cot_mean"], plain["ci_low"], plain["ci_high"]) == pytest.approx(
        hand_ci([4.0, 4.4, 3.6, 4.2, 3.8, 4.0]))
    _, low, high = hand_ci([4.0, 4.4, 3.6, 4.2, 3.8, 4.0])
    _, low15, high15 = hand_ci([2.0, 2.2, 1.8, 2.1, 1.9, 2.0])
    markdown = (report / "table2_crossed.md").read_text()
    assert (f"| StairsUp | 12 (0.35 m) | 4.00 ± {(high - low) / 2:.2f} | 2.00 ± {(high15 - low15) / 2:.2f} | "
            "5.06 | 1.84 |") in markdown
    assert "| SmoothSlope | 2 (0.0818 rad) |" in markdown
    page = (report / "index.html").read_text()
    assert '<img src="ladder_cot.png"' in page and (report / "ladder_cot.pdf").exists()
    assert "where each body stops" in page and "highest level every body crosses" in page
    assert "paper: w/o prismatic" in page and "5.06" in page  # Table II's paper columns
    summary = pd.read_csv(report / "ladder_summary.csv")
    assert len(summary) == 2 * 2 * 2 and summary["crossed"].sum() == 6


def test_the_ladder_figure_draws_uncrossed_levels_hollow():
    from morphbench.analysis.ladder import ladder_summary, paired_ladder, plot_ladder

    ladder = synthetic_ladder()
    figure = plot_ladder(ladder_summary(ladder), paired_ladder(ladder))
    slope = figure.axes[1]
    assert slope.get_title() == "SmoothSlope"
    from matplotlib.collections import PathCollection

    points = [c for c in slope.collections if isinstance(c, PathCollection) and len(c.get_offsets())]
    hollow = [c for c in points if np.allclose(c.get_facecolors()[:, :3], 1.0)]
    assert sum(len(c.get_offsets()) for c in hollow) == 2  # level 12, both bodies
    stairs = figure.axes[0]
    assert any(t.get_text() == "pays from here" for t in stairs.texts)
    assert not any(t.get_text() == "pays from here" for t in slope.texts)
