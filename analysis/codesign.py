"""Past the paper: Cost of Transport against the prismatic stroke, one panel per terrain."""

from __future__ import annotations

import numpy as np
import pandas as pd

from morphbench.analysis.style import ordered_terrains, panel_grid, terrain_label


def _errorbars(ax, x, mean, low, high, **style) -> None:
    below, above = np.nan_to_num(mean - low), np.nan_to_num(high - mean)
    ax.errorbar(x, mean, yerr=[below, above], marker="o", capsize=3, **style)


def plot_cot_vs_stroke(table: pd.DataFrame):
    """Mean CoT and its 95% interval (from `cot.cot_table`) against stroke; fallen runs noted under each point."""
    terrains = ordered_terrains(table["terrain"].unique())
    strokes = np.sort(table["stroke_m"].unique())
    margin = 0.1 * max(np.ptp(strokes), 0.05)
    figure, axes = panel_grid(len(terrains))
    for ax, terrain in zip(axes, terrains):
        part = table[table["terrain"] == terrain].sort_values("stroke_m")
        _errorbars(ax, part["stroke_m"], part["cot_mean"], part["ci_low"], part["ci_high"], color="C0")
        for _, row in part[part["fell"] > 0].iterrows():
            # At the foot of the panel: a stroke whose runs all fell has no point to hang it on.
            ax.annotate(f"{row['fell']}/{row['runs']} fell", (row["stroke_m"], 0.03), xycoords=("data", "axes fraction"),
                        ha="center", fontsize=7, color="C3")
        ax.set_xlim(strokes[0] - margin, strokes[-1] + margin)
        ax.set_title(terrain_label(terrain))
        ax.set_xlabel("prismatic stroke [m]")
        ax.set_ylabel("Cost of Transport")
        ax.grid(alpha=0.3)
    return figure


def plot_paired_differences(paired: pd.DataFrame):
    """CoT(stroke) − CoT(stroke 0) on the same seeds and commands, with its 95% interval: below zero pays off."""
    terrains = ordered_terrains(paired["terrain"].unique())
    figure, axes = panel_grid(len(terrains))
    for ax, terrain in zip(axes, terrains):
        part = paired[paired["terrain"] == terrain].sort_values("stroke_m")
        ax.axhline(0.0, color="0.3", linewidth=0.8)
        _errorbars(ax, part["stroke_m"], part["diff_mean"], part["ci_low"], part["ci_high"], color="C2")
        ax.set_title(terrain_label(terrain))
        ax.set_xlabel("prismatic stroke [m]")
        ax.set_ylabel("ΔCoT vs plain Spot")
        ax.grid(alpha=0.3)
    return figure
