"""Learning curves of several training runs side by side, and their table (docs/learning.md).

Usage: python benchmarks/learning_curves.py OUT.png LABEL=RUN_DIR [LABEL=RUN_DIR ...]

Plots, against env steps, the linear and yaw tracking rewards (the share of the maximum earned per
step), the episode length and the policy's mean spread, one line per run; prints a Markdown table
of each run's budget, final tracking and walking benchmark (RUN_DIR/walk.json, from `morphbench walk`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from harness import run  # noqa: E402

from morphbench import rundir  # noqa: E402
from morphbench.env.locomotion import FAMILY_LEVEL  # noqa: E402
from morphbench.errors import MorphbenchError  # noqa: E402

PANELS = (
    ("tracking_lin_vel", "linear-velocity tracking (0–1)"),
    ("tracking_ang_vel", "yaw-rate tracking (0–1)"),
    ("episode_length", "episode length [control steps]"),
    ("loss/policy_dist_mean_std", "policy spread (mean std, pre-tanh)"),
)


LEVEL_PANEL = ("terrain_level", "mean curriculum level")


def plot(runs: dict[str, Path], out: Path, smooth: int = 10) -> None:
    """One panel per metric, one line per run; runs on the curriculum map get the mean level and,
    where logged, a second row with each family's level (`terrain_level/KIND`)."""
    every = {label: pd.read_csv(run / rundir.METRICS) for label, run in runs.items()}
    on_curriculum = any(m.get("terrain_level", pd.Series([0.0])).max() > 0 for m in every.values())
    rows = [list(PANELS + (LEVEL_PANEL,) * on_curriculum)]  # flat runs have no level to show
    families = sorted({c for m in every.values() for c in m.columns if c.startswith(FAMILY_LEVEL)})
    if families:
        rows.append([(c, f"{c[len(FAMILY_LEVEL):]} level") for c in families])
    columns = max(len(r) for r in rows)
    figure, axes = plt.subplots(len(rows), columns, figsize=(4.2 * columns, 3.4 * len(rows)),
                                constrained_layout=True, squeeze=False)
    for row, panels in enumerate(rows):
        for axis, (column, title) in zip(axes[row], panels):
            for index, (label, metrics) in enumerate(every.items()):
                if column in metrics:  # a run's colour is the same in every panel
                    axis.plot(metrics["env_steps"] / 1e6, metrics[column].rolling(smooth, min_periods=1).mean(),
                              label=label, lw=1.4, color=f"C{index}")
            if row:
                axis.set_ylim(0, 12.5)  # the families on one scale
            axis.set_title(title, fontsize=10)
            axis.set_xlabel("env steps [M]")
            axis.grid(alpha=0.3)
        for axis in axes[row][len(panels):]:
            axis.set_visible(False)
    axes[0][0].legend(fontsize=8)
    figure.savefig(out, dpi=110)


def table(runs: dict[str, Path]) -> str:
    lines = ["| run | env steps | training time | tracking lin / yaw (last 10 it.) | forward m of 5 (RMS m/s) "
             "| sideways m of 3 (RMS m/s) | yaw rad of 5 (RMS rad/s) | fell (of 3 × 32) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, run in runs.items():
        metrics = pd.read_csv(run / rundir.METRICS)
        last = metrics.tail(10)
        cells = [label, f"{metrics['env_steps'].iloc[-1] / 1e6:.2f} M", f"{metrics['wall_s'].iloc[-1] / 60:.1f} min",
                 f"{last['tracking_lin_vel'].mean():.2f} / {last['tracking_ang_vel'].mean():.2f}"]
        walk_path = run / rundir.WALK
        if walk_path.exists():
            results = {r["command"]: r for r in json.loads(walk_path.read_text())["results"]}
            for name in ("forward", "sideways", "yaw"):
                r = results.get(name)
                cells.append(f"{r['mean_along']:.2f} ({r['rms_error']:.2f})" if r else "–")
            cells.append(str(sum(r["fell"] for r in results.values())))
        else:
            cells += ["–"] * 4
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("runs", nargs="+", metavar="LABEL=RUN_DIR")
    args = parser.parse_args()
    if not all("=" in item for item in args.runs):
        raise MorphbenchError(f"Give each run as LABEL=RUN_DIR, got {' '.join(args.runs)!r}.")
    runs = {label: Path(path) for label, path in (item.split("=", 1) for item in args.runs)}
    for path in runs.values():
        rundir.read_record(path)  # a clear error before any figure is drawn
    plot(runs, args.out)
    print(table(runs))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    run(main)
