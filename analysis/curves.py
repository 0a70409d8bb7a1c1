"""Training curves over seeds: mean total reward (Fig. 4) and velocity-tracking reward (Fig. 5).

Input: the tidy metrics table of a sweep, one row per (run, iteration), with the columns
stroke_m, seed, iteration, env_steps and the logged quantities of metrics.csv.
"""

from __future__ import annotations

import pandas as pd

from morphbench.analysis.style import panel_grid, stroke_colours, stroke_label

CURVE_COLUMNS = ["stroke_m", "iteration", "env_steps", "mean", "low", "high", "seeds"]


def training_curve(metrics: pd.DataFrame, column: str) -> pd.DataFrame:
    """Per stroke and iteration: the mean over seeds and the spread (lowest and highest seed)."""
    grouped = metrics.dropna(subset=[column]).groupby(["stroke_m", "iteration"])
    curve = grouped.agg(env_steps=("env_steps", "first"), mean=(column, "mean"), low=(column, "min"),
                        high=(column, "max"), seeds=("seed", "nunique")).reset_index()
    return curve[CURVE_COLUMNS]


def plot_training_curves(metrics: pd.DataFrame, panels: dict[str, str], ylabel: str):
    """One panel per logged column ({column: title}), one line per stroke with its band over seeds."""
    strokes = sorted(metrics["stroke_m"].unique())
    colours = stroke_colours(strokes)
    figure, axes = panel_grid(len(panels), columns=len(panels), size=(4.6, 3.2))
    for ax, (column, title) in zip(axes, panels.items()):
        curve = training_curve(metrics, column)
        for stroke in strokes:
            part = curve[curve["stroke_m"] == stroke]
            if part.empty:
                continue
            x = part["env_steps"] / 1e6
            seeds = int(part["seeds"].max())
            ax.plot(x, part["mean"], color=colours[stroke], label=f"{stroke_label(stroke)} ({seeds} seed{'s' * (seeds > 1)})")
            if seeds > 1:
                ax.fill_between(x, part["low"], part["high"], color=colours[stroke], alpha=0.2, linewidth=0)
        ax.set_title(title)
        ax.set_xlabel("env steps [millions]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=8)
    return figure
