"""The terrain preset against its targets: curriculum level, tracking and episode length against
env steps and wall time, then the evaluation and the ladder judged by the terrain study's targets.

Usage: python benchmarks/terrain_preset.py SWEEP_DIR OUT.png [--quick-minutes M]

SWEEP_DIR is a sweep of the terrain preset (`morphbench sweep --strokes 0,0.15 --preset terrain
--out SWEEP_DIR`); it may still be training (its curves so far are drawn). --quick-minutes is the
quick preset's training time per body on the same host, for the budget of 10 times it. Prints
Markdown tables for docs/benchmarks.md: per run, the training's budget and final level; per
terrain and body, falls and speed at the paper's difficulty against the targets; per family, the
highest ladder level each body crosses.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from harness import run  # noqa: E402

from morphbench.env.locomotion import FAMILY_LEVEL  # noqa: E402
from morphbench.errors import MorphbenchError  # noqa: E402

MAX_ENV_STEPS = 40e6
MAX_QUICK_MULTIPLE = 10
WALKED_TERRAINS = ("smooth_slope", "rough_slope", "wavy", "random_obstacles", "flat")
"""At most 1 of 5 runs fallen and at least 60% of the commanded speed, for both bodies."""
STAIRS = ("stairs_up", "stairs_down")
"""The prismatic body at most 2 of 5 fallen; plain Spot reported as it is."""
PANELS = (("terrain_level", "mean curriculum level"), ("tracking_lin_vel", "linear tracking (0–1)"),
          ("tracking_ang_vel", "yaw tracking (0–1)"), ("episode_length", "episode length [control steps]"))


def plot(metrics: pd.DataFrame, out: Path, smooth: int = 20) -> None:
    """Each panel against env steps (top row) and wall time (bottom row), one line per run."""
    figure, axes = plt.subplots(2, len(PANELS), figsize=(4.0 * len(PANELS), 6.4), constrained_layout=True)
    for name, part in metrics.groupby("run_name"):
        for column, (key, title) in enumerate(PANELS):
            values = part[key].rolling(smooth, min_periods=1).mean()
            axes[0, column].plot(part["env_steps"] / 1e6, values, lw=1.3, label=name)
            axes[1, column].plot(part["wall_s"] / 60, values, lw=1.3, label=name)
            axes[0, column].set_title(title, fontsize=10)
    for axis in axes[0]:
        axis.set_xlabel("env steps [M]")
    for axis in axes[1]:
        axis.set_xlabel("training time [min]")
    for axis in axes.flat:
        axis.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    figure.suptitle("The terrain preset: the first 800 iterations on flat ground (level 0), then the map", fontsize=10)
    figure.savefig(out, dpi=110)


def _level(value: float) -> str:
    return "–" if math.isnan(value) else f"{value:.1f}"  # a run trained before the families were logged


def training_table(results, quick_minutes: float | None) -> str:
    families = [c for c in results.metrics.columns if c.startswith(FAMILY_LEVEL)]
    lines = ["| run | iterations | env steps | training time | steps/s | mean level, last 50 it. | "
             + (f"by family ({', '.join(c[len(FAMILY_LEVEL):] for c in families)}) | " if families else "")
             + "tracking lin / yaw, last 50 it. | budget |", "| --- " * (8 + bool(families)) + "|"]
    iterations = results.spec.train_config().iterations
    for name, part in results.metrics.groupby("run_name"):
        last = part.tail(50)
        steps, minutes = part["env_steps"].iloc[-1], part["wall_s"].iloc[-1] / 60
        budget = [f"{steps / 1e6:.1f} M ≤ 40 M" if steps <= MAX_ENV_STEPS else f"{steps / 1e6:.1f} M > 40 M"]
        if quick_minutes:
            ratio = minutes / quick_minutes
            budget.append(f"{ratio:.1f}× the quick preset ({'within' if ratio <= MAX_QUICK_MULTIPLE else 'over'} 10×)")
        lines.append(f"| {name} | {int(part['iteration'].iloc[-1])} of {iterations} | {steps / 1e6:.2f} M | "
                     f"{minutes:.1f} min | {steps / part['wall_s'].iloc[-1]:,.0f} | {last['terrain_level'].mean():.2f} | "
                     + (" / ".join(_level(last[c].mean()) for c in families) + " | " if families else "") +
                     f"{last['tracking_lin_vel'].mean():.2f} / {last['tracking_ang_vel'].mean():.2f} | "
                     f"{'; '.join(budget)} |")
    return "\n".join(lines)


def evaluation_table(results) -> str:
    """Per terrain and body at the paper's difficulty: falls, speed, and the target's verdict."""
    from morphbench.analysis.style import ordered_terrains, stroke_label, terrain_label

    cot = results.cot
    if cot.empty:
        return "(no run evaluated yet)"
    speeds = (results.tracking.assign(cmd=lambda t: (t["cmd_vx"] ** 2 + t["cmd_vy"] ** 2) ** 0.5)
              .groupby(["terrain", "stroke_m"])["cmd"].mean())
    lines = ["| terrain | body | fell | speed / commanded | target | met |", "| --- | --- | --- | --- | --- | --- |"]
    for terrain in ordered_terrains(cot["terrain"]):
        for stroke, group in cot[cot["terrain"] == terrain].groupby("stroke_m"):
            fell, runs = int(group["fell"].sum()), len(group)
            ratio = group["mean_speed_mps"].mean() / speeds.get((terrain, stroke), math.nan)
            if terrain in STAIRS:
                target = "≤ 40% fell" if stroke > 0 else "reported as it is"
                met = ("yes" if fell <= 0.4 * runs else "**no**") if stroke > 0 else "–"
            else:
                target = "≤ 20% fell, ≥ 60% speed"
                met = "yes" if fell <= 0.2 * runs and ratio >= 0.6 else "**no**"
            lines.append(f"| {terrain_label(terrain)} | {stroke_label(stroke)} | {fell} of {runs} | {ratio:.0%} | "
                         f"{target} | {met} |")
    return "\n".join(lines)


def ladder_table(results) -> str:
    from morphbench.analysis.ladder import highest_crossed, ladder_summary

    if results.ladder.empty:
        return "(no run has climbed the ladder yet)"
    highest = highest_crossed(ladder_summary(results.ladder))
    columns = list(highest.columns)
    lines = ["| " + " | ".join(columns) + " |", "|---" * len(columns) + "|"]
    for row in highest.itertuples(index=False):
        lines.append("| " + " | ".join("–" if isinstance(v, float) and math.isnan(v) else
                                        (f"{v:.3g}" if isinstance(v, float) else str(v)) for v in row) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--quick-minutes", type=float, default=None,
                        help="the quick preset's training time per body on the same host [min]")
    args = parser.parse_args()
    from morphbench.results import load_sweep

    results = load_sweep(args.sweep)
    if results.metrics.empty:
        raise MorphbenchError(f"{str(args.sweep)!r} has no training metrics yet.")
    if results.spec.preset != "terrain":
        print(f"note: {args.sweep} is a sweep of preset {results.spec.preset!r}, not 'terrain'")
    plot(results.metrics, args.out)
    print(training_table(results, args.quick_minutes), "", evaluation_table(results), "", ladder_table(results),
          sep="\n")
    for line in results.missing:
        print(f"missing: {line}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    run(main)
