"""Training curves over seeds: mean total reward (Fig. 4) and velocity-tracking reward (Fig. 5).

Input: the tidy metrics table of a sweep, one row per (run, iteration), with the columns
stroke_m (or the body parameter `by` names), seed, iteration, env_steps and the logged
quantities of metrics.csv.
"""

from __future__ import annotations

import pandas as pd

from morphbench.analysis.style import body_colours, body_label, panel_grid

CURVE_COLUMNS = ["stroke_m", "iteration", "env_steps", "mean", "low", "high", "seeds"]
"""training_curve's columns when comparing strokes; along another axis its name replaces stroke_m."""


def training_curve(metrics: pd.DataFrame, column: str, by: str = "stroke_m") -> pd.DataFrame:
    """Per body and iteration: the mean over seeds and the spread (lowest and highest seed)."""
    grouped = metrics.dropna(subset=[column]).groupby([by, "iteration"])
    curve = grouped.agg(env_steps=("env_steps", "first"), mean=(column, "mean"), low=(column, "min"),
                        high=(column, "max"), seeds=("seed", "nunique")).reset_index()
    return curve[[by, *CURVE_COLUMNS[1:]]]


def plot_training_curves(metrics: pd.DataFrame, panels: dict[str, str], ylabel: str, by: str = "stroke_m"):
    """One panel per logged column ({column: title}), one line per body with its band over seeds."""
    values = sorted(metrics[by].unique())
    colours = body_colours(by, values)
    figure, axes = panel_grid(len(panels), columns=len(panels), size=(4.6, 3.2))
    for ax, (column, title) in zip(axes, panels.items()):
        curve = training_curve(metrics, column, by)
        for value in values:
            part = curve[curve[by] == value]
            if part.empty:
                continue
            x = part["env_steps"] / 1e6
            seeds = int(part["seeds"].max())
            ax.plot(x, part["mean"], color=colours[value],
                    label=f"{body_label(by, value)} ({seeds} seed{'s' * (seeds > 1)})")
            if seeds > 1:
                ax.fill_between(x, part["low"], part["high"], color=colours[value], alpha=0.2, linewidth=0)
        ax.set_title(title)
        ax.set_xlabel("env steps [millions]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=8)
    return figure
