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
SMOOTHING_ITERATIONS = 25
"""The moving average drawn over the raw curve: the per-iteration reward swings by several units
from one iteration to the next."""


def training_curve(metrics: pd.DataFrame, column: str, by: str = "stroke_m") -> pd.DataFrame:
    """Per body and iteration: the mean over seeds and the spread (lowest and highest seed)."""
    grouped = metrics.dropna(subset=[column]).groupby([by, "iteration"])
    curve = grouped.agg(env_steps=("env_steps", "first"), mean=(column, "mean"), low=(column, "min"),
                        high=(column, "max"), seeds=("seed", "nunique")).reset_index()
    return curve[[by, *CURVE_COLUMNS[1:]]]


def smoothed(curve: pd.DataFrame, window: int = SMOOTHING_ITERATIONS) -> pd.DataFrame:
    """The curve of one body with mean, low and high replaced by their trailing moving average over
    `window` iterations (fewer at the start)."""
    curve = curve.sort_values("iteration")
    rolled = curve[["mean", "low", "high"]].rolling(window, min_periods=1).mean()
    return curve.assign(**{name: rolled[name] for name in ("mean", "low", "high")})


def plot_training_curves(metrics: pd.DataFrame, panels: dict[str, str], ylabel: str, by: str = "stroke_m",
                         window: int = SMOOTHING_ITERATIONS):
    """One panel per logged column ({column: title}), one line per body: its moving average over
    `window` iterations, the raw curve faint behind it, and with several seeds the (smoothed) band
    between the lowest and highest seed."""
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
            ax.plot(x, part["mean"], color=colours[value], lw=0.6, alpha=0.3)
            smooth = smoothed(part, window)
            ax.plot(x, smooth["mean"], color=colours[value], lw=1.6,
                    label=f"{body_label(by, value)} ({seeds} seed{'s' * (seeds > 1)})")
            if seeds > 1:
                ax.fill_between(x, smooth["low"], smooth["high"], color=colours[value], alpha=0.2, linewidth=0)
        ax.set_title(title)
        ax.set_xlabel(f"env steps [millions]; faint: each iteration, bold: mean of the last {window}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=8)
    return figure
